//! Twin of `shaders/bond_forces.wgsl`: normal and shear force of each bond from the current displacements.
//!
//! One invocation per bond.

use super::{dot, radius_loss};
use crate::base::real::Real;
use crate::model::state::{status, BondForce, ElemFlags, Kin, Model};
use crate::model::switches::Switches;

/// Computes the bond's geometry and its elastic forces before any break or
/// slide (that is [`super::break_check`](fn@super::break_check)). The stretch |x_j − x_i| − L0 is
/// formed as (2·r0·Δu + Δu·Δu)/(L + L0), which has no cancellation in float32
/// (docs/model.md §8). The shear displacement is the tangential part of Δu = u_j − u_i
/// in the current tangent plane minus the slip offset: a total, not an
/// incremental sum, so it does not drift.
#[inline(always)]
pub fn bond_forces<T: Real>(
    b: usize,
    model: &Model<T>,
    sw: &Switches,
    kin: &[Kin<T>],
    flags: &[ElemFlags],
    bond_status: u32,
    out: &mut BondForce<T>,
) {
    let p = &model.params;
    let [i, j] = model.bond_ends[b];
    let (i, j) = (i as usize, j as usize);
    let ui = kin[i].u;
    let uj = kin[j].u;
    let du = [uj[0] - ui[0], uj[1] - ui[1]];
    let r0 = model.bond_r0[b];
    let [l0, overlap0] = model.bond_geo[b];
    let d = [r0[0] + du[0], r0[1] + du[1]];
    let len = dot(d, d).sqrt();
    let stretch = (T::of(2.0) * dot(r0, du) + dot(du, du)) / (len + l0);
    let shrunk =
        radius_loss(flags[i].compactions, p.shrink) + radius_loss(flags[j].compactions, p.shrink);
    let xn = overlap0 - shrunk - stretch;
    let n = [d[0] / len, d[1] / len];
    let t = [-n[1], n[0]];
    let ut = dot(du, t);
    let intact = bond_status & status::STATE_MASK == status::INTACT;
    out.fn_ = if intact {
        p.kn * xn
    } else {
        p.kn * xn.max(T::ZERO)
    };
    out.fs = if sw.shear {
        p.ks * (ut - out.slip)
    } else {
        T::ZERO
    };
    if sw.cap_pre_slide {
        out.fs_elastic = out.fs;
    }
    out.n = n;
    out.xn = xn;
    out.ut = ut;
}
