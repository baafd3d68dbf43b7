//! Twin of `shaders/yield_check.wgsl`: has one of the element's compressive contacts reached its own cap?
//!
//! One invocation per element, after every bond's [`super::break_check`] (MODEL §4).

use crate::real::Real;
use crate::state::{Aux, BondForce, ElemFlags, Model, StepCtx, WALL_EVENT};
use crate::switches::Switches;

/// The cap of element i is Fn² + (|Fs|·(1/k_i))² ≥ Ff_i² on a contact with
/// Fn > 0; with k = ∞ (1/k = 0) it is Fn ≥ Ff_i. Of the contacts at the cap
/// the one with the largest left side triggers (the first in bond order on a
/// tie). The compaction is recorded in `flags.event` and applied by
/// [`super::shrink`]. Returns whether the element compacts in this step.
#[inline(always)]
pub fn yield_check<T: Real>(
    i: usize,
    model: &Model<T>,
    sw: &Switches,
    ctx: &StepCtx<T>,
    bonds: &[BondForce<T>],
    flags: &mut ElemFlags,
    aux: &mut Aux<T>,
) -> bool {
    if !sw.cap {
        return false;
    }
    flags.event = 0;
    let ff = model.elem_ff[i];
    let ff2 = ff * ff;
    let inv_k = if sw.per_element_k {
        model.elem_inv_k[i]
    } else {
        model.params.inv_k
    };
    let mut best_q = T::ZERO;
    let mut best = 0u32;
    let mut best_fn = T::ZERO;
    let mut best_fs = T::ZERO;
    let mut at_cap = false;
    let (start, end) = (model.adj_start[i] as usize, model.adj_start[i + 1] as usize);
    for &e in &model.adj[start..end] {
        let b = (e >> 1) as usize;
        let f = bonds[b];
        if f.fn_ > T::ZERO {
            let s = if sw.cap_shear { f.fs * inv_k } else { T::ZERO };
            let q = f.fn_ * f.fn_ + s * s;
            if q >= ff2 {
                at_cap = true;
                if q > best_q && (!sw.shrink_one_end || more_loaded(i, e, q, ff2, model, sw, bonds))
                {
                    best_q = q;
                    best = 1 + b as u32;
                    best_fn = f.fn_;
                    best_fs = f.fs.abs();
                }
            }
        }
    }
    if sw.cap_on_walls {
        for w in 0..4 {
            let fw = aux.wall[w];
            let q = fw * fw;
            if q >= ff2 {
                at_cap = true;
                if q > best_q {
                    best_q = q;
                    best = WALL_EVENT | w as u32;
                    best_fn = fw;
                    best_fs = T::ZERO;
                }
            }
        }
    }
    if sw.repeat_after_relief && !at_cap {
        flags.armed = 1;
    }
    let allowed = ctx.check_cap
        && flags.compactions < model.params.max_compactions
        && (!sw.repeat_after_relief || flags.armed == 1);
    if allowed && best != 0 {
        flags.event = best;
        aux.ev_fn = best_fn;
        aux.ev_fs = best_fs;
        if sw.repeat_after_relief {
            flags.armed = 0;
        }
        return true;
    }
    false
}

/// Reading `shrink = more_loaded_end`: is element i (with cap value `q_i`) the
/// more loaded end of bond entry `e`? Ratios q/Ff² are compared as
/// cross-products; a tie goes to the larger sum of compressive Fn, and a tie of
/// both counts for both ends.
fn more_loaded<T: Real>(
    i: usize,
    e: u32,
    q_i: T,
    ff2_i: T,
    model: &Model<T>,
    sw: &Switches,
    bonds: &[BondForce<T>],
) -> bool {
    let b = (e >> 1) as usize;
    let j = model.bond_ends[b][(1 - (e & 1)) as usize] as usize;
    let f = bonds[b];
    let ff_j = model.elem_ff[j];
    let inv_k_j = if sw.per_element_k {
        model.elem_inv_k[j]
    } else {
        model.params.inv_k
    };
    let s = if sw.cap_shear {
        f.fs * inv_k_j
    } else {
        T::ZERO
    };
    let q_j = f.fn_ * f.fn_ + s * s;
    let lhs = q_i * (ff_j * ff_j);
    let rhs = q_j * ff2_i;
    if lhs != rhs {
        return lhs > rhs;
    }
    compressive_load(i, model, bonds) >= compressive_load(j, model, bonds)
}

/// Sum of max(Fn, 0) over an element's bonds, in bond order.
fn compressive_load<T: Real>(i: usize, model: &Model<T>, bonds: &[BondForce<T>]) -> T {
    let (start, end) = (model.adj_start[i] as usize, model.adj_start[i + 1] as usize);
    let mut load = T::ZERO;
    for &e in &model.adj[start..end] {
        load += bonds[(e >> 1) as usize].fn_.max(T::ZERO);
    }
    load
}
