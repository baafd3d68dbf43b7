//! The GPU backend: WGSL kernels over storage buffers (wgpu), the twin of [`crate::cpu`].
//!
//! [`crate::base::device`] opens the device (shared with the frame renderer), [`kernels`] builds the
//! pipelines from the binding table, [`state`] holds the buffers, [`record`] records compressive
//! steps, [`readback`] decodes what comes back, and [`engine`] runs them as an [`crate::engine::Engine`];
//! [`ensemble`] runs many scenes packed into one set of buffers, one workgroup each.

pub mod arrays;
pub mod batched;
pub mod buffers;
pub mod engine;
pub mod ensemble;
pub mod kernels;
pub mod layout;
pub mod probe;
pub mod readback;
pub mod record;
pub mod shaders;
pub mod state;

pub use crate::base::device::GpuContext;
pub use engine::GpuEngine;
