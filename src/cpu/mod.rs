//! CPU twins of the WGSL kernels: one function per `shaders/<kernel>.wgsl`, same name, same order of operations.
//!
//! Each function handles one invocation (one bond or one element); the
//! stepper in [`crate::cpu::step`] turns "one invocation per item" into loops.
//! They read the same Pod arrays the GPU gets.
#![expect(
    clippy::needless_range_loop,
    reason = "index loops over walls and components, written as the WGSL twins are"
)]

pub mod bond_forces;
pub mod break_check;
pub mod engine;
pub mod front_end;
pub mod integrate;
pub mod shrink;
pub mod step;
pub mod wall_contacts;
pub mod wall_elements;
pub mod yield_check;

pub use bond_forces::bond_forces;
pub use break_check::break_check;
pub use front_end::front_end;
pub use integrate::integrate;
pub use shrink::shrink;
pub use wall_contacts::wall_contacts;
pub use yield_check::yield_check;

use crate::base::real::Real;

#[inline(always)]
pub(crate) fn dot<T: Real>(a: [T; 2], b: [T; 2]) -> T {
    a[0] * b[0] + a[1] * b[1]
}

/// Radius lost by an element with `compactions` compactions.
#[inline(always)]
pub(crate) fn radius_loss<T: Real>(compactions: u32, shrink: T) -> T {
    T::of_u32(compactions) * shrink
}
