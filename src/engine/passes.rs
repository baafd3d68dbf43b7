//! The pass table: one time step as its kernels, in the order every implementation runs them.
//! The CPU twin iterates it (`cpu::step`), the fast path states its fusions and its one move
//! against it (`fast::order`), the GPU host code composes the WGSL kernels in its order
//! (`gpu::shaders`), the probe runs its passes one at a time (`gpu::probe`), and
//! `tests/shaders.rs` checks that `shaders/phases.wgsl` calls the kernels in its order: a
//! kernel added here and not there (or there and not here) fails that test.

/// One kernel of a time step: a function `cpu::<name>` of the twin and a WGSL function `<name>` in
/// `shaders/<name>.wgsl`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    BondForces,
    BreakCheck,
    FrontEnd,
    WallContacts,
    YieldCheck,
    Integrate,
    Shrink,
}

impl Kernel {
    /// The name of its twin function and of its WGSL function.
    pub const fn name(self) -> &'static str {
        match self {
            Kernel::BondForces => "bond_forces",
            Kernel::BreakCheck => "break_check",
            Kernel::FrontEnd => "front_end",
            Kernel::WallContacts => "wall_contacts",
            Kernel::YieldCheck => "yield_check",
            Kernel::Integrate => "integrate",
            Kernel::Shrink => "shrink",
        }
    }
}

/// Phase 1: one invocation per bond, each writing only its own bond.
pub const BOND_PASSES: [Kernel; 3] = [Kernel::BondForces, Kernel::BreakCheck, Kernel::FrontEnd];

/// Phase 2: one invocation per element, each writing only its own element.
pub const ELEMENT_PASSES: [Kernel; 4] = [
    Kernel::WallContacts,
    Kernel::YieldCheck,
    Kernel::Integrate,
    Kernel::Shrink,
];

/// A time step: the bond passes, a barrier, the element passes, a barrier.
pub const PASSES: [&[Kernel]; 2] = [&BOND_PASSES, &ELEMENT_PASSES];
