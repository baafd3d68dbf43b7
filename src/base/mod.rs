//! The foundations every layer uses and that use nothing of cbdem's above them. From the
//! bottom up (each uses only those before it; `tests/module_map.rs` checks):
//!
//! - [`error`]: the error type; every message names its field, step or limit.
//! - [`real`]: the float type the kernels are generic over (f64 reference, f32 as the GPU).
//! - [`style`]: what a run's pictures show (the colours, the bonds, the width).
//! - [`observe`]: how the library reports progress and notes (it prints nothing).
//! - [`interrupt`]: Ctrl-C, SIGTERM and SIGHUP end a run at its compressive step.
//! - [`provenance`]: the build (version, git commit) every checkpoint and summary carries.
//! - [`device`]: the wgpu adapter and device, shared by the kernels and the frames.
//! - [`files`]: files written whole through a temporary and a rename, read with errors naming them.

pub mod device;
pub mod error;
pub mod files;
pub mod interrupt;
pub mod observe;
pub mod provenance;
pub mod real;
pub mod style;
