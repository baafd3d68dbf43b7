//! `cbdem bench --sweep`: one sweep timed whole, four ways, in one run on one machine — the
//! fast CPU path in f64 and in f32 (a scene per core), and the GPU with each scene its own
//! engine and as ensembles ([`crate::gpu::ensemble`]) — so that their ratios are measured, not
//! assembled from runs on different days.

use std::path::{Path, PathBuf};

use crate::backend::{Backend, Precision};
use crate::base::error::Result;
use crate::base::observe::{Observer, Silent};
use crate::model::setup::Setup;
use crate::run::sweep::{run_all, SweepOptions};
use crate::scene::Scene;

/// One way of running the sweep.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SweepRow {
    pub how: String,
    /// The whole sweep, folders and frames included (s).
    pub seconds: f64,
    pub element_steps_per_s: f64,
    /// Scenes that failed (their work still counts in element-steps/s: 0 is what to expect).
    pub failed: usize,
    pub compactions: u64,
}

/// Element-steps of the whole sweep: every scene's elements times its time steps.
pub fn element_steps(files: &[PathBuf]) -> Result<f64> {
    let mut sum = 0.0;
    for f in files {
        let s = Setup::new(Scene::load(f)?, false)?;
        sum += s.lattice.len() as f64 * s.time_steps(s.scene.loading.compressive_steps) as f64;
    }
    Ok(sum)
}

/// Runs the sweep of `files` into folders under `scratch` each way (the GPU ways on `adapter`,
/// left out with a note where it does not open), telling `observer` each row.
pub fn sweep_ways(
    files: &[PathBuf],
    scratch: &Path,
    adapter: Option<&str>,
    observer: &dyn Observer,
) -> Result<Vec<SweepRow>> {
    let work = element_steps(files)?;
    let cpu = |precision| Backend::Cpu {
        precision,
        threads: 1,
    };
    let gpu = Backend::Gpu {
        adapter: adapter.map(str::to_string),
        path: None,
    };
    let mut ways = vec![
        ("cpu fast f64, a scene per core", cpu(Precision::F64), false),
        ("cpu fast f32, a scene per core", cpu(Precision::F32), false),
    ];
    match crate::gpu::GpuContext::new(adapter) {
        Ok(g) => {
            let name = g.describe();
            ways.push((
                "gpu, a scene per core, each its own engine",
                gpu.clone(),
                false,
            ));
            ways.push(("gpu ensembles, one submission a batch", gpu, true));
            observer.note(&format!("GPU: {name}"));
        }
        Err(e) => observer.note(&format!("the GPU ways are left out: {e}")),
    }
    let mut rows = Vec::new();
    for (k, (how, backend, ensemble)) in ways.into_iter().enumerate() {
        let opts = SweepOptions {
            force: true,
            ensemble,
            ..SweepOptions::new(scratch.join(format!("way{k}")), backend)
        };
        let t = std::time::Instant::now();
        let outcomes = run_all(files, &opts, &Silent)?;
        let seconds = t.elapsed().as_secs_f64();
        let row = SweepRow {
            how: how.to_string(),
            seconds,
            element_steps_per_s: work / seconds,
            failed: outcomes.iter().filter(|o| o.result.is_err()).count(),
            compactions: outcomes
                .iter()
                .filter_map(|o| o.result.as_ref().ok())
                .map(|s| s.compactions)
                .sum(),
        };
        observer.note(&format!(
            "{}: {:.2} s, {:.3e} element-steps/s",
            row.how, row.seconds, row.element_steps_per_s
        ));
        rows.push(row);
    }
    Ok(rows)
}

/// Formats the rows as a markdown table, each way's speed also as a multiple of the first's.
pub fn table(rows: &[SweepRow]) -> String {
    let mut s = String::from(
        "| sweep | wall time (s) | element-steps/s | × first row | compactions | failed |\n|---|---|---|---|---|---|\n",
    );
    let base = rows.first().map_or(1.0, |r| r.seconds);
    for r in rows {
        s += &format!(
            "| {} | {:.2} | {:.3e} | {:.2} | {} | {} |\n",
            r.how,
            r.seconds,
            r.element_steps_per_s,
            base / r.seconds,
            r.compactions,
            r.failed
        );
    }
    s
}
