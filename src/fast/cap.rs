//! The element and bond work that runs rarely or only under some readings, scalar and written
//! as the twin: the yield cap with its shrink (the default reading checks it once per
//! compressive step), the front-end marks, and the boundary layer's walls.

use super::soa::{BondsMut, BondsRef, ElemsMut, ElemsRef};
use super::state::FastModel;
use crate::cpu::radius_loss;
use crate::cpu::yield_check::{rank, TIE};
use crate::real::Real;
use crate::state::{status, StepCtx, WALL_EVENT};
use crate::switches::Switches;

/// The twin's `yield_check` and `shrink` for element `i` (index `k` of `e`); returns whether it compacts.
#[inline(never)]
pub fn yield_and_shrink<T: Real>(
    i: usize,
    k: usize,
    m: &FastModel<T>,
    sw: &Switches,
    ctx: &StepCtx<T>,
    b: &BondsRef<'_, T>,
    e: &mut ElemsMut<'_, T>,
) -> bool {
    let compacts = yield_check(i, k, m, sw, ctx, b, e);
    if e.event[k] != 0 {
        e.compactions[k] += 1;
        e.dr[k] = radius_loss(e.compactions[k], m.params().shrink);
    }
    compacts
}

fn inv_k<T: Real>(m: &FastModel<T>, sw: &Switches, i: usize) -> T {
    if sw.per_element_k {
        m.model.elem_inv_k[i]
    } else {
        m.params().inv_k
    }
}

fn adj<T>(m: &FastModel<T>, i: usize) -> &[u32] {
    let s = &m.model.adj_start;
    &m.layout.adj[s[i] as usize..s[i + 1] as usize]
}

fn yield_check<T: Real>(
    i: usize,
    k: usize,
    m: &FastModel<T>,
    sw: &Switches,
    ctx: &StepCtx<T>,
    b: &BondsRef<'_, T>,
    e: &mut ElemsMut<'_, T>,
) -> bool {
    if !sw.cap {
        return false;
    }
    e.event[k] = 0;
    let ff = m.model.elem_ff[i];
    let ff2 = ff * ff;
    let inv_k = inv_k(m, sw, i);
    let mut best_q = T::ZERO;
    let mut best = 0u32;
    let mut best_fn = T::ZERO;
    let mut best_fs = T::ZERO;
    let mut top_q = [T::ZERO; 2];
    let mut top = [0u32; 2];
    let mut at_cap = false;
    for &en in adj(m, i) {
        let fb = (en >> 1) as usize;
        let code = 1 + m.layout.perm[fb];
        let (fn_, fs) = (b.fn_[fb], b.fs[fb]);
        let intact = b.status[fb] & status::STATE_MASK == status::INTACT;
        if fn_ > T::ZERO && (!sw.intact_trigger || intact) {
            let s = if sw.cap_shear { fs * inv_k } else { T::ZERO };
            let q = fn_ * fn_ + s * s;
            rank(q, code, &mut top_q, &mut top);
            if q >= ff2 {
                at_cap = true;
                if q > best_q && may_shrink(i, en, q, ff2, m, sw, b) {
                    best_q = q;
                    best = code;
                    best_fn = fn_;
                    best_fs = fs.abs();
                }
            }
        }
    }
    if sw.cap_on_walls {
        let wall = [e.w0[k], e.w1[k], e.w2[k], e.w3[k]];
        for (w, &fw) in wall.iter().enumerate() {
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
        e.armed[k] = 1;
    }
    let allowed = ctx.check_cap
        && e.compactions[k] < m.params().max_compactions
        && (!sw.repeat_after_relief || e.armed[k] == 1);
    if allowed && best != 0 {
        e.event[k] = best;
        e.ev_fn[k] = best_fn;
        e.ev_fs[k] = best_fs;
        let r = if top[0] == best { 1 } else { 0 };
        e.runner[k] = top[r];
        e.runner_r[k] = top_q[r] / ff2;
        if sw.repeat_after_relief {
            e.armed[k] = 0;
        }
        return true;
    }
    false
}

/// The twin's `may_shrink`, with `en` an entry of the fast adjacency.
fn may_shrink<T: Real>(
    i: usize,
    en: u32,
    q_i: T,
    ff2_i: T,
    m: &FastModel<T>,
    sw: &Switches,
    b: &BondsRef<'_, T>,
) -> bool {
    if sw.shrink_front_end {
        let st = b.status[(en >> 1) as usize];
        let mine = status::FRONT_I << (en & 1);
        let both = status::FRONT_I | status::FRONT_J;
        if st & mine == 0 {
            return false;
        }
        if st & both != both {
            return true;
        }
        return more_loaded(i, en, q_i, ff2_i, m, sw, b);
    }
    !sw.shrink_one_end || more_loaded(i, en, q_i, ff2_i, m, sw, b)
}

/// The twin's `more_loaded`.
fn more_loaded<T: Real>(
    i: usize,
    en: u32,
    q_i: T,
    ff2_i: T,
    m: &FastModel<T>,
    sw: &Switches,
    b: &BondsRef<'_, T>,
) -> bool {
    let fb = (en >> 1) as usize;
    let j = m.ends[fb][(1 - (en & 1)) as usize] as usize;
    let (fn_, fs) = (b.fn_[fb], b.fs[fb]);
    let ff_j = m.model.elem_ff[j];
    let s = if sw.cap_shear {
        fs * inv_k(m, sw, j)
    } else {
        T::ZERO
    };
    let q_j = fn_ * fn_ + s * s;
    let lhs = q_i * (ff_j * ff_j);
    let rhs = q_j * ff2_i;
    if (lhs - rhs).abs() > T::of(TIE) * lhs.max(rhs) {
        return lhs > rhs;
    }
    let (load_i, load_j) = (compressive_load(i, m, b), compressive_load(j, m, b));
    if (load_i - load_j).abs() > T::of(TIE) * load_i.max(load_j) {
        return load_i > load_j;
    }
    true
}

fn compressive_load<T: Real>(i: usize, m: &FastModel<T>, b: &BondsRef<'_, T>) -> T {
    let mut load = T::ZERO;
    for &en in adj(m, i) {
        load += b.fn_[(en >> 1) as usize].max(T::ZERO);
    }
    load
}

/// The twin's `front_end` for fast bonds `start..start + out.status.len()`.
pub fn front_end<T: Real>(
    m: &FastModel<T>,
    e: &ElemsRef<'_, T>,
    start: usize,
    out: &mut BondsMut<'_, T>,
) {
    let max = m.params().max_compactions;
    let compacted = |i: usize, other: usize| -> u32 {
        let mut n = 0;
        for &en in adj(m, i) {
            let j = m.ends[(en >> 1) as usize][(1 - (en & 1)) as usize] as usize;
            if j != other && e.compactions[j] > 0 {
                n += 1;
            }
        }
        n
    };
    for (k, st) in out.status.iter_mut().enumerate() {
        let [i, j] = m.ends[start + k].map(|x| x as usize);
        let open_i = e.compactions[i] < max;
        let open_j = e.compactions[j] < max;
        let n_i = compacted(i, j);
        let n_j = compacted(j, i);
        let mut marks = 0;
        if open_i && (!open_j || n_i <= n_j) {
            marks |= status::FRONT_I;
        }
        if open_j && (!open_i || n_j <= n_i) {
            marks |= status::FRONT_J;
        }
        *st |= marks;
    }
}

/// The twin's boundary layer (no wall springs) for elements `base..base + e.ux.len()`, after
/// [`super::elements::integrate`]: the reactions from the bond-force sums, and the prescribed motion.
pub fn boundary_layer<T: Real>(
    m: &FastModel<T>,
    ctx: &StepCtx<T>,
    base: usize,
    e: &mut ElemsMut<'_, T>,
) {
    for k in 0..e.ux.len() {
        let fixed = m.model.elem_fixed[base + k];
        if fixed == 0 {
            continue;
        }
        let (f0, f1) = (e.sx[k], e.sy[k]);
        let r = [-f0, f0, -f1, f1];
        let wall: [&mut T; 4] = [&mut e.w0[k], &mut e.w1[k], &mut e.w2[k], &mut e.w3[k]];
        for (w, slot) in wall.into_iter().enumerate() {
            *slot = if fixed & (1 << w) != 0 { r[w] } else { T::ZERO };
        }
        let next = ctx.wall_disp_next;
        let prescribed = [next[0], -next[1], next[2], -next[3]];
        for (w, &to) in prescribed.iter().enumerate() {
            if fixed & (1 << w) != 0 {
                if w / 2 == 0 {
                    (e.ux[k], e.cx[k], e.vx[k], e.ax[k]) = (to, T::ZERO, T::ZERO, T::ZERO);
                } else {
                    (e.uy[k], e.cy[k], e.vy[k], e.ay[k]) = (to, T::ZERO, T::ZERO, T::ZERO);
                }
            }
        }
    }
}
