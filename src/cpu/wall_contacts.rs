//! Twin of `shaders/wall_contacts.wgsl`: compression-only normal force of the four smooth walls.
//!
//! One invocation per element.

use super::radius_loss;
use crate::base::real::Real;
use crate::model::state::{ElemFlags, Kin, Model, StepContacts, StepCtx};
use crate::model::switches::Switches;

/// Overlap with wall w is `disp_w − gap_w − ΔR ± u` (all small numbers: the
/// initial gap is exactly 0 for touching elements), force `Kw·max(overlap, 0)`.
/// Order of walls: left, right, bottom, top. With a boundary layer there are
/// no wall springs and [`super::integrate`](fn@super::integrate) writes the reactions instead.
#[inline(always)]
pub fn wall_contacts<T: Real>(
    i: usize,
    model: &Model<T>,
    sw: &Switches,
    ctx: &StepCtx<T>,
    kin: &Kin<T>,
    flags: &ElemFlags,
    contacts: &mut StepContacts<T>,
) {
    if !sw.wall_springs {
        return;
    }
    if sw.wall_elements {
        let f = super::wall_elements::forces(i, model, ctx, kin, flags);
        for w in 0..4 {
            contacts.wall[w] = f[w][0];
        }
        return;
    }
    let p = &model.params;
    let gap = model.elem_gap[i];
    let dr = radius_loss(flags.compactions, p.shrink);
    let u = kin.u;
    let overlap = [
        ctx.wall_disp[0] - gap[0] - dr - u[0],
        ctx.wall_disp[1] - gap[1] - dr + u[0],
        ctx.wall_disp[2] - gap[2] - dr - u[1],
        ctx.wall_disp[3] - gap[3] - dr + u[1],
    ];
    for w in 0..4 {
        contacts.wall[w] = p.kw * overlap[w].max(T::ZERO);
    }
}
