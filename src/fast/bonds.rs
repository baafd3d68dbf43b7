//! The vectorised bond pass: the twin's `bond_forces` and `break_check` per bond, in the twin's
//! order of operations, over a run of bonds whose ends step by one element (contiguous slices of
//! the element arrays, no gathers).

use super::features::Features;
use super::layout::BondRun;
use super::simd::{call, pos, sel, versions};
use super::soa::{BondsMut, ElemsRef};
use super::state::FastModel;
use crate::real::Real;
use crate::state::status;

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
        bond_loop_base,
        bond_loop_avx2,
        (
            bp,
            f,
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
            o.fn_,
            o.fs,
            o.nx,
            o.ny,
            o.xn,
            o.ut,
            o.slip,
            o.status,
            o.fx,
            o.fy,
        )
    )
}

versions!(fn bond_loop => bond_loop_base, bond_loop_avx2 <T: Real, F: Features> (
    bp: BondParams<T>, f: F,
    uxi: &[T], uyi: &[T], uxj: &[T], uyj: &[T], dri: &[T], drj: &[T],
    r0x: &[T], r0y: &[T], l0: &[T], ov0: &[T],
    fn_: &mut [T], fs: &mut [T], nx: &mut [T], ny: &mut [T], xn: &mut [T], ut: &mut [T],
    slip: &mut [T], st: &mut [u32], fx: &mut [T], fy: &mut [T],
) -> u32);

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn bond_loop<T: Real, F: Features>(
    bp: BondParams<T>,
    f: F,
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
    fn_: &mut [T],
    fs: &mut [T],
    nx: &mut [T],
    ny: &mut [T],
    xn: &mut [T],
    ut: &mut [T],
    slip: &mut [T],
    st: &mut [u32],
    fx: &mut [T],
    fy: &mut [T],
) -> u32 {
    let BondParams {
        kn,
        ks,
        fb,
        fs0,
        mu_p,
    } = bp;
    let two = T::of(2.0);
    let n = uxi.len();
    let (uyi, uxj, uyj, dri, drj) = (&uyi[..n], &uxj[..n], &uyj[..n], &dri[..n], &drj[..n]);
    let (r0x, r0y, l0, ov0) = (&r0x[..n], &r0y[..n], &l0[..n], &ov0[..n]);
    let (fn_, fs, nx, ny) = (&mut fn_[..n], &mut fs[..n], &mut nx[..n], &mut ny[..n]);
    let (xn, ut, slip, st) = (&mut xn[..n], &mut ut[..n], &mut slip[..n], &mut st[..n]);
    let (fx, fy) = (&mut fx[..n], &mut fy[..n]);
    let mut broke = 0u32;
    for k in 0..n {
        // bond_forces
        let dux = uxj[k] - uxi[k];
        let duy = uyj[k] - uyi[k];
        let (rx, ry) = (r0x[k], r0y[k]);
        let dx = rx + dux;
        let dy = ry + duy;
        let len = (dx * dx + dy * dy).sqrt();
        let stretch = (two * (rx * dux + ry * duy) + (dux * dux + duy * duy)) / (len + l0[k]);
        let x = ov0[k] - (dri[k] + drj[k]) - stretch;
        let (n0, n1) = (dx / len, dy / len);
        let u_t = dux * -n1 + duy * n0;
        let s0 = st[k];
        let intact0 = s0 & status::STATE_MASK == status::INTACT;
        let fn_c = kn * pos(x);
        let fn1 = sel(intact0, kn * x, fn_c);
        let slip0 = slip[k];
        let fs1 = if f.shear() {
            ks * (u_t - slip0)
        } else {
            T::ZERO
        };
        // break_check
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
        let fn2 = sel(broken, fn_c, fn1);
        let (fs2, slip2) = if f.shear() {
            let limit = mu_p * fn2;
            let slide = broken & (fs1.abs() > limit);
            let fs2 = sel(slide, sel(fs1 > T::ZERO, limit, -limit), fs1);
            (fs2, sel(slide, u_t - fs2 / ks, slip0))
        } else {
            (fs1, slip0)
        };
        let now = tb | sb;
        st[k] = state | sel(now, status::BROKE_NOW, 0);
        broke += now as u32;
        fn_[k] = fn2;
        fs[k] = fs2;
        nx[k] = n0;
        ny[k] = n1;
        xn[k] = x;
        ut[k] = u_t;
        slip[k] = slip2;
        (fx[k], fy[k]) = force_on_second(fn2, fs2, n0, n1);
    }
    broke
}

/// A bond's force on its second element, `Fn·n − Fs·t`, as the twin's `integrate` forms it
/// (kept per bond for the element phase's sums).
#[inline(always)]
pub fn force_on_second<T: Real>(fn_: T, fs: T, n0: T, n1: T) -> (T, T) {
    (fn_ * n0 + fs * n1, fn_ * n1 - fs * n0)
}
