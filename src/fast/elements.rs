//! The vectorised element pass: the force sums of the twin's `integrate` (each element's bonds in
//! `Model::adj` order, from slices at constant offsets), then `wall_contacts` and velocity Verlet
//! with the Kahan-summed displacement.

use super::features::Features;
use super::numbering::ElemRun;
use super::simd::{call, pos, versions};
use super::soa::{BondsRef, ElemsMut};
use super::state::FastModel;
use crate::base::real::Real;
use crate::model::state::StepCtx;

/// The force sums of one element run into `e.sx`, `e.sy` (whose index 0 is element `base`), in
/// the twin's order: from +0, each bond added or subtracted in `Model::adj` order.
///
/// Runs of up to six slots (every run of the close-packed lattice) are summed in one pass,
/// each element's sum held in a register through its slots: `s − b` is `s + (−1)·b` exactly
/// in IEEE arithmetic, so a sign per slot keeps the twin's sums bit for bit. Longer slot lists
/// (a lattice with more neighbours) take a pass per slot.
pub fn force_sums<T: Real>(
    b: &BondsRef<'_, T>,
    r: &ElemRun,
    base: usize,
    e: &mut ElemsMut<'_, T>,
    avx2: bool,
) {
    let n = r.len;
    let at = r.first - base;
    let sx = &mut e.sx[at..at + n];
    let sy = &mut e.sy[at..at + n];
    macro_rules! fused {
        ($k:literal) => {{
            let mut from = [0usize; $k];
            let mut sign = [T::ZERO; $k];
            for (q, s) in r.slots.iter().enumerate() {
                from[q] = (r.first as isize + s.offset) as usize;
                sign[q] = if s.plus { T::ONE } else { -T::ONE };
            }
            call!(
                avx2,
                fused_base,
                fused_avx2,
                (sx, sy, b.fx, b.fy, from, sign)
            )
        }};
    }
    match r.slots.len() {
        0 => {
            sx.fill(T::ZERO);
            sy.fill(T::ZERO);
        }
        1 => fused!(1),
        2 => fused!(2),
        3 => fused!(3),
        4 => fused!(4),
        5 => fused!(5),
        6 => fused!(6),
        _ => {
            sx.fill(T::ZERO);
            sy.fill(T::ZERO);
            for s in &r.slots {
                let from = (r.first as isize + s.offset) as usize;
                let (bx, by) = (&b.fx[from..from + n], &b.fy[from..from + n]);
                if s.plus {
                    call!(avx2, add_base, add_avx2, (&mut *sx, &mut *sy, bx, by));
                } else {
                    call!(avx2, sub_base, sub_avx2, (&mut *sx, &mut *sy, bx, by));
                }
            }
        }
    }
}

versions!(fn fused => fused_base, fused_avx2 <T: Real; const K> (
    sx: &mut [T], sy: &mut [T], bx: &[T], by: &[T], from: [usize; K], sign: [T; K],
) -> ());

/// Each element's sum over its `K` slots: bond `from[q] + k` for element `k`, times `sign[q]`.
#[inline(always)]
fn fused<T: Real, const K: usize>(
    sx: &mut [T],
    sy: &mut [T],
    bx: &[T],
    by: &[T],
    from: [usize; K],
    sign: [T; K],
) {
    let n = sx.len();
    let sy = &mut sy[..n];
    let cx: [&[T]; K] = std::array::from_fn(|q| &bx[from[q]..from[q] + n]);
    let cy: [&[T]; K] = std::array::from_fn(|q| &by[from[q]..from[q] + n]);
    for k in 0..n {
        let (mut ax, mut ay) = (T::ZERO, T::ZERO);
        for q in 0..K {
            ax += sign[q] * cx[q][k];
            ay += sign[q] * cy[q][k];
        }
        sx[k] = ax;
        sy[k] = ay;
    }
}

versions!(fn add => add_base, add_avx2 <T: Real> (sx: &mut [T], sy: &mut [T], bx: &[T], by: &[T]) -> ());
versions!(fn sub => sub_base, sub_avx2 <T: Real> (sx: &mut [T], sy: &mut [T], bx: &[T], by: &[T]) -> ());

#[inline(always)]
fn add<T: Real>(sx: &mut [T], sy: &mut [T], bx: &[T], by: &[T]) {
    let n = sx.len();
    let (sy, bx, by) = (&mut sy[..n], &bx[..n], &by[..n]);
    for k in 0..n {
        sx[k] += bx[k];
        sy[k] += by[k];
    }
}

#[inline(always)]
fn sub<T: Real>(sx: &mut [T], sy: &mut [T], bx: &[T], by: &[T]) {
    let n = sx.len();
    let (sy, bx, by) = (&mut sy[..n], &bx[..n], &by[..n]);
    for k in 0..n {
        sx[k] -= bx[k];
        sy[k] -= by[k];
    }
}

/// The parameters the element loop reads.
#[derive(Clone, Copy)]
struct ElemParams<T> {
    kw: T,
    eta: T,
    mass: T,
    dt: T,
    weight: T,
    half_dt: T,
    half_dt_dt: T,
    wd: [T; 4],
}

/// Wall contacts and velocity Verlet of elements `base..base + e.ux.len()`, after [`force_sums`].
/// Without wall springs the boundary layer's reactions and prescribed motion are applied
/// afterwards by [`super::rare::boundary_layer`].
pub fn integrate<T: Real, F: Features>(
    m: &FastModel<T>,
    f: F,
    ctx: &StepCtx<T>,
    base: usize,
    e: ElemsMut<'_, T>,
    avx2: bool,
) {
    let p = m.params();
    let n = e.ux.len();
    let half_dt = T::HALF * p.dt;
    let ep = ElemParams {
        kw: p.kw,
        eta: p.eta,
        mass: p.mass,
        dt: p.dt,
        weight: p.mass * p.gravity,
        half_dt,
        half_dt_dt: half_dt * p.dt,
        wd: ctx.wall_disp,
    };
    let g = |w: usize| &m.gap[w][base..base + n];
    call!(
        avx2,
        elem_loop_base,
        elem_loop_avx2,
        (
            ep,
            f,
            g(0),
            g(1),
            g(2),
            g(3),
            e.dr,
            e.sx,
            e.sy,
            e.ux,
            e.uy,
            e.cx,
            e.cy,
            e.vx,
            e.vy,
            e.ax,
            e.ay,
            e.w0,
            e.w1,
            e.w2,
            e.w3,
        )
    )
}

versions!(fn elem_loop => elem_loop_base, elem_loop_avx2 <T: Real, F: Features> (
    ep: ElemParams<T>, f: F,
    g0: &[T], g1: &[T], g2: &[T], g3: &[T], dr: &[T], sx: &[T], sy: &[T],
    ux: &mut [T], uy: &mut [T], cx: &mut [T], cy: &mut [T],
    vx: &mut [T], vy: &mut [T], ax: &mut [T], ay: &mut [T],
    w0: &mut [T], w1: &mut [T], w2: &mut [T], w3: &mut [T],
) -> ());

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn elem_loop<T: Real, F: Features>(
    ep: ElemParams<T>,
    f: F,
    g0: &[T],
    g1: &[T],
    g2: &[T],
    g3: &[T],
    dr: &[T],
    sx: &[T],
    sy: &[T],
    ux: &mut [T],
    uy: &mut [T],
    cx: &mut [T],
    cy: &mut [T],
    vx: &mut [T],
    vy: &mut [T],
    ax: &mut [T],
    ay: &mut [T],
    w0: &mut [T],
    w1: &mut [T],
    w2: &mut [T],
    w3: &mut [T],
) {
    let ElemParams {
        kw,
        eta,
        mass,
        dt,
        weight,
        half_dt,
        half_dt_dt,
        wd,
    } = ep;
    let n = ux.len();
    let (g0, g1, g2, g3) = (&g0[..n], &g1[..n], &g2[..n], &g3[..n]);
    let (dr, sx, sy) = (&dr[..n], &sx[..n], &sy[..n]);
    let (uy, cx, cy) = (&mut uy[..n], &mut cx[..n], &mut cy[..n]);
    let (vx, vy, ax, ay) = (&mut vx[..n], &mut vy[..n], &mut ax[..n], &mut ay[..n]);
    let (w0, w1, w2, w3) = (&mut w0[..n], &mut w1[..n], &mut w2[..n], &mut w3[..n]);
    for k in 0..n {
        let mut f0 = sx[k];
        let mut f1 = sy[k];
        if f.wall_springs() {
            // wall_contacts, from the displacement before this step's update.
            let d = dr[k];
            let wa = kw * pos(wd[0] - g0[k] - d - ux[k]);
            let wb = kw * pos(wd[1] - g1[k] - d + ux[k]);
            let wc = kw * pos(wd[2] - g2[k] - d - uy[k]);
            let we = kw * pos(wd[3] - g3[k] - d + uy[k]);
            w0[k] = wa;
            w1[k] = wb;
            w2[k] = wc;
            w3[k] = we;
            f0 += wa - wb;
            f1 += wc - we;
        }
        f0 -= eta * vx[k];
        f1 -= eta * vy[k];
        if f.gravity() {
            f1 -= weight;
        }
        verlet(
            f0, mass, dt, half_dt, half_dt_dt, &mut ux[k], &mut cx[k], &mut vx[k], &mut ax[k],
        );
        verlet(
            f1, mass, dt, half_dt, half_dt_dt, &mut uy[k], &mut cy[k], &mut vy[k], &mut ay[k],
        );
    }
}

/// One component of the twin's velocity Verlet with the Kahan-summed displacement.
#[expect(clippy::too_many_arguments, reason = "one component's scalars")]
#[inline(always)]
fn verlet<T: Real>(
    f: T,
    mass: T,
    dt: T,
    half_dt: T,
    half_dt_dt: T,
    u: &mut T,
    comp: &mut T,
    v: &mut T,
    a: &mut T,
) {
    let a_new = f / mass;
    *v += half_dt * (*a + a_new);
    *a = a_new;
    let inc = *v * dt + half_dt_dt * a_new;
    let y = inc - *comp;
    let sum = *u + y;
    *comp = (sum - *u) - y;
    *u = sum;
}
