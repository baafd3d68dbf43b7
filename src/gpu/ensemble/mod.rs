//! GPU ensembles: many scenes in one submission stream, one workgroup per scene.
//!
//! A sweep on the GPU ([`crate::run::sweep`]) packs its scenes by switches ([`pack`]: one set of
//! buffers and one pipeline per set of switches) and runs them in lockstep ([`lockstep`]):
//! every batch of [`crate::gpu::engine::BATCH`] compressive steps of every scene is one
//! command buffer, one dispatch per pack, one workgroup per scene, where the one-scene engine
//! makes one submission per scene and, on the dispatch path, two dispatches per time step.
//! A member's events, rows and state are bit for bit those of the scene run alone
//! (`tests/gpu.rs`): the same kernels on the same data, the items of a phase independent of
//! one another, the measure's reduction tree the same.

pub mod lockstep;
pub mod pack;

pub use lockstep::{ensemble, fits, loop_iterations, suits, Member};

pub use crate::gpu::shaders::FUSED_REACH;
