//! The GPU backend: WGSL kernels over storage buffers (wgpu), the twin of [`crate::cpu`].

pub mod context;
pub mod engine;
pub mod layout;
pub mod shaders;

pub use context::GpuContext;
pub use engine::GpuEngine;
