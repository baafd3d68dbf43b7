//! cbdem's Python module `cbdem._native`: scenes, runs into folders, the folders' files read
//! back, and an engine advanced a chunk at a time. The `cbdem` package around it
//! (python/cbdem/__init__.py) turns the columns it returns into NumPy arrays.

mod convert;
mod engine;
mod progress;
mod run;
mod scene;

use pyo3::prelude::*;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<scene::Scene>()?;
    m.add_class::<engine::Engine>()?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(run::read_stress_strain, m)?)?;
    m.add_function(wrap_pyfunction!(run::read_events, m)?)?;
    m.add_function(wrap_pyfunction!(run::read_summary, m)?)?;
    m.add_function(wrap_pyfunction!(run::snapshot_steps, m)?)?;
    m.add_function(wrap_pyfunction!(run::read_snapshot, m)?)?;
    m.add_function(wrap_pyfunction!(run::analyze_band, m)?)?;
    m.add_function(wrap_pyfunction!(run::render_frame, m)?)?;
    m.add("VERSION", cbdem::base::provenance::VERSION)?;
    Ok(())
}
