//! summary.json: what a run did, in numbers, and `"status"`, what became of it:
//!
//! | status | meaning |
//! |---|---|
//! | `running` | the run is going (or was killed: a live run holds the folder's lock, [`super::lock`]) |
//! | `complete` | every compressive step ran |
//! | `interrupted` | a signal (Ctrl-C, SIGTERM, SIGHUP) ended it after a compressive step; resumable from its checkpoint |
//! | `stopped` | a guard ended it: the state left physics |
//! | `unstable` | it ran to its end with a dt above the stability limit (`--allow-unstable`): its band is not analysed as a result |
//! | `failed` | an error ended it (its text in `"error"`): a full disk, an I/O error; resumable from its last checkpoint |

use std::path::Path;

use serde::Serialize;

use crate::band::run_band::BandReport;
use crate::base::error::{Error, Result};
use crate::engine::drive::Loaded;
use crate::model::records::ErrorCheck;
use crate::model::records::EventKind;
use crate::model::setup::Setup;

pub const FILE: &str = "summary.json";

#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub scene: String,
    /// The backend, or the backends a resumed run went through ("gpu f32 → cpu f32").
    pub backend: String,
    /// The build that ran it ([`crate::base::provenance::build`]).
    pub build: String,
    /// cbdem's version and the git commit of the build, apart.
    pub version: String,
    pub commit: String,
    /// The command line that ran it (for a resumed run, the resume's).
    pub command: String,
    /// When it started, UTC, ISO 8601 ("2026-12-14T09:30:05Z"; a resumed run's: the resume's).
    pub date: String,
    pub elements: usize,
    pub bonds: usize,
    pub compressive_steps: u64,
    pub time_steps: u64,
    pub compactions: u64,
    pub compacted_elements: usize,
    pub breaks_tension: usize,
    pub breaks_shear: usize,
    pub peak_sigma_yy: f64,
    pub peak_eps_yy: f64,
    /// σyy at the first compaction of an element that is not a seed (Pa).
    pub onset_sigma_yy: Option<f64>,
    pub onset_time_step: Option<u64>,
    pub onset_element: Option<usize>,
    /// εyy at the end of the compressive step of that compaction.
    pub onset_eps_yy: Option<f64>,
    pub final_sigma_yy: f64,
    pub final_eps_yy: f64,
    /// Whole run, frames included (s).
    pub wall_time_s: f64,
    /// Part of the wall time spent on snapshots and frames (s).
    pub frame_time_s: f64,
    /// Element-steps per second of the simulation alone (frames excluded).
    pub element_steps_per_s: f64,
    /// Under `--threads 0` on the fast path: the compressive steps run on one thread and on
    /// the whole team, as the engine picked by measuring both (a resumed run: since the resume).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub thread_steps: Option<[u64; 2]>,
    pub stopped: Option<String>,
    /// The module header's table: `complete`, `stopped`, `interrupted` or `unstable` here
    /// (`running` and `failed` are written by [`write_running`] and [`write_failed`]).
    pub status: String,
    /// Band geometry and onset of the final state.
    pub band: Option<BandReport>,
    /// The run's first compressive steps against CPU f64 at dt/2.
    pub error_check: Option<ErrorCheck>,
}

impl Summary {
    /// The numbers of a loading; the band and the error check are added by whoever computes them.
    pub fn of(setup: &Setup, run: &Loaded) -> Summary {
        let rows = &run.rows;
        let events = &run.events;
        let done = rows.len() as u64;
        let time_steps = setup.time_steps(done);
        let onset = events
            .iter()
            .find(|e| e.kind == EventKind::Compaction && !setup.seeds[e.index]);
        let peak = rows
            .iter()
            .copied()
            .max_by(|a, b| a.sigma_yy.total_cmp(&b.sigma_yy));
        let last = rows.last().copied();
        let breaks = |k: EventKind| events.iter().filter(|e| e.kind == k).count();
        Summary {
            scene: setup.scene.name.clone(),
            backend: run.backend.clone(),
            thread_steps: run.thread_steps,
            build: crate::base::provenance::build(),
            version: crate::base::provenance::VERSION.into(),
            commit: crate::base::provenance::COMMIT.into(),
            command: crate::base::provenance::command(),
            date: crate::base::provenance::now_utc(),
            elements: setup.lattice.len(),
            bonds: setup.lattice.bonds.len(),
            compressive_steps: done,
            time_steps,
            compactions: last.map_or(0, |r| r.compactions),
            compacted_elements: last.map_or(0, |r| r.compacted),
            breaks_tension: breaks(EventKind::BreakTension),
            breaks_shear: breaks(EventKind::BreakShear),
            peak_sigma_yy: peak.map_or(0.0, |r| r.sigma_yy),
            peak_eps_yy: peak.map_or(0.0, |r| r.eps_yy),
            onset_sigma_yy: onset.map(|e| e.sigma_yy),
            onset_time_step: onset.map(|e| e.step),
            onset_element: onset.map(|e| e.index),
            onset_eps_yy: onset.and_then(|e| {
                let cs = e.step.div_ceil(setup.scene.loading.substeps as u64);
                rows.iter()
                    .find(|r| r.compressive_step == cs)
                    .map(|r| r.eps_yy)
            }),
            final_sigma_yy: last.map_or(0.0, |r| r.sigma_yy),
            final_eps_yy: last.map_or(0.0, |r| r.eps_yy),
            wall_time_s: run.wall_s,
            frame_time_s: run.frame_s,
            element_steps_per_s: (setup.lattice.len() as f64 * time_steps as f64)
                / run.sim_s().max(1e-9),
            stopped: run.stopped.clone(),
            status: if run.stopped.is_some() {
                "stopped"
            } else if run.interrupted {
                "interrupted"
            } else if setup.derived.dt_fraction > 1.0 {
                // --allow-unstable let it past the dt check that would have refused it.
                "unstable"
            } else {
                "complete"
            }
            .into(),
            band: None,
            error_check: None,
        }
    }
}

/// The file's text.
pub fn json(s: &Summary) -> String {
    serde_json::to_string_pretty(s).expect("the summary is plain data")
}

/// Writes the file into `dir`.
pub fn write(dir: &Path, s: &Summary) -> Result<()> {
    super::write(&dir.join(FILE), &json(s))
}

/// Before the first time step: the file says what is running.
pub fn write_running(dir: &Path, scene: &str, backend: &str) -> Result<()> {
    let running = serde_json::json!({
        "scene": scene,
        "backend": backend,
        "build": crate::base::provenance::build(),
        "version": crate::base::provenance::VERSION,
        "commit": crate::base::provenance::COMMIT,
        "command": crate::base::provenance::command(),
        "date": crate::base::provenance::now_utc(),
        "status": "running",
        "pid": std::process::id(),
    });
    super::write(
        &dir.join(FILE),
        &serde_json::to_string_pretty(&running).expect("plain data"),
    )
}

/// After an error ended the run: the file says so, with the error's text. Written in place
/// where the temporary-and-rename fails (a full disk may leave room for this small file
/// only where an old one's blocks are reused).
pub fn write_failed(dir: &Path, scene: &str, backend: &str, error: &str) -> Result<()> {
    // The date is the run's start, as its `running` summary says; an error before that
    // summary was written is dated now.
    let date = read(dir)
        .ok()
        .and_then(|v| v.get("date")?.as_str().map(str::to_string))
        .unwrap_or_else(crate::base::provenance::now_utc);
    let failed = serde_json::json!({
        "scene": scene,
        "backend": backend,
        "build": crate::base::provenance::build(),
        "version": crate::base::provenance::VERSION,
        "commit": crate::base::provenance::COMMIT,
        "command": crate::base::provenance::command(),
        "date": date,
        "status": "failed",
        "error": error,
    });
    let text = serde_json::to_string_pretty(&failed).expect("plain data");
    let path = dir.join(FILE);
    super::write(&path, &text)
        .or_else(|_| std::fs::write(&path, &text).map_err(|source| Error::Output { path, source }))
}

/// The file of a run folder, as JSON (its fields are [`Summary`]'s; a running or failed run's
/// are only `scene`, `backend`, the provenance (`build`, `version`, `commit`, `command`,
/// `date`) and `status`, with `pid` or `error`).
pub fn read(dir: &Path) -> Result<serde_json::Value> {
    let path = dir.join(FILE);
    serde_json::from_str(&super::read(&path)?).map_err(|e| Error::Json {
        what: super::RUN_FILE,
        path: path.clone(),
        message: format!("not valid JSON: {e}"),
    })
}

/// A run folder's status (the module header's table), if it has a readable summary.json.
pub fn status(dir: &Path) -> Option<String> {
    read(dir).ok()?.get("status")?.as_str().map(str::to_string)
}
