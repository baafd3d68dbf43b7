//! The fast CPU path: the twin's kernels on structure-of-arrays state, monomorphised per scene
//! variant and written as loops that LLVM vectorises, bit for bit equal to [`crate::cpu`].
//!
//! The twin ([`crate::cpu`], [`crate::cpu::step`]) stays the readable reference; this module computes
//! the same expression per bond and per element, in the same order, so every bit agrees in f64
//! and f32 (tests/fast_cpu.rs). What differs is only the layout and the loop structure:
//!
//! - [`numbering`]: bonds renumbered into runs of one orientation in which both ends step by one
//!   element (so a run reads contiguous slices of the element arrays, no gathers), and elements
//!   grouped into runs whose bonds sit at constant offsets in that numbering (so each element's
//!   force is summed over its bonds in the twin's order, again from contiguous slices).
//! - [`soa`]: the structure-of-arrays element and bond state and its raw views for the team.
//! - [`state`]: the model in that layout, and the conversions from and to [`crate::model::state::State`].
//! - [`features`]: the switches the inner loops test, resolved at compile time per variant.
//! - [`simd`]: the baseline and AVX2 builds of each loop, and the branch-free selects.
//! - [`bonds`]: the vectorised bond pass (`bond_forces`, `break_check`).
//! - [`elements`]: the vectorised element pass (force sums, `wall_contacts`, `integrate`).
//! - [`rare`]: the work that runs rarely or only under some readings, scalar as the twin: the yield cap, the front-end marks, the boundary layer's walls.
//! - [`team`]: the thread team with the twin's spin barrier.
//! - [`pick`]: one thread or the whole team, whichever measures faster (`--threads 0`).
//! - [`engine`]: [`FastEngine`], an [`crate::engine::Engine`] that equals [`crate::cpu::engine::CpuEngine`].

pub mod bonds;
pub mod elements;
pub mod engine;
pub mod features;
pub mod numbering;
pub mod order;
pub mod pick;
pub mod rare;
pub mod simd;
pub mod soa;
pub mod state;
pub mod team;

pub use engine::FastEngine;
