//! `cbdem.Engine`: a scene's loading advanced a chunk at a time, on the one loading driver.
//!
//! Each chunk re-enters `drive::drive` with a `Resume` of what the driver kept at the end of
//! the chunk before (its rows, its events, the walls' work, the events whose settled force is
//! still to read), as a run resumed from a checkpoint does, except that the engine itself goes
//! on holding its state. So chunks of any sizes give the run's rows and events bit for bit.

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use cbdem::backend::Precision;
use cbdem::engine::checkpoint::Mark;
use cbdem::engine::drive::{drive, CheckpointEvery, Flow, Hooks, Plan, Resume, StepView};
use cbdem::model::records::{Event, Row};
use cbdem::render::order::first_compaction_steps;
use cbdem::run::request::BackendKind;
use cbdem::model::setup::Setup;
use cbdem::model::snapshot::Snapshot;

use crate::convert::{events_dict, json_to_py, py_err, rows_dict};
use crate::run::{backend_kind, csv_files, picture, precision, snapshot_to_py, style};
use crate::scene::Scene;

/// As `cbdem::run::request`: more threads than one per this many elements only wait at the barriers.
const ELEMENTS_PER_THREAD: usize = 256;

/// Lets the engine into `Python::detach`'s closure. `Engine` is `unsendable`, so PyO3 only
/// ever touches it on the thread that made it, and `detach` runs the closure on the calling
/// thread: nothing here crosses a thread.
struct OnThisThread<T>(T);
// SAFETY: see the type's comment: the value never leaves the thread it was made on.
unsafe impl<T> Send for OnThisThread<T> {}

/// The start of the events of the last compressive step run: those whose settled Fn the next
/// step reads, which a resumed driver must be told.
struct LastStep {
    new_from: Option<usize>,
}

impl Hooks for LastStep {
    fn on_step(
        &mut self,
        step: StepView<'_>,
        _: &mut dyn cbdem::engine::Engine,
    ) -> cbdem::base::error::Result<Flow> {
        self.new_from = Some(step.new.start);
        Ok(Flow::Continue)
    }
}

/// A scene on a backend, loaded a chunk of compressive steps at a time.
#[pyclass(module = "cbdem._native", unsendable)]
pub struct Engine {
    scene: Scene,
    setup: Setup,
    engine: Box<dyn cbdem::engine::Engine>,
    rows: Vec<Row>,
    events: Vec<Event>,
    /// `events[pending_from..]` are the last step's.
    pending_from: usize,
    /// The walls' work so far, summed row by row as the driver's energy guard sums it.
    work: f64,
    wall_s: f64,
    /// Why the loading cannot go on (a guard stopped it, or the backend failed).
    stopped: Option<String>,
}

#[pymethods]
impl Engine {
    #[new]
    #[pyo3(signature = (scene, backend = "cpu", precision = None, threads = 0))]
    fn new(
        py: Python<'_>,
        scene: &Bound<'_, Scene>,
        backend: &str,
        precision: Option<&str>,
        threads: usize,
    ) -> PyResult<Engine> {
        let scene = scene.get().clone();
        let kind = backend_kind(backend)?;
        let precision = self::precision(precision)?;
        if kind == BackendKind::Gpu && precision == Some(Precision::F64) {
            return Err(PyValueError::new_err(
                "precision = \"f64\" with backend = \"gpu\": the GPU runs float32 only; use backend = \"cpu\" for f64",
            ));
        }
        let setup = py
            .detach(|| Setup::new(scene.scene.clone(), false))
            .map_err(py_err)?;
        let cap = (setup.lattice.len() / ELEMENTS_PER_THREAD).max(1);
        let b = kind.backend(
            precision.unwrap_or(Precision::F64),
            threads.min(cap),
            None,
            None,
        );
        let engine = py
            .detach(|| {
                cbdem::backend::engine(&setup, &b, &cbdem::base::observe::Silent).map(OnThisThread)
            })
            .map_err(py_err)?
            .0;
        Ok(Engine {
            scene,
            setup,
            engine,
            rows: Vec::new(),
            events: Vec::new(),
            pending_from: 0,
            work: 0.0,
            wall_s: 0.0,
            stopped: None,
        })
    }

    /// Runs the next `n` compressive steps; returns the compressive steps done in all.
    fn advance(&mut self, py: Python<'_>, n: u64) -> PyResult<u64> {
        if let Some(why) = &self.stopped {
            return Err(PyRuntimeError::new_err(format!(
                "the loading stopped after compressive step {}: {why}",
                self.rows.len()
            )));
        }
        let done = self.rows.len() as u64;
        let total = done + n;
        let length = self.setup.scene.loading.compressive_steps;
        if total > length {
            return Err(PyValueError::new_err(format!(
                "advance({n}): compressive step {total} is past the scene's {length} (loading.compressive_steps); lengthen the scene instead"
            )));
        }
        if n == 0 {
            return Ok(done);
        }
        let resume = (done > 0).then(|| Resume {
            mark: Mark {
                total,
                cs: done,
                time_steps: self.setup.time_steps(done),
                pending_from: self.pending_from,
                frames_every: 0,
                work: self.work,
                wall_seconds: self.wall_s,
                frame_seconds: 0.0,
            },
            rows: std::mem::take(&mut self.rows),
            events: std::mem::take(&mut self.events),
        });
        let plan = Plan {
            total,
            guards: true,
            frame_every: 0,
            checkpoint_every: CheckpointEvery::Never,
            sync_at: None,
            // A signal stays Python's: the library's flag, once set, is never cleared.
            interruptible: false,
        };
        let mut hooks = LastStep { new_from: None };
        let (setup, engine) = (&self.setup, OnThisThread(&mut self.engine));
        let loaded = py.detach(move || {
            let engine = engine;
            drive(setup, engine.0.as_mut(), &plan, resume, &mut hooks).map(|l| (l, hooks))
        });
        let (loaded, hooks) = match loaded {
            Ok(l) => l,
            Err(e) => {
                // The rows and events went into the failed loading: nothing follows it.
                self.stopped = Some(e.to_string());
                return Err(py_err(e));
            }
        };
        for r in &loaded.rows[done as usize..] {
            self.work += cbdem::engine::guard::wall_work(&self.setup, r);
        }
        self.pending_from = hooks.new_from.unwrap_or(self.pending_from);
        self.rows = loaded.rows;
        self.events = loaded.events;
        self.wall_s = loaded.wall_s;
        self.stopped = loaded.stopped;
        Ok(self.rows.len() as u64)
    }

    /// Compressive steps done.
    #[getter]
    fn step(&self) -> u64 {
        self.rows.len() as u64
    }

    #[getter]
    fn scene(&self) -> Scene {
        self.scene.clone()
    }

    /// The backend as the run folders name it ("cpu f64 ×2 threads", …).
    #[getter]
    fn backend(&self) -> String {
        self.engine.describe()
    }

    /// Why the loading stopped early (a guard), or None.
    #[getter]
    fn stopped(&self) -> Option<String> {
        self.stopped.clone()
    }

    /// Seconds of wall time the loading took so far.
    #[getter]
    fn wall_time_s(&self) -> f64 {
        self.wall_s
    }

    /// One row per compressive step done, at full precision.
    fn rows<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        rows_dict(py, &self.rows)
    }

    fn events<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        events_dict(py, &self.events)
    }

    /// The state now, as a run folder's snapshot holds it.
    fn state<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let snap = self.snapshot();
        snapshot_to_py(py, &snap)
    }

    /// The band measured on the state now, as summary.json's `band`.
    fn band<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let snap = self.snapshot();
        let band = cbdem::band::run_band::analyze(&self.setup, &snap, &self.rows, &self.events);
        json_to_py(
            py,
            &serde_json::to_string(&band).expect("the band report is plain data"),
        )
    }

    /// The frame of the state now: (RGB bytes, width, height).
    #[pyo3(signature = (color_by = None, width = None, renderer = "cpu"))]
    fn frame<'py>(
        &mut self,
        py: Python<'py>,
        color_by: Option<&str>,
        width: Option<u32>,
        renderer: &str,
    ) -> PyResult<(Bound<'py, PyBytes>, u32, u32)> {
        let o = &self.setup.scene.output;
        let base = cbdem::render::FrameStyle {
            color_by: o.color_by,
            bonds: o.broken_bonds,
            ..Default::default()
        };
        let style = style(base, color_by, width, renderer)?;
        let snap = self.snapshot();
        let (rgb, w, h) = picture(&snap, style, || {
            Ok(first_compaction_steps(&self.setup, &self.events))
        })
        .map_err(py_err)?;
        Ok((PyBytes::new(py, &rgb), w, h))
    }

    /// What a run folder of this loading would hold in its CSVs, by file name.
    fn csv_files(&self) -> Vec<(&'static str, String)> {
        csv_files(&self.rows, &self.events, &self.setup)
    }

    fn __repr__(&self) -> String {
        format!(
            "Engine({:?} on {}, compressive step {} of {})",
            self.setup.scene.name,
            self.engine.describe(),
            self.rows.len(),
            self.setup.scene.loading.compressive_steps
        )
    }
}

impl Engine {
    fn snapshot(&mut self) -> Snapshot {
        let row = self.rows.last().copied().unwrap_or(Row {
            compressive_step: 0,
            eps_yy: 0.0,
            eps_xx: 0.0,
            sigma_yy: 0.0,
            sigma_xx: 0.0,
            compacted: 0,
            compactions: 0,
            broken_bonds: 0,
            kinetic: 0.0,
        });
        let st = self.engine.state_f64();
        Snapshot::new(&self.setup, &st, &row)
    }
}
