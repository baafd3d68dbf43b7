//! Twin of `shaders/yield_check.wgsl`: has one of the element's compressive contacts reached its own cap?
//!
//! One invocation per element, after every bond's [`super::break_check`](fn@super::break_check) (docs/model.md §4).

use crate::base::real::Real;
use crate::model::state::{
    status, BondForce, ElemFlags, Kin, Model, StepContacts, StepCtx, WALL_EVENT,
};
use crate::model::switches::Switches;

/// The left side of an element's cap on a contact: Fn² + (|Fs|·(1/k))², or Fn² alone where the
/// scene compiles the shear term out. The one place the cap's formula is written in Rust: the
/// twin, the fast path ([`cap_check`]), the quasi-static host step and the tip records use it.
/// It takes the switches, so that a new cap shape is a switch read here and in the WGSL's
/// `cap_q`, with no caller changed.
#[inline(always)]
pub fn cap_q<T: Real>(fn_: T, fs: T, inv_k: T, sw: &Switches) -> T {
    let s = if sw.cap_shear { fs * inv_k } else { T::ZERO };
    fn_ * fn_ + s * s
}

/// 1/k of element i: its own under `cap.k_strips`, else the scene's.
#[inline(always)]
pub fn inv_k<T: Real>(model: &Model<T>, sw: &Switches, i: usize) -> T {
    if sw.per_element_k {
        model.elem_inv_k[i]
    } else {
        model.params.inv_k
    }
}

/// What the cap check reads of the bonds around an element, in either state layout (the twin's
/// arrays of structs, the fast path's structure of arrays), so that the check is written once.
pub trait CapBonds<T: Real> {
    /// Element i's bond entries (bond index << 1 | which end i is), in bond order.
    fn entries(&self, i: usize) -> &[u32];
    /// Fn and Fs of entry `e`'s bond as the cap reads them, and its status word.
    fn force(&self, e: u32) -> (T, T, u32);
    /// The event code of entry `e`'s bond: 1 + its index in the twin's bond order.
    fn code(&self, e: u32) -> u32;
    /// The other end of entry `e`'s bond.
    fn other(&self, e: u32) -> usize;
}

/// The twin's own arrays.
struct TwinBonds<'a, T> {
    model: &'a Model<T>,
    bonds: &'a [BondForce<T>],
    bond_status: &'a [u32],
    pre_slide: bool,
}

impl<T: Real> CapBonds<T> for TwinBonds<'_, T> {
    #[inline(always)]
    fn entries(&self, i: usize) -> &[u32] {
        let s = &self.model.adj_start;
        &self.model.adj[s[i] as usize..s[i + 1] as usize]
    }
    #[inline(always)]
    fn force(&self, e: u32) -> (T, T, u32) {
        let b = (e >> 1) as usize;
        let f = self.bonds[b];
        let fs = if self.pre_slide { f.fs_elastic } else { f.fs };
        (f.fn_, fs, self.bond_status[b])
    }
    #[inline(always)]
    fn code(&self, e: u32) -> u32 {
        1 + (e >> 1)
    }
    #[inline(always)]
    fn other(&self, e: u32) -> usize {
        self.model.bond_ends[(e >> 1) as usize][(1 - (e & 1)) as usize] as usize
    }
}

/// A compaction the cap check decided: the trigger's code and force, the runner-up's code and
/// cap ratio.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Compaction<T> {
    pub event: u32,
    pub ev_fn: T,
    pub ev_fs: T,
    pub runner: u32,
    pub runner_r: T,
}

/// The cap of element i is Fn² + (|Fs|·(1/k_i))² ≥ Ff_i² on a contact with
/// Fn > 0; with k = ∞ (1/k = 0) it is Fn ≥ Ff_i. Of the contacts at the cap
/// that may shrink this end (see `may_shrink`) the one with the largest left
/// side triggers (the first in bond order on a tie). The compaction is
/// recorded in `flags.event` and applied by [`super::shrink`](fn@super::shrink); the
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
    // With wall elements the cap sees each wall element's contact force; a wall's largest.
    let walls = if sw.cap_on_walls && sw.wall_elements {
        let f = super::wall_elements::forces(i, model, ctx, kin, flags);
        std::array::from_fn(|w| f[w][2])
    } else {
        contacts.wall
    };
    let view = TwinBonds {
        model,
        bonds,
        bond_status,
        pre_slide: sw.cap_pre_slide,
    };
    let (compactions, mut armed) = (flags.compactions, flags.armed);
    let c = cap_check(
        i,
        model,
        sw,
        ctx.check_cap,
        &view,
        walls,
        compactions,
        &mut armed,
    );
    flags.armed = armed;
    match c {
        Some(c) => {
            flags.event = c.event;
            contacts.ev_fn = c.ev_fn;
            contacts.ev_fs = c.ev_fs;
            flags.runner = c.runner;
            contacts.runner_r = c.runner_r;
            true
        }
        None => false,
    }
}

/// The cap check of element i over `bonds` and its four wall contact forces `walls`: the
/// compaction it triggers, if `check_cap` and the element has compactions left
/// (`compactions`) and (under `repeat_after_relief`) is `armed`, which this re-arms off the
/// cap and disarms on a compaction. Shared by the twin and the fast path.
#[expect(clippy::too_many_arguments, reason = "the element's inputs, each once")]
#[inline(always)]
pub fn cap_check<T: Real, B: CapBonds<T>>(
    i: usize,
    model: &Model<T>,
    sw: &Switches,
    check_cap: bool,
    bonds: &B,
    walls: [T; 4],
    compactions: u32,
    armed: &mut u32,
) -> Option<Compaction<T>> {
    let ff = model.elem_ff[i];
    let ff2 = ff * ff;
    let inv_k = inv_k(model, sw, i);
    let mut best_q = T::ZERO;
    let mut best = 0u32;
    let mut best_fn = T::ZERO;
    let mut best_fs = T::ZERO;
    // The two largest left sides over all compressive contacts, for the runner-up.
    let mut top_q = [T::ZERO; 2];
    let mut top = [0u32; 2];
    let mut at_cap = false;
    for &e in bonds.entries(i) {
        let (fn_, fs, st) = bonds.force(e);
        let intact = st & status::STATE_MASK == status::INTACT;
        if fn_ > T::ZERO && (!sw.intact_trigger || intact) {
            let q_raw = cap_q(fn_, fs, inv_k, sw);
            let code = bonds.code(e);
            // Reading `cap_strength = "weaker_end"`: the contact's cap is min(Ff_i, Ff_j); its
            // left side is rescaled to this element's Ff, so that ranking and the cap test
            // below compare ratios. Where i is the weaker end nothing changes, bit for bit.
            let (q, ff2_c) = if sw.cap_weaker_end {
                let ff_j = model.elem_ff[bonds.other(e)];
                if ff_j < ff {
                    (q_raw * (ff2 / (ff_j * ff_j)), ff_j * ff_j)
                } else {
                    (q_raw, ff2)
                }
            } else {
                (q_raw, ff2)
            };
            rank(q, code, &mut top_q, &mut top);
            if q >= ff2 {
                at_cap = true;
                if q > best_q && may_shrink(i, e, q_raw, ff2_c, model, sw, bonds) {
                    best_q = q;
                    best = code;
                    best_fn = fn_;
                    best_fs = fs.abs();
                }
            }
        }
    }
    if sw.cap_on_walls {
        for (w, &fw) in walls.iter().enumerate() {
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
        *armed = 1;
    }
    let allowed = check_cap
        && compactions < model.params.max_compactions
        && (!sw.repeat_after_relief || *armed == 1);
    if !(allowed && best != 0) {
        return None;
    }
    let r = if top[0] == best { 1 } else { 0 };
    if sw.repeat_after_relief {
        *armed = 0;
    }
    Some(Compaction {
        event: best,
        ev_fn: best_fn,
        ev_fs: best_fs,
        runner: top[r],
        runner_r: top_q[r] / ff2,
    })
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
#[inline(always)]
fn may_shrink<T: Real, B: CapBonds<T>>(
    i: usize,
    e: u32,
    q_i: T,
    ff2_i: T,
    model: &Model<T>,
    sw: &Switches,
    bonds: &B,
) -> bool {
    if sw.shrink_front_end {
        let st = bonds.force(e).2;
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
fn more_loaded<T: Real, B: CapBonds<T>>(
    i: usize,
    e: u32,
    q_i: T,
    ff2_i: T,
    model: &Model<T>,
    sw: &Switches,
    bonds: &B,
) -> bool {
    let j = bonds.other(e);
    let (fn_, fs, _) = bonds.force(e);
    let ff_j = if sw.cap_weaker_end {
        model.elem_ff[j].min(model.elem_ff[i])
    } else {
        model.elem_ff[j]
    };
    let q_j = cap_q(fn_, fs, inv_k(model, sw, j), sw);
    let lhs = q_i * (ff_j * ff_j);
    let rhs = q_j * ff2_i;
    if (lhs - rhs).abs() > T::of(TIE) * lhs.max(rhs) {
        return lhs > rhs;
    }
    let (load_i, load_j) = (compressive_load(i, bonds), compressive_load(j, bonds));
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
fn compressive_load<T: Real, B: CapBonds<T>>(i: usize, bonds: &B) -> T {
    let mut load = T::ZERO;
    for &e in bonds.entries(i) {
        load += bonds.force(e).0.max(T::ZERO);
    }
    load
}
