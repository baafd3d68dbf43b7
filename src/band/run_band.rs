//! Band geometry and onset of a finished run, from its events and final snapshot (docs/model.md §6).

use serde::Serialize;

use super::arms::{arms, Arms};
use super::front_steps::{front_steps, FrontSteps};
use super::limbs::{limbs, Limbs};
use super::localisation::{localisation, Localisation};
use super::onset::{central_onset, CentralOnset};
use super::segments::{segments, Band};
use crate::model::records::Row;
use crate::model::records::{Event, EventKind};
use crate::model::setup::Setup;
use crate::model::snapshot::Snapshot;

#[derive(Debug, Clone, Serialize, Default)]
pub struct BandReport {
    pub band: Band,
    /// Compacted elements considered (connected to the seeds, none at a wall).
    pub band_elements: usize,
    /// Share of those compacted twice or more: high in compact bands that thicken in place,
    /// low in bands that spread as networks of single compactions.
    pub twice_share: f64,
    /// σyy (Pa) and εyy at the first compaction of a regular interior element.
    pub onset_sigma_yy: Option<f64>,
    pub onset_eps_yy: Option<f64>,
    /// σxx (Pa) at the compressive step before that compaction: the confinement under which the band set off.
    pub propagation_sigma_xx: Option<f64>,
    /// Directions of the first compactions about the seeds, by quadrant (see `arms`).
    pub arms: Arms,
    /// The band's skeleton as straight limbs and the turns between them (see `limbs`).
    pub limbs: Limbs,
    /// Directions in which the band's front advanced (see `front_steps`).
    pub front_steps: FrontSteps,
    /// σyy when the seed-connected band first grew, apart from wall compactions (see `onset`).
    pub central_onset: CentralOnset,
    /// How localised the compaction is: a band or a scatter (see `localisation`).
    pub localisation: Localisation,
}

/// Elements of the band: compacted, not touching a wall at the start, not compacted through a
/// wall contact, and connected (through the lattice's bonds) to a compacted seed; all compacted
/// interior elements when no seed compacted.
pub fn band_elements(setup: &Setup, compactions: &[u32], events: &[Event]) -> Vec<usize> {
    let gaps = setup.lattice.wall_gaps();
    let at_wall = |i: usize| gaps[i].contains(&0.0);
    let mut through_wall = vec![false; compactions.len()];
    for e in events
        .iter()
        .filter(|e| e.kind == EventKind::Compaction && e.wall.is_some())
    {
        through_wall[e.index] = true;
    }
    let keep: Vec<bool> = (0..compactions.len())
        .map(|i| compactions[i] > 0 && !at_wall(i) && !through_wall[i])
        .collect();
    let (start, adj) = setup.lattice.adjacency();
    let seeds: Vec<usize> = (0..keep.len())
        .filter(|&i| keep[i] && setup.seeds[i])
        .collect();
    if seeds.is_empty() {
        return (0..keep.len()).filter(|&i| keep[i]).collect();
    }
    let mut seen = vec![false; keep.len()];
    let mut stack = seeds;
    for &s in &stack {
        seen[s] = true;
    }
    while let Some(i) = stack.pop() {
        for &e in &adj[start[i] as usize..start[i + 1] as usize] {
            let [a, b] = setup.lattice.bonds[(e >> 1) as usize];
            let j = if a as usize == i { b } else { a } as usize;
            if keep[j] && !seen[j] {
                seen[j] = true;
                stack.push(j);
            }
        }
    }
    (0..keep.len()).filter(|&i| seen[i]).collect()
}

/// Analyses a run: `rows` (stress–strain, any spacing), `events`, and the last snapshot.
pub fn analyze(setup: &Setup, snap: &Snapshot, rows: &[Row], events: &[Event]) -> BandReport {
    let members = band_elements(setup, &snap.compactions, events);
    let pts: Vec<[f64; 2]> = members
        .iter()
        .map(|&i| [snap.x[i] as f64, snap.y[i] as f64])
        .collect();
    let band = segments(&pts, setup.lattice.d * 1e3);
    let gaps = setup.lattice.wall_gaps();
    let onset = events.iter().find(|e| {
        e.kind == EventKind::Compaction
            && !setup.seeds[e.index]
            && !gaps[e.index].contains(&0.0)
            && e.wall.is_none()
    });
    let substeps = setup.scene.loading.substeps as u64;
    let (onset_eps_yy, propagation_sigma_xx) = match onset {
        Some(e) => {
            let cs = e.step.div_ceil(substeps);
            let before = rows
                .iter()
                .rev()
                .find(|r| r.compressive_step < cs)
                .map(|r| r.sigma_xx);
            (Some(super::onset::eps_yy_at(setup, rows, cs)), before)
        }
        None => (None, None),
    };
    let twice = members
        .iter()
        .filter(|&&i| snap.compactions[i] >= 2)
        .count();
    let pos: Vec<[f64; 2]> = snap
        .x
        .iter()
        .zip(&snap.y)
        .map(|(&x, &y)| [x as f64, y as f64])
        .collect();
    BandReport {
        limbs: limbs(setup, &members, &pos, snap.walls_mm),
        arms: arms(setup, events),
        front_steps: front_steps(setup, &members, events),
        central_onset: central_onset(setup, rows, events),
        localisation: localisation(&setup.lattice, &snap.compactions, members.len()),
        band,
        band_elements: members.len(),
        twice_share: twice as f64 / members.len().max(1) as f64,
        onset_sigma_yy: onset.map(|e| e.sigma_yy),
        onset_eps_yy,
        propagation_sigma_xx,
    }
}
