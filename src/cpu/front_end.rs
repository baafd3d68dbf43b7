//! Twin of `shaders/front_end.wgsl`: which end of a bond is ahead of the band (reading `shrink = front_end`).
//!
//! One invocation per bond, after [`super::break_check`]. It reads the element
//! flags in the bond phase, where nobody writes them, so the marks do not
//! depend on the order in which the element phase visits elements.

use crate::real::Real;
use crate::state::{status, ElemFlags, Model};
use crate::switches::Switches;

/// Compacted neighbours of element `e`, not counting `other` (its partner on the bond).
#[inline(always)]
fn compacted_neighbours<T: Real>(
    e: usize,
    other: usize,
    model: &Model<T>,
    flags: &[ElemFlags],
) -> u32 {
    let mut n = 0;
    for &entry in &model.adj[model.adj_start[e] as usize..model.adj_start[e + 1] as usize] {
        let b = (entry >> 1) as usize;
        let j = model.bond_ends[b][(1 - (entry & 1)) as usize] as usize;
        if j != other && flags[j].compactions > 0 {
            n += 1;
        }
    }
    n
}

/// Marks the front end(s) of bond `b` in its status: the end with fewer
/// compacted neighbours (the partner not counted) is ahead of the band, and
/// only it may shrink through this bond. An end that has used up its
/// compactions cannot be the front. On a tie both ends are marked and
/// `yield_check` lets the more loaded one shrink (both on an exact tie).
#[inline(always)]
pub fn front_end<T: Real>(
    b: usize,
    model: &Model<T>,
    sw: &Switches,
    flags: &[ElemFlags],
    bond_status: &mut u32,
) {
    if !sw.shrink_front_end {
        return;
    }
    let [i, j] = model.bond_ends[b].map(|e| e as usize);
    let max = model.params.max_compactions;
    let open_i = flags[i].compactions < max;
    let open_j = flags[j].compactions < max;
    let n_i = compacted_neighbours(i, j, model, flags);
    let n_j = compacted_neighbours(j, i, model, flags);
    let mut marks = 0;
    if open_i && (!open_j || n_i <= n_j) {
        marks |= status::FRONT_I;
    }
    if open_j && (!open_i || n_j <= n_i) {
        marks |= status::FRONT_J;
    }
    *bond_status |= marks;
}
