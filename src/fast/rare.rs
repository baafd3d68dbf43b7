//! The element and bond work that runs rarely or only under some readings, scalar: the yield
//! cap with its shrink (the default reading checks it once per compressive step; the check is
//! the twin's own, [`cap_check`], over the fast layout), the front-end marks, and the boundary
//! layer's walls.

use super::soa::{BondsMut, BondsRef, ElemsMut, ElemsRef};
use super::state::FastModel;
use crate::base::real::Real;
use crate::cpu::front_end::{compacted_neighbours, front_marks};
use crate::cpu::radius_loss;
use crate::cpu::yield_check::{cap_check, CapBonds};
use crate::model::state::StepCtx;
use crate::model::switches::Switches;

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
    shrink(k, m, e);
    compacts
}

/// The twin's `shrink` for index `k` of `e`: one compaction more where this step has an
/// event, its radius loss kept with it.
#[inline(always)]
pub fn shrink<T: Real>(k: usize, m: &FastModel<T>, e: &mut ElemsMut<'_, T>) {
    if e.event[k] != 0 {
        e.compactions[k] += 1;
        e.dr[k] = radius_loss(e.compactions[k], m.params().shrink);
    }
}

fn adj<T>(m: &FastModel<T>, i: usize) -> &[u32] {
    let s = &m.model.adj_start;
    &m.layout.adj[s[i] as usize..s[i + 1] as usize]
}

/// The fast layout's bonds as the twin's cap check reads them: entries index fast bonds, whose
/// event code is that of the twin bond they are a permutation of.
struct FastBonds<'a, 'b, T> {
    m: &'a FastModel<T>,
    b: &'a BondsRef<'b, T>,
}

impl<T: Real> CapBonds<T> for FastBonds<'_, '_, T> {
    #[inline(always)]
    fn entries(&self, i: usize) -> &[u32] {
        adj(self.m, i)
    }
    #[inline(always)]
    fn force(&self, e: u32) -> (T, T, u32) {
        let fb = (e >> 1) as usize;
        (self.b.fn_[fb], self.b.fs[fb], self.b.status[fb])
    }
    #[inline(always)]
    fn code(&self, e: u32) -> u32 {
        1 + self.m.layout.perm[(e >> 1) as usize]
    }
    #[inline(always)]
    fn other(&self, e: u32) -> usize {
        self.m.ends[(e >> 1) as usize][(1 - (e & 1)) as usize] as usize
    }
}

/// The twin's `yield_check` on the fast layout: the twin's own check ([`cap_check`]), its
/// result written into the fast arrays.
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
    let walls = [e.w0[k], e.w1[k], e.w2[k], e.w3[k]];
    let view = FastBonds { m, b };
    let (compactions, mut armed) = (e.compactions[k], e.armed[k]);
    let c = cap_check(
        i,
        &m.model,
        sw,
        ctx.check_cap,
        &view,
        walls,
        compactions,
        &mut armed,
    );
    e.armed[k] = armed;
    match c {
        Some(c) => {
            e.event[k] = c.event;
            e.ev_fn[k] = c.ev_fn;
            e.ev_fs[k] = c.ev_fs;
            e.runner[k] = c.runner;
            e.runner_r[k] = c.runner_r;
            true
        }
        None => false,
    }
}

/// The twin's `front_end` for fast bonds (its rule and its count, [`front_marks`] and
/// [`compacted_neighbours`], over the fast layout) `start..start + out.status.len()`.
pub fn front_end<T: Real>(
    m: &FastModel<T>,
    e: &ElemsRef<'_, T>,
    start: usize,
    out: &mut BondsMut<'_, T>,
) {
    let max = m.params().max_compactions;
    let other = |entry: u32| m.ends[(entry >> 1) as usize][(1 - (entry & 1)) as usize] as usize;
    let compacted = |j: usize| e.compactions[j] > 0;
    for (k, st) in out.status.iter_mut().enumerate() {
        let [i, j] = m.ends[start + k].map(|x| x as usize);
        let open_i = e.compactions[i] < max;
        let open_j = e.compactions[j] < max;
        let n_i = compacted_neighbours(adj(m, i), other, j, compacted);
        let n_j = compacted_neighbours(adj(m, j), other, i, compacted);
        *st |= front_marks(open_i, open_j, n_i, n_j);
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
