//! Twin of `shaders/integrate.wgsl`: gathers an element's forces and advances it by velocity Verlet.
//!
//! One invocation per element, after [`super::yield_check`](fn@super::yield_check).

use crate::base::real::Real;
use crate::model::state::{BondForce, ElemFlags, Kin, Model, StepContacts, StepCtx};
use crate::model::switches::Switches;

/// Velocity Verlet in MatDEM's order (docs/model.md §5), rotated so that one time
/// step needs a single pass over the elements: this step's forces (damping
/// with the velocity of the start of the step) give a′ = F/m and
/// v += ½·dt·(a + a′); then the next step's position u += v·dt + ½·a′·dt²
/// is taken at once. The addition to u is Kahan-compensated, since over 10⁶
/// steps its increments fall below float32's spacing of u.
///
/// Forces are gathered over the element's bonds in their fixed order (no
/// atomics), so the sum does not depend on threads or workgroups.
#[expect(
    clippy::too_many_arguments,
    reason = "one argument per array the kernel binds"
)]
#[inline(always)]
pub fn integrate<T: Real>(
    i: usize,
    model: &Model<T>,
    sw: &Switches,
    ctx: &StepCtx<T>,
    bonds: &[BondForce<T>],
    flags: &ElemFlags,
    kin: &mut Kin<T>,
    contacts: &mut StepContacts<T>,
) {
    let p = &model.params;
    let mut f = [T::ZERO; 2];
    let (start, end) = (model.adj_start[i] as usize, model.adj_start[i + 1] as usize);
    for &e in &model.adj[start..end] {
        let bf = bonds[(e >> 1) as usize];
        // Force on the second element: Fn·n − Fs·t with t = (−n_y, n_x); the first gets its negative.
        let fx = bf.fn_ * bf.n[0] + bf.fs * bf.n[1];
        let fy = bf.fn_ * bf.n[1] - bf.fs * bf.n[0];
        if e & 1 == 1 {
            f[0] += fx;
            f[1] += fy;
        } else {
            f[0] -= fx;
            f[1] -= fy;
        }
    }
    let fixed = if sw.wall_springs {
        0
    } else {
        model.elem_fixed[i]
    };
    if fixed != 0 {
        // Reactions that hold the boundary layer on its walls.
        let r = [-f[0], f[0], -f[1], f[1]];
        for w in 0..4 {
            contacts.wall[w] = if fixed & (1 << w) != 0 { r[w] } else { T::ZERO };
        }
    }
    if sw.wall_springs {
        f[0] += contacts.wall[0] - contacts.wall[1];
        f[1] += contacts.wall[2] - contacts.wall[3];
    }
    if sw.wall_elements {
        // The wall elements also push along their walls (`contacts.wall` holds the normal parts).
        let we = super::wall_elements::forces(i, model, ctx, kin, flags);
        f[0] += we[2][1] + we[3][1];
        f[1] += we[0][1] + we[1][1];
    }
    f[0] -= p.eta * kin.v[0];
    f[1] -= p.eta * kin.v[1];
    if sw.gravity {
        f[1] -= p.mass * p.gravity;
    }
    let half_dt = T::HALF * p.dt;
    for c in 0..2 {
        let a_new = f[c] / p.mass;
        kin.v[c] += half_dt * (kin.a[c] + a_new);
        kin.a[c] = a_new;
        let inc = kin.v[c] * p.dt + half_dt * p.dt * a_new;
        // Kahan summation of u.
        let y = inc - kin.u_comp[c];
        let sum = kin.u[c] + y;
        kin.u_comp[c] = (sum - kin.u[c]) - y;
        kin.u[c] = sum;
    }
    if fixed != 0 {
        let next = ctx.wall_disp_next;
        let prescribed = [next[0], -next[1], next[2], -next[3]];
        for w in 0..4 {
            if fixed & (1 << w) != 0 {
                let c = w / 2;
                kin.u[c] = prescribed[w];
                kin.u_comp[c] = T::ZERO;
                kin.v[c] = T::ZERO;
                kin.a[c] = T::ZERO;
            }
        }
    }
}
