//! Twin of `shaders/shrink.wgsl`: applies this step's compaction to the element's radius.
//!
//! One invocation per element, last in the time step, so the smaller radius
//! acts from the next time step's bond forces on.

use crate::model::state::ElemFlags;

/// One compaction reduces the radius by ε·R0; the radius is stored as the
/// compaction count, so it stays exact over any number of steps. Mass is unchanged.
#[inline(always)]
pub fn shrink(flags: &mut ElemFlags) {
    if flags.event != 0 {
        flags.compactions += 1;
    }
}
