//! The directions in which the band's front advanced, step by step.
//!
//! Band elements (see `run_band::band_elements`) are taken in the order of their first compaction
//! (events of kind Compaction with number 1, in event order). Each non-seed one joined the band
//! at its parent: of its lattice neighbours (the elements within 1.1 d) the band element compacted
//! earliest among those already compacted; one with no such neighbour is counted as detached
//! (seeds are the roots and are not counted). Directions use initial positions, so a single step
//! is either horizontal (γ = 90°) or along an inclined neighbour (γ = 30°). Over a longer stride
//! the direction is to the ancestor four parents up the chain (fewer where the chain reaches a
//! root sooner, at least two): its γ goes into ten 9° bins over 0–90° (90° in the last bin).
//! Every first compaction counts once.

use serde::Serialize;

use super::arms::gamma_deg;
use crate::model::records::{Event, EventKind};
use crate::model::setup::Setup;

#[derive(Debug, Clone, Serialize, Default, PartialEq)]
pub struct FrontSteps {
    /// Non-seed band elements that joined at an adjacent band element.
    pub steps: usize,
    /// Non-seed band elements with no compacted band element beside them when they compacted.
    pub detached: usize,
    /// Single steps along a horizontal neighbour (γ = 90°).
    pub horizontal: usize,
    /// Single steps along an inclined neighbour (γ = 30°).
    pub inclined: usize,
    /// horizontal / (horizontal + inclined).
    pub share_horizontal: Option<f64>,
    /// Steps with a stride of two to four parents.
    pub strides: usize,
    /// Stride γ in bins of 9° from 0° to 90°.
    pub stride_histogram: [usize; 10],
    pub stride_mean_gamma_deg: Option<f64>,
}

const STRIDE: usize = 4;
const MIN_STRIDE: usize = 2;

/// Front steps of the band `members` (element indices) from the run's events.
pub fn front_steps(setup: &Setup, members: &[usize], events: &[Event]) -> FrontSteps {
    let lat = &setup.lattice;
    let n = lat.len();
    let mut member = vec![false; n];
    for &i in members {
        member[i] = true;
    }
    let (start, entries) = lat.adjacency();
    let mut rank: Vec<Option<usize>> = vec![None; n];
    let mut parent: Vec<Option<usize>> = vec![None; n];
    let mut out = FrontSteps::default();
    let mut sum = 0.0;
    let mut next = 0;
    for e in events {
        if e.kind != EventKind::Compaction || e.number != 1 {
            continue;
        }
        let i = e.index;
        if i >= n || !member[i] || rank[i].is_some() {
            continue;
        }
        rank[i] = Some(next);
        next += 1;
        if setup.seeds[i] {
            continue;
        }
        let joined = entries[start[i] as usize..start[i + 1] as usize]
            .iter()
            .map(|&b| {
                let [a, c] = lat.bonds[(b >> 1) as usize];
                if a as usize == i {
                    c as usize
                } else {
                    a as usize
                }
            })
            .filter(|&j| j != i && member[j] && rank[j].is_some())
            .min_by_key(|&j| rank[j]);
        let Some(j) = joined else {
            out.detached += 1;
            continue;
        };
        parent[i] = Some(j);
        out.steps += 1;
        let p = lat.pos[i];
        let v = [p[0] - lat.pos[j][0], p[1] - lat.pos[j][1]];
        if v[1].abs() < 0.25 * lat.d {
            out.horizontal += 1;
        } else {
            out.inclined += 1;
        }
        let (mut a, mut k) = (j, 1);
        while k < STRIDE {
            match parent[a] {
                Some(b) => {
                    a = b;
                    k += 1;
                }
                None => break,
            }
        }
        if k >= MIN_STRIDE {
            let g = gamma_deg([p[0] - lat.pos[a][0], p[1] - lat.pos[a][1]]);
            out.stride_histogram[((g / 9.0) as usize).min(9)] += 1;
            out.strides += 1;
            sum += g;
        }
    }
    let single = out.horizontal + out.inclined;
    out.share_horizontal = (single > 0).then(|| out.horizontal as f64 / single as f64);
    out.stride_mean_gamma_deg = (out.strides > 0).then(|| sum / out.strides as f64);
    out
}
