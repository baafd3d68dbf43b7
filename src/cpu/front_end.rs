//! Twin of `shaders/front_end.wgsl`: which end of a bond is ahead of the band (reading `shrink = front_end`).
//!
//! One invocation per bond, after [`super::break_check`](fn@super::break_check). It reads the element
//! flags in the bond phase, where nobody writes them, so the marks do not
//! depend on the order in which the element phase visits elements.

use crate::base::real::Real;
use crate::model::state::{status, ElemFlags, Model};
use crate::model::switches::Switches;

/// Compacted neighbours of an element whose bond entries are `entries`, not counting `skip`
/// (its partner on the bond): `other(entry)` is the element across an entry and
/// `compacted(j)` whether it has compacted. Shared by the twin and the fast path, each over
/// its own layout.
#[inline(always)]
pub fn compacted_neighbours(
    entries: &[u32],
    other: impl Fn(u32) -> usize,
    skip: usize,
    compacted: impl Fn(usize) -> bool,
) -> u32 {
    let mut n = 0;
    for &entry in entries {
        let j = other(entry);
        if j != skip && compacted(j) {
            n += 1;
        }
    }
    n
}

/// The front-end marks of a bond whose ends are open (`open_*`: compactions left) and have
/// `n_*` compacted neighbours: the end with fewer is ahead of the band; a tie marks both.
/// The rule itself, shared by the twin and the fast path.
#[inline(always)]
pub fn front_marks(open_i: bool, open_j: bool, n_i: u32, n_j: u32) -> u32 {
    let mut marks = 0;
    if open_i && (!open_j || n_i <= n_j) {
        marks |= status::FRONT_I;
    }
    if open_j && (!open_i || n_j <= n_i) {
        marks |= status::FRONT_J;
    }
    marks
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
    let entries =
        |e: usize| &model.adj[model.adj_start[e] as usize..model.adj_start[e + 1] as usize];
    let other =
        |entry: u32| model.bond_ends[(entry >> 1) as usize][(1 - (entry & 1)) as usize] as usize;
    let compacted = |j: usize| flags[j].compactions > 0;
    let n_i = compacted_neighbours(entries(i), other, j, compacted);
    let n_j = compacted_neighbours(entries(j), other, i, compacted);
    let marks = front_marks(open_i, open_j, n_i, n_j);
    *bond_status |= marks;
}
