//! Twin of `shaders/break_check.wgsl`: tension and shear breakage of intact bonds, sliding of broken ones.
//!
//! One invocation per bond, after [`super::bond_forces`](fn@super::bond_forces).

use crate::base::real::Real;
use crate::model::state::{status, BondForce, Model};
use crate::model::switches::Switches;

/// Breaks an intact bond whose tension exceeds Fb (−Fn > Fb, i.e. Xn < −Xb)
/// or whose |Fs| exceeds its Coulomb limit; a broken contact then carries
/// Fn = Kn·max(Xn, 0) and slides with |Fs| held at μp·max(Fn, 0), the slip
/// offset taking up the excess. Returns whether the bond broke in this call.
#[inline(always)]
pub fn break_check<T: Real>(
    model: &Model<T>,
    sw: &Switches,
    force: &mut BondForce<T>,
    bond_status: &mut u32,
) -> bool {
    let p = &model.params;
    let mut state = *bond_status & status::STATE_MASK;
    let mut broke = false;
    if sw.breakage && state == status::INTACT {
        if -force.fn_ > p.fb {
            state = status::BROKEN_TENSION;
            broke = true;
        } else if sw.shear {
            let limit = if sw.tension_limit_fs0 && force.fn_ < T::ZERO {
                p.fs0
            } else {
                p.fs0 + p.mu_p * force.fn_
            };
            if force.fs.abs() > limit {
                state = status::BROKEN_SHEAR;
                broke = true;
            }
        }
    }
    if state != status::INTACT {
        force.fn_ = p.kn * force.xn.max(T::ZERO);
        if sw.shear {
            let limit = p.mu_p * force.fn_;
            if force.fs.abs() > limit {
                force.fs = if force.fs > T::ZERO { limit } else { -limit };
                force.slip = force.ut - force.fs / p.ks;
            }
        }
    }
    *bond_status = state | if broke { status::BROKE_NOW } else { 0 };
    broke
}
