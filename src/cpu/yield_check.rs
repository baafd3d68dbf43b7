//! Twin of `shaders/yield_check.wgsl`: has one of the element's compressive contacts reached its own cap?
//!
//! One invocation per element, after every bond's [`super::break_check`] (docs/model.md §4).

use crate::real::Real;
use crate::state::{status, BondForce, ElemFlags, Kin, Model, StepContacts, StepCtx, WALL_EVENT};
use crate::switches::Switches;

/// The cap of element i is Fn² + (|Fs|·(1/k_i))² ≥ Ff_i² on a contact with
/// Fn > 0; with k = ∞ (1/k = 0) it is Fn ≥ Ff_i. Of the contacts at the cap
/// that may shrink this end (see [`may_shrink`]) the one with the largest left
/// side triggers (the first in bond order on a tie). The compaction is
/// recorded in `flags.event` and applied by [`super::shrink`]; the
/// contact with the next largest left side (at the cap or not) is recorded as
/// the runner-up for the tip record. Returns whether the element compacts.
#[expect(
    clippy::too_many_arguments,
    reason = "one argument per array the kernel binds"
)]
#[inline(always)]
pub fn yield_check<T: Real>(
    i: usize,
    model: &Model<T>,
    sw: &Switches,
    ctx: &StepCtx<T>,
    bonds: &[BondForce<T>],
    bond_status: &[u32],
    kin: &Kin<T>,
    flags: &mut ElemFlags,
    contacts: &mut StepContacts<T>,
) -> bool {
    if !sw.cap {
        return false;
    }
    flags.event = 0;
    // Off the check's time steps nothing below is written unless `repeat_after_relief` re-arms
    // the element, so the twin skips the contact loop there (the WGSL evaluates and discards
    // it: the same values either way).
    if !ctx.check_cap && !sw.repeat_after_relief {
        return false;
    }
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
    // The two largest left sides over all compressive contacts, for the runner-up.
    let mut top_q = [T::ZERO; 2];
    let mut top = [0u32; 2];
    let mut at_cap = false;
    let (start, end) = (model.adj_start[i] as usize, model.adj_start[i + 1] as usize);
    for &e in &model.adj[start..end] {
        let b = (e >> 1) as usize;
        let f = bonds[b];
        let intact = bond_status[b] & status::STATE_MASK == status::INTACT;
        if f.fn_ > T::ZERO && (!sw.intact_trigger || intact) {
            let fs = if sw.cap_pre_slide { f.fs_elastic } else { f.fs };
            let s = if sw.cap_shear { fs * inv_k } else { T::ZERO };
            let q_raw = f.fn_ * f.fn_ + s * s;
            // Reading `cap_strength = "weaker_end"`: the contact's cap is min(Ff_i, Ff_j); its
            // left side is rescaled to this element's Ff, so that ranking and the cap test
            // below compare ratios. Where i is the weaker end nothing changes, bit for bit.
            let (q, ff2_c) = if sw.cap_weaker_end {
                let j = model.bond_ends[b][(1 - (e & 1)) as usize] as usize;
                let ff_j = model.elem_ff[j];
                if ff_j < ff {
                    (q_raw * (ff2 / (ff_j * ff_j)), ff_j * ff_j)
                } else {
                    (q_raw, ff2)
                }
            } else {
                (q_raw, ff2)
            };
            rank(q, 1 + b as u32, &mut top_q, &mut top);
            if q >= ff2 {
                at_cap = true;
                if q > best_q && may_shrink(i, e, q_raw, ff2_c, model, sw, bonds, bond_status) {
                    best_q = q;
                    best = 1 + b as u32;
                    best_fn = f.fn_;
                    best_fs = fs.abs();
                }
            }
        }
    }
    if sw.cap_on_walls {
        // With wall elements the cap sees each wall element's contact force; a wall's largest.
        let walls = if sw.wall_elements {
            let f = super::wall_elements::forces(i, model, ctx, kin, flags);
            std::array::from_fn(|w| f[w][2])
        } else {
            contacts.wall
        };
        for w in 0..4 {
            let fw = walls[w];
            let q = fw * fw;
            if fw > T::ZERO {
                rank(q, WALL_EVENT | w as u32, &mut top_q, &mut top);
            }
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
        contacts.ev_fn = best_fn;
        contacts.ev_fs = best_fs;
        let r = if top[0] == best { 1 } else { 0 };
        flags.runner = top[r];
        contacts.runner_r = top_q[r] / ff2;
        if sw.repeat_after_relief {
            flags.armed = 0;
        }
        return true;
    }
    false
}

/// Keeps the two largest left sides `q` (first in order on a tie) and their contact codes.
#[inline(always)]
pub(crate) fn rank<T: Real>(q: T, code: u32, top_q: &mut [T; 2], top: &mut [u32; 2]) {
    if q > top_q[0] {
        top_q[1] = top_q[0];
        top[1] = top[0];
        top_q[0] = q;
        top[0] = code;
    } else if q > top_q[1] {
        top_q[1] = q;
        top[1] = code;
    }
}

/// Whether element i may shrink through bond entry `e` (with cap value `q_i`)
/// under the shrink reading: every element always; `more_loaded_end` if i is
/// the more loaded end; `front_end` if `front_end` marked i as the bond's
/// front end, and on a tie of marks if i is the more loaded end.
#[expect(clippy::too_many_arguments, reason = "the arrays the kernel binds")]
#[inline(always)]
fn may_shrink<T: Real>(
    i: usize,
    e: u32,
    q_i: T,
    ff2_i: T,
    model: &Model<T>,
    sw: &Switches,
    bonds: &[BondForce<T>],
    bond_status: &[u32],
) -> bool {
    if sw.shrink_front_end {
        let st = bond_status[(e >> 1) as usize];
        let mine = status::FRONT_I << (e & 1);
        let both = status::FRONT_I | status::FRONT_J;
        if st & mine == 0 {
            return false;
        }
        if st & both != both {
            return true;
        }
        return more_loaded(i, e, q_i, ff2_i, model, sw, bonds);
    }
    !sw.shrink_one_end || more_loaded(i, e, q_i, ff2_i, model, sw, bonds)
}

/// Reading `shrink = more_loaded_end`: is element i (with cap value `q_i`) the
/// more loaded end of bond entry `e`? Ratios q/Ff² are compared as
/// cross-products; a tie (within [`TIE`]) goes to the larger sum of compressive Fn,
/// and a tie of both counts for both ends.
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
    let ff_j = if sw.cap_weaker_end {
        model.elem_ff[j].min(model.elem_ff[i])
    } else {
        model.elem_ff[j]
    };
    let fs = if sw.cap_pre_slide { f.fs_elastic } else { f.fs };
    let inv_k_j = if sw.per_element_k {
        model.elem_inv_k[j]
    } else {
        model.params.inv_k
    };
    let s = if sw.cap_shear { fs * inv_k_j } else { T::ZERO };
    let q_j = f.fn_ * f.fn_ + s * s;
    let lhs = q_i * (ff_j * ff_j);
    let rhs = q_j * ff2_i;
    if (lhs - rhs).abs() > T::of(TIE) * lhs.max(rhs) {
        return lhs > rhs;
    }
    let (load_i, load_j) = (
        compressive_load(i, model, bonds),
        compressive_load(j, model, bonds),
    );
    if (load_i - load_j).abs() > T::of(TIE) * load_i.max(load_j) {
        return load_i > load_j;
    }
    true
}

/// Relative difference below which two ends count as tied. A mirror-symmetric bond is tied
/// exactly in exact arithmetic, but float32 keeps the mirror only to about 1e-7 of a force
/// (measured 8.2e-8 before the first compaction), and the GPU's and the CPU's last bits
/// differ after thousands of steps: a tolerance far above both keeps the tie a tie on both.
pub const TIE: f64 = 1e-5;

/// Sum of max(Fn, 0) over an element's bonds, in bond order.
fn compressive_load<T: Real>(i: usize, model: &Model<T>, bonds: &[BondForce<T>]) -> T {
    let (start, end) = (model.adj_start[i] as usize, model.adj_start[i + 1] as usize);
    let mut load = T::ZERO;
    for &e in &model.adj[start..end] {
        load += bonds[(e >> 1) as usize].fn_.max(T::ZERO);
    }
    load
}
