//! The fast path's time step, stated against the twin's pass table
//! ([`crate::engine::passes::PASSES`]): which kernels it fuses into one loop, and the one kernel it
//! moves.
//!
//! * Bonds: `bond_forces` and `break_check` run together in [`super::bonds::bond_run`],
//!   vectorised over runs of bonds, as three short loops per run (the geometry; the forces
//!   with the break check; the slide, where the run has a broken bond); `front_end` follows as
//!   in the twin.
//! * Elements: the wall springs (`wall_contacts`) are summed inside the vectorised
//!   `integrate` ([`super::elements`]), from the positions before the update as the twin's
//!   `wall_contacts` reads them; under the boundary layer [`super::rare::boundary_layer`] writes
//!   the reactions after the update, where the twin's `integrate` writes them too.
//! * **Moved:** `yield_check` runs after `integrate` (with `shrink` after it, as in the twin),
//!   so that a compressive step's one cap check (the default reading) is a separate, rare loop.
//!   That is sound because neither reads what the other writes: `integrate` reads no event,
//!   runner or triggering force and the radius it reads is last step's (the shrink comes after
//!   both in either order); the yield check reads the bond forces of phase 1, which phase 2
//!   leaves alone, and the wall forces, which under wall springs are the ones computed before
//!   the update. Under the boundary layer the reactions are written after the update, so the
//!   yield check would read this step's instead of the twin's last step's: `cap_on_walls` is
//!   therefore off under the boundary layer (`switches.rs`), which `debug_assert!`
//!   ([`check_moved_yield`]) holds the element phase to.

use crate::engine::passes::Kernel::{self, *};
use crate::model::switches::Switches;

/// The kernels one loop of the fast path runs, in the order it runs them, and where.
#[derive(Debug, Clone, Copy)]
pub struct Fused {
    pub kernels: &'static [Kernel],
    pub by: &'static str,
}

/// Phase 1 as the fast path runs it.
pub const BOND_LOOPS: [Fused; 2] = [
    Fused {
        kernels: &[BondForces, BreakCheck],
        by: "fast::bonds::bond_run",
    },
    Fused {
        kernels: &[FrontEnd],
        by: "fast::rare::front_end",
    },
];

/// Phase 2 as the fast path runs it.
pub const ELEMENT_LOOPS: [Fused; 2] = [
    Fused {
        kernels: &[WallContacts, Integrate],
        by: "fast::elements::{force_sums, integrate}, fast::rare::boundary_layer",
    },
    Fused {
        kernels: &[YieldCheck, Shrink],
        by: "fast::rare::yield_and_shrink",
    },
];

/// The one reordering against the twin's table: `.0` runs right after `.1` instead of before it.
pub const MOVED: (Kernel, Kernel) = (YieldCheck, Integrate);

/// The invariant that makes [`MOVED`] sound (module doc): no cap check through a wall whose
/// force is written after the update.
#[inline(always)]
pub fn check_moved_yield(sw: &Switches) {
    debug_assert!(
        sw.wall_springs || !sw.cap_on_walls,
        "the fast path checks the cap after integrate, which reads the boundary layer's \
         reactions of this step where the twin reads last step's: cap_on_walls must be off \
         under the boundary layer"
    );
}

/// The kernels of `loops` in the order they run.
pub fn flattened(loops: &[Fused]) -> Vec<Kernel> {
    loops
        .iter()
        .flat_map(|f| f.kernels.iter().copied())
        .collect()
}

/// The twin's `passes` with [`MOVED`] applied.
pub fn twin_with_moves(passes: &[Kernel]) -> Vec<Kernel> {
    let mut order: Vec<Kernel> = passes.iter().copied().filter(|&k| k != MOVED.0).collect();
    if let Some(at) = order.iter().position(|&k| k == MOVED.1) {
        if passes.contains(&MOVED.0) {
            order.insert(at + 1, MOVED.0);
        }
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::passes::{BOND_PASSES, ELEMENT_PASSES};

    #[test]
    fn the_fast_loops_are_the_twins_passes_with_one_stated_move() {
        assert_eq!(flattened(&BOND_LOOPS), BOND_PASSES.to_vec(), "bond phase");
        assert_eq!(
            flattened(&ELEMENT_LOOPS),
            twin_with_moves(&ELEMENT_PASSES),
            "element phase"
        );
        assert_ne!(twin_with_moves(&ELEMENT_PASSES), ELEMENT_PASSES.to_vec());
    }
}
