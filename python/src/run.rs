//! `cbdem.run` (the `cbdem run` command as one call) and the readers of a run folder.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use cbdem::backend::Precision;
use cbdem::base::error::Result;
use cbdem::output::{events, resolved, snapshots, stress_strain, summary};
use cbdem::model::records::{Event, Row};
use cbdem::render::order::{first_compaction_steps, OrderColors};
use cbdem::render::{ColorBy, FrameStyle, Frames};
use cbdem::run::request::{self, BackendKind, Request};
use cbdem::model::setup::Setup;
use cbdem::model::snapshot::Snapshot;
use cbdem::base::style::Renderer;

use crate::convert::{events_dict, json_to_py, py_err, rows_dict};
use crate::progress::Progress;
use crate::scene::Scene;

pub fn backend_kind(name: &str) -> PyResult<BackendKind> {
    Ok(match name {
        "cpu" => BackendKind::Cpu,
        "cpu-reference" | "cpu_reference" => BackendKind::CpuReference,
        "gpu" => BackendKind::Gpu,
        "auto" => BackendKind::Auto,
        _ => {
            return Err(PyValueError::new_err(format!(
                "backend = {name:?}: one of \"cpu\", \"cpu-reference\", \"gpu\", \"auto\""
            )))
        }
    })
}

pub fn precision(name: Option<&str>) -> PyResult<Option<Precision>> {
    match name {
        None => Ok(None),
        Some("f64") => Ok(Some(Precision::F64)),
        Some("f32") => Ok(Some(Precision::F32)),
        Some(other) => Err(PyValueError::new_err(format!(
            "precision = {other:?}: \"f64\" or \"f32\" (None: f64 on the CPU, f32 on the GPU)"
        ))),
    }
}

pub fn color_by(name: &str) -> PyResult<ColorBy> {
    Ok(match name {
        "state" => ColorBy::State,
        "stress" => ColorBy::Stress,
        "order" => ColorBy::Order,
        _ => {
            return Err(PyValueError::new_err(format!(
                "color_by = {name:?}: one of \"state\", \"stress\", \"order\""
            )))
        }
    })
}

fn renderer(name: &str) -> PyResult<Renderer> {
    Ok(match name {
        "auto" => Renderer::Auto,
        "gpu" => Renderer::Gpu,
        "cpu" => Renderer::Cpu,
        _ => {
            return Err(PyValueError::new_err(format!(
                "renderer = {name:?}: one of \"auto\", \"gpu\", \"cpu\""
            )))
        }
    })
}

/// A folder of its own for the scene file a `Scene` object runs from, removed when dropped.
struct SceneFolder(PathBuf);

impl SceneFolder {
    fn new() -> std::io::Result<SceneFolder> {
        static COUNT: AtomicU64 = AtomicU64::new(0);
        let dir = std::env::temp_dir().join(format!(
            "cbdem-py-{}-{}",
            std::process::id(),
            COUNT.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&dir)?;
        Ok(SceneFolder(dir))
    }
}

impl Drop for SceneFolder {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Runs a scene into its folder as `cbdem run` does, with the command line's defaults; returns
/// the folder, the run's status and, for a run a guard stopped, why.
#[pyfunction]
#[pyo3(signature = (scene, out = None, backend = "cpu", precision = None, steps = None,
    progress = None, frames_every = None, threads = 0, force = false, renderer = None,
    checkpoint_every = None, vtk = false, allow_unstable = false))]
#[allow(clippy::too_many_arguments)]
pub fn run<'py>(
    py: Python<'py>,
    scene: &Bound<'py, PyAny>,
    out: Option<PathBuf>,
    backend: &str,
    precision: Option<&str>,
    steps: Option<u64>,
    progress: Option<&Bound<'py, PyAny>>,
    frames_every: Option<u64>,
    threads: usize,
    force: bool,
    renderer: Option<&str>,
    checkpoint_every: Option<u64>,
    vtk: bool,
    allow_unstable: bool,
) -> PyResult<(String, String, Option<String>)> {
    let folder;
    let scene_path = match scene.cast::<Scene>() {
        Ok(s) => {
            folder = SceneFolder::new()
                .map_err(|e| PyOSError::new_err(format!("a folder for the scene file: {e}")))?;
            s.get()
                .write_into(&folder.0)
                .map_err(|e| PyOSError::new_err(format!("the scene file: {e}")))?
        }
        Err(_) => scene.extract::<PathBuf>()?,
    };
    let req = Request {
        scene: Some(scene_path),
        resume: None,
        out,
        backend: backend_kind(backend)?,
        precision: self::precision(precision)?,
        threads,
        adapter: None,
        gpu_path: None,
        steps,
        allow_unstable,
        force,
        frames_every,
        color_by: None,
        no_bonds: false,
        renderer: renderer.map(self::renderer).transpose()?,
        order_range: None,
        checkpoint_every,
        vtk,
        resume_any_version: false,
    };
    let shown = match progress {
        Some(p) => p.clone(),
        None => true.into_pyobject(py)?.to_owned().into_any(),
    };
    let observer = Progress::new(&shown)?;
    // An earlier run's Ctrl-C is not this run's.
    cbdem::base::interrupt::clear();
    let done = py.detach(|| request::run(&req, &observer));
    if let Some(e) = observer.failed.lock().expect("not poisoned").take() {
        return Err(e);
    }
    let done = done.map_err(py_err)?;
    Ok((
        done.dir.display().to_string(),
        done.output.summary.status.clone(),
        done.output.stopped.clone(),
    ))
}

/// stress_strain.csv as columns.
#[pyfunction]
pub fn read_stress_strain<'py>(py: Python<'py>, dir: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let rows = py.detach(|| stress_strain::read(&dir)).map_err(py_err)?;
    rows_dict(py, &rows)
}

/// events.csv as columns.
#[pyfunction]
pub fn read_events<'py>(py: Python<'py>, dir: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let events = py.detach(|| events::read(&dir)).map_err(py_err)?;
    events_dict(py, &events)
}

/// summary.json as Python's values.
#[pyfunction]
pub fn read_summary<'py>(py: Python<'py>, dir: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let v = summary::read(&dir).map_err(py_err)?;
    json_to_py(py, &v.to_string())
}

/// The compressive steps the folder holds snapshots of, in order.
#[pyfunction]
pub fn snapshot_steps(dir: PathBuf) -> PyResult<Vec<u64>> {
    Ok(snapshots::list(&dir)
        .map_err(py_err)?
        .iter()
        .filter_map(|p| p.file_stem()?.to_str()?.parse().ok())
        .collect())
}

fn snapshot_of(dir: &Path, step: Option<u64>) -> Result<Snapshot> {
    match step {
        Some(s) => Snapshot::load(&snapshots::of_step(dir, s)?),
        None => Ok(snapshots::last(dir)?.1),
    }
}

/// The snapshot of compressive step `step` (None: the last) as Python's values.
#[pyfunction]
#[pyo3(signature = (dir, step = None))]
pub fn read_snapshot<'py>(
    py: Python<'py>,
    dir: PathBuf,
    step: Option<u64>,
) -> PyResult<Bound<'py, PyAny>> {
    let snap = py.detach(|| snapshot_of(&dir, step)).map_err(py_err)?;
    snapshot_to_py(py, &snap)
}

pub fn snapshot_to_py<'py>(py: Python<'py>, snap: &Snapshot) -> PyResult<Bound<'py, PyAny>> {
    let text =
        serde_json::to_string(snap).map_err(|e| PyValueError::new_err(format!("snapshot: {e}")))?;
    json_to_py(py, &text)
}

/// The band of the folder's run measured again from its files (stress_strain.csv, events.csv,
/// the last snapshot), as summary.json's `band` would hold it.
#[pyfunction]
pub fn analyze_band<'py>(py: Python<'py>, dir: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let text = py
        .detach(|| -> Result<String> {
            let setup = resolved::setup_of(&dir)?;
            let (_, snap) = snapshots::last(&dir)?;
            let rows = stress_strain::read(&dir)?;
            let events = events::read(&dir)?;
            let band = cbdem::band::run_band::analyze(&setup, &snap, &rows, &events);
            Ok(serde_json::to_string(&band).expect("the band report is plain data"))
        })
        .map_err(py_err)?;
    json_to_py(py, &text)
}

/// A frame as tightly packed RGB rows, with its width and height.
pub fn picture(
    snap: &Snapshot,
    style: FrameStyle,
    order: impl FnOnce() -> Result<Vec<Option<u64>>>,
) -> Result<(Vec<u8>, u32, u32)> {
    let mut frames = Frames::still(snap.extent_mm, style)?;
    if style.color_by == ColorBy::Order {
        frames.set_order(OrderColors::new(order()?));
    }
    let rgb = frames.image(snap)?;
    let (w, h) = frames.size();
    Ok((rgb, w, h))
}

/// The style a frame is drawn in: the folder's (or the default), with what was asked changed.
pub fn style(
    base: FrameStyle,
    color: Option<&str>,
    width: Option<u32>,
    draw: &str,
) -> PyResult<FrameStyle> {
    let width = width.unwrap_or(base.width);
    if !(200..=8192).contains(&width) {
        return Err(PyValueError::new_err(format!(
            "width = {width}: from 200 to 8192 pixels"
        )));
    }
    Ok(FrameStyle {
        width,
        color_by: color.map(color_by).transpose()?.unwrap_or(base.color_by),
        renderer: renderer(draw)?,
        ..base
    })
}

/// The frame of compressive step `step`'s snapshot (None: the last), drawn again in the
/// folder's frame style unless told otherwise: (RGB bytes, width, height).
#[pyfunction]
#[pyo3(signature = (dir, step = None, color_by = None, width = None, renderer = "cpu"))]
pub fn render_frame<'py>(
    py: Python<'py>,
    dir: PathBuf,
    step: Option<u64>,
    color_by: Option<&str>,
    width: Option<u32>,
    renderer: &str,
) -> PyResult<(Bound<'py, PyBytes>, u32, u32)> {
    let base = resolved::frame_style(&dir).map_err(py_err)?;
    let style = style(base, color_by, width, renderer)?;
    let (rgb, w, h) = py
        .detach(|| {
            let snap = snapshot_of(&dir, step)?;
            picture(&snap, style, || {
                let setup = resolved::setup_of(&dir)?;
                Ok(first_compaction_steps(&setup, &events::read(&dir)?))
            })
        })
        .map_err(py_err)?;
    Ok((PyBytes::new(py, &rgb), w, h))
}

/// What a run folder's CSVs would hold of these rows and events, by file name: the folder's
/// own writers, so that the text equals a run's files byte for byte where the run was the same.
pub fn csv_files(rows: &[Row], events: &[Event], setup: &Setup) -> Vec<(&'static str, String)> {
    let tips = cbdem::band::tip::records(setup, events);
    vec![
        (
            stress_strain::FILE,
            stress_strain::csv(rows, setup.scene.output.every),
        ),
        (events::FILE, events::csv(events)),
        ("tip.csv", cbdem::band::tip::csv(&tips)),
    ]
}
