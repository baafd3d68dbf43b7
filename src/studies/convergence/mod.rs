//! Error against run time: the scene across time steps, settling substeps, backends and
//! precisions, each measured against the finest float64 CPU run (issue: error against run time).

mod plot;
mod table;

pub use plot::{degenerate, plot};
pub use table::{csv, line, order, read_csv, table};

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use crate::backend::{Backend, Precision};
use crate::base::error::{Error, Result};
use crate::base::observe::{Observer, Silent};
use crate::engine::drive::{drive, Flow, Hooks, Plan, StepView};
use crate::engine::Engine;
use crate::model::records::EventKind;
use crate::model::records::Row;
use crate::model::setup::Setup;
use crate::model::state::State;
use crate::scene::Scene;

/// One run of the study and its distance from the reference.
#[derive(Debug, Clone, Serialize)]
pub struct ConvRun {
    pub label: String,
    pub series: String,
    pub dt: f64,
    pub substeps: u32,
    pub wall_s: f64,
    /// Relative L2 distance of the σyy curve from the reference, over the elastic part (before the
    /// reference's first compaction) and over the whole run.
    pub sigma_l2_elastic: f64,
    pub sigma_l2: f64,
    /// RMS distance of the final displacements, relative to the reference's RMS displacement.
    pub rms_u: f64,
    /// Compressive step of the first compaction of a regular element, and its distance from the reference's.
    pub first_regular: Option<u64>,
    pub first_regular_error: Option<i64>,
    /// Jaccard overlap of the final compacted sets with the reference's.
    pub overlap: f64,
    /// Largest mirror asymmetry of u at the checkpoint before any compaction, relative to max |u|.
    pub asymmetry: f64,
}

struct Raw {
    rows: Vec<Row>,
    state: State<f64>,
    checkpoint: State<f64>,
    first_regular: Option<u64>,
    wall_s: f64,
}

/// Keeps the state at the mid-run checkpoint, before any compaction.
struct KeepAt {
    checkpoint: u64,
    state: Option<State<f64>>,
}

impl Hooks for KeepAt {
    fn on_step(&mut self, step: StepView<'_>, engine: &mut dyn Engine) -> Result<Flow> {
        if step.cs == self.checkpoint {
            self.state = Some(engine.state_f64());
        }
        Ok(Flow::Continue)
    }
}

fn one(setup: &Setup, backend: &Backend, steps: u64, checkpoint: u64) -> Result<Raw> {
    let mut engine = crate::backend::engine(setup, backend, &Silent)?;
    let start = Instant::now();
    // A GPU works ahead in batches: the first batch ends at the checkpoint.
    let plan = Plan {
        sync_at: Some(checkpoint),
        interruptible: false,
        ..Plan::new(steps)
    };
    let mut keep = KeepAt {
        checkpoint,
        state: None,
    };
    let run = drive(setup, engine.as_mut(), &plan, None, &mut keep)?;
    if let Some(why) = run.stopped {
        return Err(Error::Stopped(why));
    }
    let wall_s = start.elapsed().as_secs_f64();
    let substeps = setup.scene.loading.substeps as u64;
    let first_regular = run
        .events
        .iter()
        .find(|e| e.kind == EventKind::Compaction && !setup.seeds[e.index])
        .map(|e| e.step.div_ceil(substeps));
    let state = engine.state_f64();
    Ok(Raw {
        rows: run.rows,
        checkpoint: keep.state.unwrap_or_else(|| state.clone()),
        state,
        first_regular,
        wall_s,
    })
}

fn l2(a: &[Row], b: &[Row], upto: usize) -> f64 {
    let n = upto.min(a.len()).min(b.len());
    let num: f64 = (0..n)
        .map(|k| (a[k].sigma_yy - b[k].sigma_yy).powi(2))
        .sum();
    let den: f64 = (0..n).map(|k| b[k].sigma_yy.powi(2)).sum();
    (num / den.max(1e-300)).sqrt()
}

fn asymmetry(setup: &Setup, st: &State<f64>) -> f64 {
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    for i in 0..st.kin.len() {
        let m = setup.lattice.mirror(i);
        let (u, v) = (st.kin[i].u, st.kin[m].u);
        worst = worst.max((u[0] + v[0]).abs()).max((u[1] - v[1]).abs());
        scale = scale.max(u[0].abs()).max(u[1].abs());
    }
    worst / scale.max(1e-300)
}

fn compacted(st: &State<f64>) -> std::collections::BTreeSet<usize> {
    (0..st.flags.len())
        .filter(|&i| st.flags[i].compactions > 0)
        .collect()
}

/// Runs the study; `observer` is told each run's [`line`](fn@line) as it finishes, and each run skipped. `steps` (the `--steps` of
/// `cbdem convergence`) must be ≥ 1 and short enough for the reference's 4× substeps.
pub fn study(base: &Scene, steps: u64, gpu: bool, observer: &dyn Observer) -> Result<Vec<ConvRun>> {
    let n0 = base.loading.substeps;
    check_steps(steps, n0)?;
    let plan = planned_runs(n0, gpu);
    let ref_setup = variant(base, steps, 0.25, n0 * 4)?;
    let checkpoint = 1000.min(steps);
    let reference = Reference::of(one(&ref_setup, &cpu(Precision::F64), steps, checkpoint)?);
    let mut out = vec![reference.measure(
        "cpu f64 dt×0.25 (reference)".into(),
        "CPU f64 dt series".into(),
        &ref_setup,
        &reference.raw,
    )];
    observer.note(&line(&out[0]));
    for p in plan {
        let setup = variant(base, steps, p.dt_factor, p.substeps)?;
        match one(&setup, &p.backend, steps, checkpoint) {
            Ok(raw) => {
                let r = reference.measure(p.label, p.series, &setup, &raw);
                observer.note(&line(&r));
                out.push(r);
            }
            Err(e) => observer.note(&format!("{}: skipped: {e}", p.label)),
        }
    }
    Ok(out)
}

/// Refuses a `--steps` of 0, or one whose reference (4× the substeps) runs more than
/// [`crate::scene::MAX_TIME_STEPS`] time steps.
fn check_steps(steps: u64, n0: u32) -> Result<()> {
    if steps == 0 {
        return Err(Error::Flag {
            flag: "--steps".into(),
            value: "0".into(),
            allowed: "the convergence study needs at least one compressive step per run".into(),
        });
    }
    let finest = steps.saturating_mul(n0 as u64 * 4);
    if finest > crate::scene::MAX_TIME_STEPS {
        return Err(Error::Flag {
            flag: "--steps".into(),
            value: steps.to_string(),
            allowed: format!(
                "the reference runs 4 × {n0} substeps per compressive step ({finest:.3e} time steps); at most {:e} time steps",
                crate::scene::MAX_TIME_STEPS as f64
            ),
        });
    }
    Ok(())
}

/// `base` run for `steps` compressive steps at `dt_factor` × its dt and `substeps`.
fn variant(base: &Scene, steps: u64, dt_factor: f64, substeps: u32) -> Result<Setup> {
    let mut s = base.clone();
    s.loading.dt = base.loading.dt * dt_factor;
    s.loading.substeps = substeps;
    s.loading.compressive_steps = steps;
    Setup::new(s, false)
}

fn cpu(precision: Precision) -> Backend {
    Backend::Cpu {
        precision,
        threads: 0,
    }
}

/// One run of the study to be made, measured against the reference.
struct Planned {
    label: String,
    series: String,
    dt_factor: f64,
    substeps: u32,
    backend: Backend,
}

/// The runs after the reference, series by series, for a scene of `n0` substeps.
fn planned_runs(n0: u32, gpu: bool) -> Vec<Planned> {
    // Same time per compressive step for the dt series: substeps × dt constant.
    let dt_series: Vec<(f64, u32)> = [0.5, 1.0, 2.0, 5.0]
        .iter()
        .map(|&f| (f, (n0 as f64 / f).round() as u32))
        .filter(|&(f, n)| n >= 1 && (n as f64 * f - n0 as f64).abs() < 1e-9)
        .collect();
    let run =
        |label: String, series: &str, dt_factor: f64, substeps: u32, backend: Backend| Planned {
            label,
            series: series.into(),
            dt_factor,
            substeps,
            backend,
        };
    let mut plan = Vec::new();
    for &(f, n) in &dt_series {
        plan.push(run(
            format!("cpu f64 dt×{f}"),
            "CPU f64 dt series",
            f,
            n,
            cpu(Precision::F64),
        ));
    }
    for &(f, n) in std::iter::once(&(0.25, n0 * 4)).chain(&dt_series) {
        plan.push(run(
            format!("cpu f32 dt×{f}"),
            "CPU f32 dt series",
            f,
            n,
            cpu(Precision::F32),
        ));
    }
    for n in [10u32, 25, 100] {
        if n != n0 {
            plan.push(run(
                format!("cpu f64 substeps {n}"),
                "CPU f64 substeps series (dt fixed)",
                1.0,
                n,
                cpu(Precision::F64),
            ));
        }
    }
    if gpu {
        for &(f, n) in dt_series.iter().filter(|d| d.0 == 1.0 || d.0 == 2.0) {
            plan.push(run(
                format!("gpu f32 dt×{f}"),
                "GPU f32 dt series",
                f,
                n,
                Backend::Gpu {
                    adapter: None,
                    path: None,
                },
            ));
        }
    }
    plan
}

/// The reference run and what every run is measured against.
struct Reference {
    raw: Raw,
    /// Row of its first compaction: the σyy curve before it is elastic.
    first_compaction: usize,
    /// RMS of its final displacements.
    rms: f64,
    compacted: std::collections::BTreeSet<usize>,
}

impl Reference {
    fn of(raw: Raw) -> Reference {
        let first_compaction = raw
            .rows
            .iter()
            .position(|r| r.compactions > 0)
            .unwrap_or(raw.rows.len());
        let rms = (raw
            .state
            .kin
            .iter()
            .map(|k| k.u[0].powi(2) + k.u[1].powi(2))
            .sum::<f64>()
            / raw.state.kin.len() as f64)
            .sqrt();
        let compacted = compacted(&raw.state);
        Reference {
            raw,
            first_compaction,
            rms,
            compacted,
        }
    }

    /// Run `raw` of `setup` measured against the reference.
    fn measure(&self, label: String, series: String, setup: &Setup, raw: &Raw) -> ConvRun {
        let reference = &self.raw;
        let rms = (raw
            .state
            .kin
            .iter()
            .zip(&reference.state.kin)
            .map(|(a, b)| (a.u[0] - b.u[0]).powi(2) + (a.u[1] - b.u[1]).powi(2))
            .sum::<f64>()
            / raw.state.kin.len() as f64)
            .sqrt();
        let set = compacted(&raw.state);
        let union = set.union(&self.compacted).count();
        ConvRun {
            label,
            series,
            dt: setup.scene.loading.dt,
            substeps: setup.scene.loading.substeps,
            wall_s: raw.wall_s,
            sigma_l2_elastic: l2(&raw.rows, &reference.rows, self.first_compaction),
            sigma_l2: l2(&raw.rows, &reference.rows, usize::MAX),
            rms_u: rms / self.rms.max(1e-300),
            first_regular: raw.first_regular,
            first_regular_error: raw
                .first_regular
                .zip(reference.first_regular)
                .map(|(a, b)| a as i64 - b as i64),
            overlap: if union == 0 {
                1.0
            } else {
                set.intersection(&self.compacted).count() as f64 / union as f64
            },
            asymmetry: asymmetry(setup, &raw.checkpoint),
        }
    }
}

/// Runs the study (or, with `report_only`, reads the table of an earlier one) and writes its
/// folder: convergence.csv, convergence.md (the table and the observed orders in dt) and
/// error_vs_time.png. Returns the path of convergence.md.
pub fn write_study(
    scene: &Scene,
    steps: u64,
    out: &Path,
    gpu: bool,
    report_only: bool,
    observer: &dyn Observer,
) -> Result<PathBuf> {
    crate::base::files::create_dir(out)?;
    let runs = if report_only {
        read_csv(&out.join("convergence.csv"))?
    } else {
        let runs = study(scene, steps, gpu, observer)?;
        // --report-only reads the user's table; it never writes it.
        crate::base::files::write(&out.join("convergence.csv"), &csv(&runs))?;
        runs
    };
    let mut md = format!(
        "# Error against run time: {} ({} compressive steps)\n\nReference: CPU f64 with dt/4 and 4× the substeps (the same time per compressive step).\n\n",
        scene.name, steps
    );
    md += &table(&runs);
    for s in ["CPU f64 dt series", "CPU f32 dt series"] {
        if let Some(p) = order(&runs, s) {
            md += &format!(
                "\nObserved order in dt ({s}, elastic σyy error against the reference): {p:.2}\n"
            );
            observer.note(&format!("observed order in dt ({s}): {p:.2}"));
        }
    }
    let path = out.join("convergence.md");
    crate::base::files::write(&path, &md)?;
    plot(
        &out.join("error_vs_time.png"),
        &format!("{}: error against run time", scene.name),
        &runs,
    )?;
    Ok(path)
}
