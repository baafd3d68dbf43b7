//! When the band connected to the seeds first grew past them, kept apart from the compactions
//! at the walls that may come before it.
//!
//! Events are read in order. A compaction is a boundary one when its element touches a wall at
//! the start or it (or an earlier compaction of that element) went through a wall contact. The
//! other compacted elements are joined into clusters through the lattice's bonds (union–find);
//! the central onset is the first compaction (any number) of a non-seed, non-boundary element
//! that is then in a cluster holding a compacted seed, or that is beside a seed once some seed
//! has compacted (in a scene without seeds: the first non-boundary compaction). Its σyy is the
//! event's (on the GPU backend the σyy at the end of that compressive step), its εyy that of the
//! walls at its compressive step cs = ⌈step / substeps⌉.
//!
//! Boundary compactions before the onset are grouped by compressive step; for the first 20 such
//! steps: σyy before = σyy of the last row at or before cs − 1 (the step's first event σyy when
//! there is none), and Δσ = that σyy − the least σyy of the rows from cs to cs + max(5, the row
//! spacing) (absent without such rows; negative when the load kept rising).

use serde::Serialize;

use crate::model::records::Row;
use crate::model::records::{Event, EventKind};
use crate::model::setup::Setup;

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct BoundaryDrop {
    pub compressive_step: u64,
    /// Boundary compactions in that compressive step.
    pub compactions: usize,
    /// σyy before the step (Pa).
    pub sigma_yy_before: f64,
    /// σyy of the step's first boundary compaction event (Pa).
    pub sigma_yy_event: f64,
    /// σyy before − least σyy in the rows just after (Pa).
    pub delta_sigma: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Default, PartialEq)]
pub struct CentralOnset {
    /// Element, time step, compressive step, σyy (Pa) and εyy of the central onset.
    pub element: Option<usize>,
    pub step: Option<u64>,
    pub compressive_step: Option<u64>,
    pub sigma_yy: Option<f64>,
    pub eps_yy: Option<f64>,
    /// Boundary compactions before the central onset (all of them when there is none).
    pub boundary_compactions: usize,
    /// The first boundary compaction came before the central onset.
    pub boundary_first: bool,
    /// Stress drops of the compressive steps with boundary compactions before the onset (≤ 20).
    pub boundary_drops: Vec<BoundaryDrop>,
}

const MAX_DROPS: usize = 20;

fn find(rep: &mut [usize], mut x: usize) -> usize {
    while rep[x] != x {
        rep[x] = rep[rep[x]];
        x = rep[x];
    }
    x
}

/// Central onset and boundary drops of a run.
pub fn central_onset(setup: &Setup, rows: &[Row], events: &[Event]) -> CentralOnset {
    let lat = &setup.lattice;
    let n = lat.len();
    let gaps = lat.wall_gaps();
    let (start, entries) = lat.adjacency();
    let neighbours = |i: usize| {
        entries[start[i] as usize..start[i + 1] as usize]
            .iter()
            .map(move |&b| {
                let [a, c] = lat.bonds[(b >> 1) as usize];
                if a as usize == i {
                    c as usize
                } else {
                    a as usize
                }
            })
    };
    let any_seeds = setup.seeds.iter().any(|&s| s);
    let substeps = (setup.scene.loading.substeps as u64).max(1);
    let mut through_wall = vec![false; n];
    let mut compacted = vec![false; n];
    let mut rep: Vec<usize> = (0..n).collect();
    let mut has_seed = vec![false; n];
    let mut seed_compacted = false;
    let mut boundary: Vec<&Event> = Vec::new();
    let mut onset: Option<&Event> = None;
    for e in events {
        if e.kind != EventKind::Compaction || e.index >= n {
            continue;
        }
        let i = e.index;
        if e.wall.is_some() {
            through_wall[i] = true;
        }
        if gaps[i].contains(&0.0) || through_wall[i] {
            boundary.push(e);
            continue;
        }
        if !compacted[i] {
            compacted[i] = true;
            has_seed[i] = setup.seeds[i];
            for j in neighbours(i) {
                if compacted[j] {
                    let (a, b) = (find(&mut rep, i), find(&mut rep, j));
                    if a != b {
                        let (lo, hi) = (a.min(b), a.max(b));
                        rep[hi] = lo;
                        has_seed[lo] = has_seed[lo] || has_seed[hi];
                    }
                }
            }
        }
        if setup.seeds[i] {
            seed_compacted = true;
            continue;
        }
        let central = !any_seeds || {
            let r = find(&mut rep, i);
            has_seed[r] || (seed_compacted && neighbours(i).any(|j| setup.seeds[j]))
        };
        if central {
            onset = Some(e);
            break;
        }
    }
    let mut out = CentralOnset {
        boundary_compactions: boundary.len(),
        boundary_first: !boundary.is_empty(),
        ..CentralOnset::default()
    };
    if let Some(e) = onset {
        let cs = e.step.div_ceil(substeps);
        out.element = Some(e.index);
        out.step = Some(e.step);
        out.compressive_step = Some(cs);
        out.sigma_yy = Some(e.sigma_yy);
        out.eps_yy = Some(eps_yy_at(setup, rows, cs));
    }
    let window = setup.scene.output.every.max(5);
    let mut k = 0;
    while k < boundary.len() && out.boundary_drops.len() < MAX_DROPS {
        let cs = boundary[k].step.div_ceil(substeps);
        let first = boundary[k];
        let mut count = 0;
        while k < boundary.len() && boundary[k].step.div_ceil(substeps) == cs {
            count += 1;
            k += 1;
        }
        let before = rows
            .iter()
            .rev()
            .find(|r| r.compressive_step < cs)
            .map_or(first.sigma_yy, |r| r.sigma_yy);
        let after = rows
            .iter()
            .filter(|r| r.compressive_step >= cs && r.compressive_step <= cs + window)
            .map(|r| r.sigma_yy)
            .fold(None, |m: Option<f64>, s| Some(m.map_or(s, |m| m.min(s))));
        out.boundary_drops.push(BoundaryDrop {
            compressive_step: cs,
            compactions: count,
            sigma_yy_before: before,
            sigma_yy_event: first.sigma_yy,
            delta_sigma: after.map(|a| before - a),
        });
    }
    out
}

/// εyy during compressive step `cs`: from the walls' steps, or under a servo (whose path only
/// the rows record) from the row of `cs` in `rows`.
pub fn eps_yy_at(setup: &Setup, rows: &[Row], cs: u64) -> f64 {
    let from_rows = setup.servo.is_some();
    match rows.binary_search_by_key(&cs, |r| r.compressive_step) {
        Ok(k) if from_rows => rows[k].eps_yy,
        _ => crate::model::measure::strains(setup, setup.wall_disp(cs)).0,
    }
}
