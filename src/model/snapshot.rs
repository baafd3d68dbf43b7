//! What a picture needs of one moment of a run, saved as `snapshots/NNNNNN.json` so frames can be remade.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::base::error::{Error, Result};
use crate::model::measure::element_stress;
use crate::model::records::Row;
use crate::model::records::{Event, EventKind};
use crate::model::setup::Setup;
use crate::model::state::{status, State};

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Snapshot {
    pub scene: String,
    /// Cap aspect ratio as text ("2", "inf", "strips 0.5/1/2/1/0.5").
    pub k: String,
    pub compressive_step: u64,
    pub eps_yy: f64,
    pub sigma_yy: f64,
    /// Walls at this moment, in mm: left, right, bottom, top.
    pub walls_mm: [f64; 4],
    /// Initial width and height between the walls (mm).
    pub extent_mm: [f64; 2],
    /// Element centres and radii (mm).
    pub x: Vec<f32>,
    pub y: Vec<f32>,
    pub r: Vec<f32>,
    pub compactions: Vec<u32>,
    pub seed: Vec<bool>,
    /// Love–Weber σyy of each element (MPa, compression positive).
    pub stress_yy: Vec<f32>,
    /// Element pairs of the broken bonds.
    pub broken: Vec<[u32; 2]>,
    // The fields below came with the VTK output (crate::output::vtk); a snapshot saved before them
    // loads with them empty, and `cbdem render --vtk` fills in what it can (crate::output::vtk::legacy).
    /// Displacement of each element from its initial lattice site (mm).
    #[serde(default)]
    pub ux: Vec<f32>,
    #[serde(default)]
    pub uy: Vec<f32>,
    /// Velocity of each element (mm/s).
    #[serde(default)]
    pub vx: Vec<f32>,
    #[serde(default)]
    pub vy: Vec<f32>,
    /// Love–Weber σxx of each element (MPa, compression positive), like `stress_yy`.
    #[serde(default)]
    pub stress_xx: Vec<f32>,
    /// Love–Weber σxy of each element (MPa), with the sign convention of `stress_yy`.
    #[serde(default)]
    pub stress_xy: Vec<f32>,
    /// Compressive step of each element's first compaction, 0 for an element not compacted;
    /// empty unless set by [`Snapshot::with_first_compaction`] (the state does not hold it).
    #[serde(default)]
    pub first_compaction: Vec<u64>,
    /// Status of every bond, in the lattice's bond order: 0 intact, 1 broken in tension,
    /// 2 broken in shear ([`crate::model::state::status`]).
    #[serde(default)]
    pub bond_status: Vec<u8>,
    /// Normal force of every bond, compression positive (N).
    #[serde(default)]
    pub bond_fn: Vec<f32>,
    /// Signed shear force of every bond along the tangent t = (−n_y, n_x), n from the bond's
    /// first element to its second (N).
    #[serde(default)]
    pub bond_fs: Vec<f32>,
}

/// The compressive step of each element's first compaction, kept from the events as a run
/// goes (the state holds only the count). Feed it every batch of events (`record`), then
/// [`Snapshot::with_first_compaction`] before a snapshot is saved.
#[derive(Debug, Clone, Default)]
pub struct FirstCompaction {
    step: Vec<u64>,
    substeps: u64,
}

impl FirstCompaction {
    pub fn new(setup: &Setup) -> FirstCompaction {
        FirstCompaction {
            step: vec![0; setup.lattice.len()],
            substeps: setup.scene.loading.substeps.max(1) as u64,
        }
    }

    /// Takes the compactions among `events` (any order, any batches; repeats are harmless).
    pub fn record(&mut self, events: &[Event]) {
        for e in events {
            if e.kind != EventKind::Compaction || e.index >= self.step.len() {
                continue;
            }
            // Time steps (from 1) (cs − 1)·substeps + 1 ..= cs·substeps are compressive step cs.
            let cs = e.step.max(1).div_ceil(self.substeps);
            let s = &mut self.step[e.index];
            if *s == 0 || cs < *s {
                *s = cs;
            }
        }
    }

    /// The compressive step of element `i`'s first compaction recorded so far (0: none).
    pub fn of(&self, i: usize) -> u64 {
        self.step.get(i).copied().unwrap_or(0)
    }

    /// Every element's, `None` where none was recorded.
    pub fn steps(&self) -> Vec<Option<u64>> {
        self.step.iter().map(|&s| (s > 0).then_some(s)).collect()
    }
}

impl Snapshot {
    pub fn new(setup: &Setup, st: &State<f64>, row: &Row) -> Snapshot {
        let lat = &setup.lattice;
        let disp = setup.wall_disp(row.compressive_step);
        let stress = element_stress(setup, st);
        let k = match setup.scene.cap.resolved_k() {
            k @ crate::scene::CapK::Uniform(_) => k.label(),
            k => format!("strips {}", k.label()),
        };
        Snapshot {
            scene: setup.scene.name.clone(),
            k,
            compressive_step: row.compressive_step,
            eps_yy: row.eps_yy,
            sigma_yy: row.sigma_yy,
            walls_mm: [disp[0], lat.width - disp[1], disp[2], lat.height - disp[3]]
                .map(|w| w * 1e3),
            extent_mm: [lat.width * 1e3, lat.height * 1e3],
            x: (0..lat.len())
                .map(|i| ((lat.pos[i][0] + st.kin[i].u[0]) * 1e3) as f32)
                .collect(),
            y: (0..lat.len())
                .map(|i| ((lat.pos[i][1] + st.kin[i].u[1]) * 1e3) as f32)
                .collect(),
            r: st
                .flags
                .iter()
                .map(|f| {
                    ((setup.derived.radius - f.compactions as f64 * setup.derived.shrink) * 1e3)
                        as f32
                })
                .collect(),
            compactions: st.flags.iter().map(|f| f.compactions).collect(),
            seed: setup.seeds.clone(),
            stress_yy: stress.iter().map(|s| (s[1] * 1e-6) as f32).collect(),
            broken: st
                .bond_status
                .iter()
                .enumerate()
                .filter(|(_, s)| *s & status::STATE_MASK != status::INTACT)
                .map(|(b, _)| lat.bonds[b])
                .collect(),
            ux: st.kin.iter().map(|k| (k.u[0] * 1e3) as f32).collect(),
            uy: st.kin.iter().map(|k| (k.u[1] * 1e3) as f32).collect(),
            vx: st.kin.iter().map(|k| (k.v[0] * 1e3) as f32).collect(),
            vy: st.kin.iter().map(|k| (k.v[1] * 1e3) as f32).collect(),
            stress_xx: stress.iter().map(|s| (s[0] * 1e-6) as f32).collect(),
            stress_xy: stress.iter().map(|s| (s[2] * 1e-6) as f32).collect(),
            first_compaction: Vec::new(),
            bond_status: st
                .bond_status
                .iter()
                .map(|s| (s & status::STATE_MASK) as u8)
                .collect(),
            bond_fn: st.bond.iter().map(|b| b.fn_ as f32).collect(),
            bond_fs: st.bond.iter().map(|b| b.fs as f32).collect(),
        }
    }

    /// Sets [`Snapshot::first_compaction`] from the events recorded so far. A compacted
    /// element without a recorded compaction gets this snapshot's own compressive step: the
    /// run loop hands a compressive step's events on one step late, so those of the step a
    /// frame is taken at are the only ones `first` can lack.
    pub fn with_first_compaction(&mut self, first: &FirstCompaction) {
        let cs = self.compressive_step;
        self.first_compaction = self
            .compactions
            .iter()
            .enumerate()
            .map(|(i, &c)| match (c, first.of(i)) {
                (0, _) => 0,
                (_, 0) => cs,
                (_, s) => s.min(cs),
            })
            .collect();
    }

    pub fn save(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string(self).expect("a snapshot is plain data");
        crate::base::files::write(path, &text)
    }

    pub fn load(path: &Path) -> Result<Snapshot> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
            what: "snapshot",
            path: path.to_path_buf(),
            source,
        })?;
        serde_json::from_str(&text).map_err(|e| Error::Json {
            what: "snapshot",
            path: path.to_path_buf(),
            message: format!("not a cbdem snapshot: {e}"),
        })
    }
}
