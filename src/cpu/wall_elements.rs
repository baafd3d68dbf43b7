//! Walls made of elements (reading `wall_stiffness = "wall_elements"`, CPU reference only).
//!
//! MatDEM builds its boxes from rows of fixed, unbonded wall elements spaced 0.8·d apart
//! (docs/model.md §10). Here each wall is such a row of elements of diameter d, driven as the
//! plane wall is (it translates along its normal by the wall displacement, never along itself).
//! A contact with a wall element is frictionless: a compression-only spring Kw along the line
//! of centres. Because the row is bumpy on the scale of d, a boundary element is pushed
//! sideways as well as inwards, and elements at different offsets along the row carry
//! different loads: the wall is no longer the same for every boundary element.
//!
//! Placement, decided here (the paper's lattice is regular, MatDEM's boxes are not): each row
//! is centred on its wall, so the model stays mirror-symmetric, and lies as close as it can
//! without overlap, so the boundary elements nearest to a wall element touch it at the start
//! and the others start with a gap (the placement is [`crate::model::lattice::wall_elements`]). On the small model's top and bottom walls the boundary
//! elements sit 0.1·d or 0.3·d from the nearest wall element (in pairs): the first touch, the
//! second start 39 µm away and never reach the wall. Only the two nearest wall elements of
//! each element on each wall are considered; an element moves far less than 0.4·d.

use super::radius_loss;
use crate::base::real::Real;
use crate::model::state::{ElemFlags, Kin, Model, StepCtx};

/// Element i's contacts with the wall elements: per wall (left, right, bottom, top) the sum of
/// the inward normal components, the sum of the components along the wall (+x on the bottom
/// and top walls, +y on the side walls) and the largest contact force.
///
/// The distance D from a wall element is formed as d² + (D² − d²), with D² − d² from the
/// static ck plus the small displacements, so the overlap d − ΔR − D does not cancel.
#[inline(always)]
pub fn forces<T: Real>(
    i: usize,
    model: &Model<T>,
    ctx: &StepCtx<T>,
    kin: &Kin<T>,
    flags: &ElemFlags,
) -> [[T; 3]; 4] {
    let p = &model.params;
    let d = model.wall_elem_d;
    let dr = radius_loss(flags.compactions, p.shrink);
    let u = kin.u;
    let disp = ctx.wall_disp;
    // Inward motion (dh, negative when the element moves towards the row) and motion along it.
    let dh = [
        u[0] - disp[0],
        -u[0] - disp[1],
        u[1] - disp[2],
        -u[1] - disp[3],
    ];
    let dt = [u[1], u[1], u[0], u[0]];
    let g = &model.wall_elems[i];
    let mut out = [[T::ZERO; 3]; 4];
    for w in 0..4 {
        let [d0, d1, h0, c0, c1] = g[w];
        // An element rows away from the wall never reaches its wall elements.
        if h0 > T::of(1.5) * d {
            continue;
        }
        for (dk, ck) in [(d0, c0), (d1, c1)] {
            let excess = ck
                + T::of(2.0) * dk * dt[w]
                + dt[w] * dt[w]
                + T::of(2.0) * h0 * dh[w]
                + dh[w] * dh[w];
            let dist = (d * d + excess).sqrt();
            let overlap = -excess / (dist + d) - dr;
            if overlap > T::ZERO {
                let f = p.kw * overlap;
                let h = h0 + dh[w];
                let delta = dk + dt[w];
                out[w][0] += f * h / dist;
                out[w][1] += f * delta / dist;
                out[w][2] = out[w][2].max(f);
            }
        }
    }
    out
}
