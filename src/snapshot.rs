//! What a picture needs of one moment of a run, saved as `snapshots/NNNNNN.json` so frames can be remade.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::measure::{element_stress, Row};
use crate::setup::Setup;
use crate::state::{status, State};

#[derive(Debug, Clone, Serialize, Deserialize)]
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
}

impl Snapshot {
    pub fn new(setup: &Setup, st: &State<f64>, row: &Row) -> Snapshot {
        let lat = &setup.lattice;
        let disp = setup.wall_disp(row.compressive_step);
        let stress = element_stress(setup, st);
        let cap = &setup.scene.cap;
        let k = if cap.k_strips.is_empty() {
            format!("{}", cap.k)
        } else {
            format!(
                "strips {}",
                cap.k_strips
                    .iter()
                    .map(|k| k.to_string())
                    .collect::<Vec<_>>()
                    .join("/")
            )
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
        }
    }

    pub fn save(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string(self).expect("a snapshot is plain data");
        std::fs::write(path, text).map_err(|source| Error::Output {
            path: path.to_path_buf(),
            source,
        })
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
