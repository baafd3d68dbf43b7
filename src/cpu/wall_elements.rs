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
//! and the others start with a gap. On the small model's top and bottom walls the boundary
//! elements sit 0.1·d or 0.3·d from the nearest wall element (in pairs): the first touch, the
//! second start 39 µm away and never reach the wall. Only the two nearest wall elements of
//! each element on each wall are considered; an element moves far less than 0.4·d.

use super::radius_loss;
use crate::real::Real;
use crate::state::{ElemFlags, Kin, Model, StepCtx};

/// Spacing of the wall elements along a wall, as a multiple of d (MatDEM's box builder).
pub const SPACING: f64 = 0.8;

/// The static geometry of element i against wall w's two nearest wall elements, in float64:
/// `[δ0, δ1, h0, c0, c1]` with δk the element's offset along the wall from wall element k,
/// h0 the initial distance from the element's centre to the row's line of centres (measured
/// inwards), and ck = δk² + h0² − d² (exactly 0 for a touching pair).
pub fn geometry(
    pos: &[[f64; 2]],
    gaps: &[[f64; 4]],
    size: [f64; 2],
    d: f64,
    exists: [bool; 4],
) -> Vec<[[f64; 5]; 4]> {
    let r = d / 2.0;
    let s = SPACING * d;
    let offsets = |w: usize, p: [f64; 2]| -> [f64; 2] {
        // Tangent coordinate: x on the bottom and top walls, y on the side walls.
        let (t, c) = if w >= 2 {
            (p[0], size[0] / 2.0)
        } else {
            (p[1], size[1] / 2.0)
        };
        let m0 = ((t - c) / s).round();
        let d0 = t - (c + m0 * s);
        let d1 = if d0 >= 0.0 { d0 - s } else { d0 + s };
        [d0, d1]
    };
    // The lift of each row beyond its plane: the touching elements nearest to a wall element
    // touch it.
    let lift: [f64; 4] = std::array::from_fn(|w| {
        let nearest = pos
            .iter()
            .zip(gaps)
            .filter(|(_, g)| g[w] == 0.0)
            .map(|(p, _)| offsets(w, *p)[0].abs())
            .fold(f64::INFINITY, f64::min);
        if nearest.is_finite() {
            (d * d - nearest * nearest).sqrt() - r
        } else {
            0.0
        }
    });
    pos.iter()
        .zip(gaps)
        .map(|(&p, g)| {
            std::array::from_fn(|w| {
                let [d0, d1] = offsets(w, p);
                let h0 = if exists[w] { r + g[w] + lift[w] } else { 1.0 };
                let c = |dk: f64| {
                    let v = dk * dk + h0 * h0 - d * d;
                    if v.abs() < 1e-12 * d * d {
                        0.0
                    } else {
                        v
                    }
                };
                [d0, d1, h0, c(d0), c(d1)]
            })
        })
        .collect()
}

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
