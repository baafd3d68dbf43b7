//! Snapshots saved before the VTK output lack its fields; `cbdem render --vtk` fills in what
//! the run folder still tells and marks the rest as unknown.

use std::collections::HashMap;

use crate::model::records::{Event, EventKind};
use crate::model::setup::Setup;
use crate::model::snapshot::{FirstCompaction, Snapshot};
use crate::model::state::status;

/// A bond status meaning "broken, kind unknown" (an old snapshot without events.csv).
pub const BROKEN_UNKNOWN: u8 = 3;

/// Fills the fields of `snap` that are empty: displacement from the positions and the
/// lattice sites (to float32 rounding of the positions), the first compactions from
/// `first` (else left empty: the VTK file says [`super::UNKNOWN`] for a compacted element),
/// bond status from the broken pairs with the kind of each break from `events` (else
/// [`BROKEN_UNKNOWN`]); velocity, σxx, σxy and bond forces as NaN.
pub fn complete(
    snap: &mut Snapshot,
    setup: &Setup,
    events: Option<&[Event]>,
    first: Option<&FirstCompaction>,
) {
    let lat = &setup.lattice;
    let n = snap.x.len();
    let nb = lat.bonds.len();
    if snap.ux.is_empty() && n == lat.len() {
        snap.ux = (0..n)
            .map(|i| snap.x[i] - (lat.pos[i][0] * 1e3) as f32)
            .collect();
        snap.uy = (0..n)
            .map(|i| snap.y[i] - (lat.pos[i][1] * 1e3) as f32)
            .collect();
    }
    for v in [
        &mut snap.vx,
        &mut snap.vy,
        &mut snap.stress_xx,
        &mut snap.stress_xy,
    ] {
        if v.is_empty() {
            *v = vec![f32::NAN; n];
        }
    }
    if snap.first_compaction.is_empty() {
        if let Some(f) = first {
            snap.with_first_compaction(f);
        }
    }
    if snap.bond_status.is_empty() {
        let index: HashMap<[u32; 2], usize> =
            lat.bonds.iter().enumerate().map(|(b, &e)| (e, b)).collect();
        let mut kind = HashMap::new();
        for e in events.unwrap_or(&[]) {
            let s = match e.kind {
                EventKind::BreakTension => status::BROKEN_TENSION,
                EventKind::BreakShear => status::BROKEN_SHEAR,
                EventKind::Compaction => continue,
            };
            kind.entry(e.index).or_insert(s as u8);
        }
        let mut st = vec![status::INTACT as u8; nb];
        for pair in &snap.broken {
            if let Some(&b) = index.get(pair) {
                st[b] = kind.get(&b).copied().unwrap_or(BROKEN_UNKNOWN);
            }
        }
        snap.bond_status = st;
    }
    for v in [&mut snap.bond_fn, &mut snap.bond_fs] {
        if v.is_empty() {
            *v = vec![f32::NAN; nb];
        }
    }
}
