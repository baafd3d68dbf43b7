//! The vectorised bond pass: the twin's `bond_forces` and `break_check` per bond, in the twin's
//! order of operations, over a run of bonds whose ends step by one element (contiguous slices of
//! the element arrays, no gathers).
//!
//! A run is walked in three loops rather than one: the geometry (a square root and three
//! divisions per bond), the forces with the break check, and the slide of broken bonds, which
//! runs only where the run has one (and the scene has shear springs). Each value is still the
//! twin's expression, so the results are the same bit for bit; what changes is the length of
//! each loop's body. One loop over the whole bond was about 140 AVX2 instructions per 4 bonds
//! with a chain of a square root and three divisions through it, so the core held less than
//! two iterations in flight and waited on that chain (removing stores or divisions from it
//! gained almost nothing); shorter bodies let it overlap several. Measured on the 2-core Zen 3 VM, small_k2's first 3000 compressive steps
//! on one thread, median of 6: 3.52e7 element-steps/s as one loop, 4.37e7 as three.

use super::features::Features;
use super::numbering::BondRun;
use super::simd::{call, pos, sel, versions};
use super::soa::{force_on_second, BondsMut, ElemsRef};
use super::state::FastModel;
use crate::base::real::Real;
use crate::model::state::status;

/// The parameters the bond loop reads.
#[derive(Clone, Copy)]
struct BondParams<T> {
    kn: T,
    ks: T,
    fb: T,
    fs0: T,
    mu_p: T,
}

/// Bond forces and break check of one run (`out` holds exactly the run's bonds); returns the breaks.
pub fn bond_run<T: Real, F: Features>(
    m: &FastModel<T>,
    f: F,
    e: &ElemsRef<'_, T>,
    r: BondRun,
    out: BondsMut<'_, T>,
    avx2: bool,
) -> u32 {
    let p = m.params();
    let bp = BondParams {
        kn: p.kn,
        ks: p.ks,
        fb: p.fb,
        fs0: p.fs0,
        mu_p: p.mu_p,
    };
    let n = r.len;
    let (i0, j0, b0) = (r.i0, r.j0, r.start);
    let o = out;
    call!(
        avx2,
        geometry_loop_base,
        geometry_loop_avx2,
        (
            &e.ux[i0..i0 + n],
            &e.uy[i0..i0 + n],
            &e.ux[j0..j0 + n],
            &e.uy[j0..j0 + n],
            &e.dr[i0..i0 + n],
            &e.dr[j0..j0 + n],
            &m.r0x[b0..b0 + n],
            &m.r0y[b0..b0 + n],
            &m.l0[b0..b0 + n],
            &m.ov0[b0..b0 + n],
            &mut *o.nx,
            &mut *o.ny,
            &mut *o.xn,
            &mut *o.ut,
        )
    );
    let (broke, any_broken) = call!(
        avx2,
        break_loop_base,
        break_loop_avx2,
        (
            bp,
            f,
            &*o.nx,
            &*o.ny,
            &*o.xn,
            &*o.ut,
            &*o.slip,
            &mut *o.status,
            &mut *o.fn_,
            &mut *o.fs,
            &mut *o.fx,
            &mut *o.fy,
        )
    );
    if f.shear() && any_broken {
        call!(
            avx2,
            slide_loop_base,
            slide_loop_avx2,
            (bp, o.nx, o.ny, o.ut, o.status, o.fn_, o.fs, o.slip, o.fx, o.fy)
        );
    }
    broke
}

versions!(fn geometry_loop => geometry_loop_base, geometry_loop_avx2 <T: Real> (
    uxi: &[T], uyi: &[T], uxj: &[T], uyj: &[T], dri: &[T], drj: &[T],
    r0x: &[T], r0y: &[T], l0: &[T], ov0: &[T],
    nx: &mut [T], ny: &mut [T], xn: &mut [T], ut: &mut [T],
) -> ());

versions!(fn break_loop => break_loop_base, break_loop_avx2 <T: Real, F: Features> (
    bp: BondParams<T>, f: F,
    nx: &[T], ny: &[T], xn: &[T], ut: &[T], slip: &[T],
    st: &mut [u32], fn_: &mut [T], fs: &mut [T], fx: &mut [T], fy: &mut [T],
) -> (u32, bool));

versions!(fn slide_loop => slide_loop_base, slide_loop_avx2 <T: Real> (
    bp: BondParams<T>,
    nx: &[T], ny: &[T], ut: &[T], st: &[u32],
    fn_: &[T], fs: &mut [T], slip: &mut [T], fx: &mut [T], fy: &mut [T],
) -> ());

/// The twin's `bond_forces`, its geometry: the bond's normal, its overlap and its shear
/// displacement.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn geometry_loop<T: Real>(
    uxi: &[T],
    uyi: &[T],
    uxj: &[T],
    uyj: &[T],
    dri: &[T],
    drj: &[T],
    r0x: &[T],
    r0y: &[T],
    l0: &[T],
    ov0: &[T],
    nx: &mut [T],
    ny: &mut [T],
    xn: &mut [T],
    ut: &mut [T],
) {
    let two = T::of(2.0);
    let n = uxi.len();
    let (uyi, uxj, uyj, dri, drj) = (&uyi[..n], &uxj[..n], &uyj[..n], &dri[..n], &drj[..n]);
    let (r0x, r0y, l0, ov0) = (&r0x[..n], &r0y[..n], &l0[..n], &ov0[..n]);
    let (nx, ny, xn, ut) = (&mut nx[..n], &mut ny[..n], &mut xn[..n], &mut ut[..n]);
    for k in 0..n {
        let dux = uxj[k] - uxi[k];
        let duy = uyj[k] - uyi[k];
        let (rx, ry) = (r0x[k], r0y[k]);
        let dx = rx + dux;
        let dy = ry + duy;
        let len = (dx * dx + dy * dy).sqrt();
        let stretch = (two * (rx * dux + ry * duy) + (dux * dux + duy * duy)) / (len + l0[k]);
        let (n0, n1) = (dx / len, dy / len);
        nx[k] = n0;
        ny[k] = n1;
        xn[k] = ov0[k] - (dri[k] + drj[k]) - stretch;
        ut[k] = dux * -n1 + duy * n0;
    }
}

/// The twin's `bond_forces`, its elastic forces, and `break_check` up to the slide: the state,
/// Fn, the elastic Fs and the force on the second element as if nothing slides. Returns the
/// breaks and whether any bond of the run is broken (then [`slide_loop`] finishes the run).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn break_loop<T: Real, F: Features>(
    bp: BondParams<T>,
    f: F,
    nx: &[T],
    ny: &[T],
    xn: &[T],
    ut: &[T],
    slip: &[T],
    st: &mut [u32],
    fn_: &mut [T],
    fs: &mut [T],
    fx: &mut [T],
    fy: &mut [T],
) -> (u32, bool) {
    let BondParams {
        kn,
        ks,
        fb,
        fs0,
        mu_p,
    } = bp;
    let n = nx.len();
    let (ny, xn, ut, slip) = (&ny[..n], &xn[..n], &ut[..n], &slip[..n]);
    let (st, fn_, fs) = (&mut st[..n], &mut fn_[..n], &mut fs[..n]);
    let (fx, fy) = (&mut fx[..n], &mut fy[..n]);
    let mut broke = 0u32;
    // A count, not a `bool` or-ed per bond: LLVM vectorises a sum reduction here and left the
    // loop scalar with the `bool` (seen in the AVX2 build: no ymm register at all).
    let mut n_broken = 0u32;
    for k in 0..n {
        let (x, s0) = (xn[k], st[k]);
        let intact0 = s0 & status::STATE_MASK == status::INTACT;
        let fn_c = kn * pos(x);
        let fn1 = sel(intact0, kn * x, fn_c);
        let fs1 = if f.shear() {
            ks * (ut[k] - slip[k])
        } else {
            T::ZERO
        };
        let (tb, sb) = if f.breakage() {
            let tb = intact0 & (-fn1 > fb);
            let sb = if f.shear() {
                let limit = if f.tension_limit_fs0() {
                    sel(fn1 < T::ZERO, fs0, fs0 + mu_p * fn1)
                } else {
                    fs0 + mu_p * fn1
                };
                intact0 & !tb & (fs1.abs() > limit)
            } else {
                false
            };
            (tb, sb)
        } else {
            (false, false)
        };
        let state = sel(
            tb,
            status::BROKEN_TENSION,
            sel(sb, status::BROKEN_SHEAR, s0 & status::STATE_MASK),
        );
        let broken = state != status::INTACT;
        n_broken += broken as u32;
        let fn2 = sel(broken, fn_c, fn1);
        let now = tb | sb;
        st[k] = state | sel(now, status::BROKE_NOW, 0);
        broke += now as u32;
        fn_[k] = fn2;
        fs[k] = fs1;
        (fx[k], fy[k]) = force_on_second(fn2, fs1, nx[k], ny[k]);
    }
    (broke, n_broken > 0)
}

/// The twin's `break_check`, its slide: a broken bond whose |Fs| exceeds μp·Fn is held at the
/// limit, the slip offset taking up the excess; the force on the second element follows.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn slide_loop<T: Real>(
    bp: BondParams<T>,
    nx: &[T],
    ny: &[T],
    ut: &[T],
    st: &[u32],
    fn_: &[T],
    fs: &mut [T],
    slip: &mut [T],
    fx: &mut [T],
    fy: &mut [T],
) {
    let BondParams { ks, mu_p, .. } = bp;
    let n = nx.len();
    let (ny, ut, st, fn_) = (&ny[..n], &ut[..n], &st[..n], &fn_[..n]);
    let (fs, slip, fx, fy) = (&mut fs[..n], &mut slip[..n], &mut fx[..n], &mut fy[..n]);
    for k in 0..n {
        let (fn2, fs1) = (fn_[k], fs[k]);
        let broken = st[k] & status::STATE_MASK != status::INTACT;
        let limit = mu_p * fn2;
        let slide = broken & (fs1.abs() > limit);
        let fs2 = sel(slide, sel(fs1 > T::ZERO, limit, -limit), fs1);
        slip[k] = sel(slide, ut[k] - fs2 / ks, slip[k]);
        fs[k] = fs2;
        (fx[k], fy[k]) = force_on_second(fn2, fs2, nx[k], ny[k]);
    }
}
