//! Throughput of the backends in element-steps per second (`cbdem bench`).

pub mod as_run;
pub mod sweep;

use std::time::Instant;

use crate::base::error::Result;
use crate::base::observe::Observer;
use crate::base::real::Real;
use crate::cpu::engine::CpuEngine;
use crate::engine::drive::{drive, Flow, Hooks, NoHooks, Plan, StepView};
use crate::engine::Engine;
use crate::fast::FastEngine;
use crate::gpu::layout::GpuPath;
use crate::gpu::GpuEngine;
use crate::model::setup::Setup;
use crate::scene::Scene;

/// One line of a benchmark table.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchRow {
    pub lattice: String,
    pub elements: usize,
    pub backend: String,
    pub time_steps: u64,
    pub seconds: f64,
    pub element_steps_per_s: f64,
}

/// The reference model (docs/model.md §2–§5) on a `rows` × `columns` lattice with the paper's four central seeds.
pub fn reference_scene(rows: usize, columns: usize, compressive_steps: u64) -> Scene {
    let text = format!(
        "[lattice]\nrows = {rows}\ncolumns = {columns}\n[loading]\ncompressive_steps = {compressive_steps}\n"
    );
    Scene::parse(&text, &format!("reference_{rows}x{columns}"))
        .expect("the reference scene is valid")
}

/// Starts the clock at the end of the untimed first compressive step.
struct Clock(Option<Instant>);

impl Hooks for Clock {
    fn on_step(&mut self, step: StepView<'_>, _engine: &mut dyn Engine) -> Result<Flow> {
        if step.cs == 1 {
            self.0 = Some(Instant::now());
        }
        Ok(Flow::Continue)
    }
}

/// Times `engine` over `compressive_steps` compressive steps of the loaded elastic phase, as
/// the loading driver runs them (each measured, as in a run; no guards).
pub fn time_engine(
    setup: &Setup,
    engine: &mut dyn Engine,
    compressive_steps: u64,
) -> Result<BenchRow> {
    // One compressive step first, untimed, so allocation, pipeline compilation and thread
    // start-up are not counted; the batch ends there, and a GPU batches the timed steps.
    let plan = Plan {
        guards: false,
        sync_at: Some(1),
        interruptible: false,
        ..Plan::new(compressive_steps + 1)
    };
    let mut clock = Clock(None);
    drive(setup, engine, &plan, None, &mut clock)?;
    let seconds = clock.0.map_or(0.0, |t| t.elapsed().as_secs_f64());
    let time_steps = setup.time_steps(compressive_steps);
    Ok(BenchRow {
        lattice: format!(
            "{}×{}",
            setup.scene.lattice.rows, setup.scene.lattice.columns
        ),
        elements: setup.lattice.len(),
        backend: engine.describe(),
        time_steps,
        seconds,
        element_steps_per_s: setup.lattice.len() as f64 * time_steps as f64 / seconds,
    })
}

/// Benchmarks the CPU reference in precision `T` with `threads` threads.
pub fn bench_cpu<T: Real>(
    rows: usize,
    columns: usize,
    threads: usize,
    compressive_steps: u64,
) -> Result<BenchRow> {
    let setup = Setup::new(reference_scene(rows, columns, compressive_steps + 1), false)?;
    let mut engine = CpuEngine::<T>::new(&setup, threads);
    time_engine(&setup, &mut engine, compressive_steps)
}

/// Benchmarks the fast CPU path ([`crate::fast`]) in precision `T` with `threads` threads; its
/// rows say "cpu fast" where the reference's say "cpu".
pub fn bench_cpu_fast<T: Real>(
    rows: usize,
    columns: usize,
    threads: usize,
    compressive_steps: u64,
) -> Result<BenchRow> {
    let setup = Setup::new(reference_scene(rows, columns, compressive_steps + 1), false)?;
    let mut engine = FastEngine::<T>::new(&setup, threads);
    let mut row = time_engine(&setup, &mut engine, compressive_steps)?;
    row.backend = row.backend.replacen("cpu", "cpu fast", 1);
    Ok(row)
}

/// Which backends a benchmark grid times.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Grid {
    /// The CPU reference and the fast CPU path, f64 and f32, on 1 and 2 threads, at 618 and 2579 elements.
    Cpu,
    /// The GPU (every path that fits) against CPU f32 on 2 threads, from 618 to 1e6 elements.
    Gpu,
}

/// Times the grid, telling `observer` each row as it is measured.
pub fn grid(
    grid: Grid,
    steps: u64,
    adapter: Option<&str>,
    observer: &dyn Observer,
) -> Result<Vec<BenchRow>> {
    let mut rows = Vec::new();
    let push = |rows: &mut Vec<BenchRow>, r: BenchRow| {
        observer.note(&format!(
            "{} {}: {:.3e} element-steps/s",
            r.lattice, r.backend, r.element_steps_per_s
        ));
        rows.push(r);
    };
    match grid {
        Grid::Cpu => {
            for (r, c) in [(13, 48), (27, 96)] {
                for threads in [1, 2] {
                    let f64_row = bench_cpu::<f64>(r, c, threads, steps)?;
                    push(&mut rows, f64_row);
                    let f32_row = bench_cpu::<f32>(r, c, threads, steps)?;
                    push(&mut rows, f32_row);
                    let fast_f64 = bench_cpu_fast::<f64>(r, c, threads, steps)?;
                    push(&mut rows, fast_f64);
                    let fast_f32 = bench_cpu_fast::<f32>(r, c, threads, steps)?;
                    push(&mut rows, fast_f32);
                }
            }
        }
        Grid::Gpu => {
            for (r, c) in [(13, 48), (27, 96), (224, 448), (708, 1414)] {
                let cs = if r * c > 100_000 { 2 } else { steps };
                let setup = Setup::new(reference_scene(r, c, cs + 2), false)?;
                let paths: &[GpuPath] = if r * c <= 8192 {
                    &[GpuPath::Dispatches, GpuPath::Fused]
                } else {
                    &[GpuPath::Dispatches]
                };
                for &path in paths {
                    let mut gpu = GpuEngine::with_path(&setup, adapter, Some(path))?;
                    let row = time_engine(&setup, &mut gpu, cs)?;
                    push(&mut rows, row);
                }
                let cpu_row = bench_cpu::<f32>(r, c, 2, cs)?;
                push(&mut rows, cpu_row);
            }
        }
    }
    Ok(rows)
}

/// Formats rows as a markdown table.
pub fn table(rows: &[BenchRow]) -> String {
    let mut s = String::from("| lattice | elements | backend | time steps | seconds | element-steps/s |\n|---|---|---|---|---|---|\n");
    for r in rows {
        s += &format!(
            "| {} | {} | {} | {} | {:.3} | {:.3e} |\n",
            r.lattice, r.elements, r.backend, r.time_steps, r.seconds, r.element_steps_per_s
        );
    }
    s
}

/// The backends `cbdem bench --scenes` times: the fast path in f64 on 1 and 2 threads and in
/// f32 on 2, and the reference twin in f64 on 2 (the ratio fast/twin in one run).
pub fn scene_backends() -> Vec<crate::backend::Backend> {
    use crate::backend::{Backend, Precision};
    vec![
        Backend::Cpu {
            precision: Precision::F64,
            threads: 1,
        },
        Backend::Cpu {
            precision: Precision::F64,
            threads: 2,
        },
        Backend::Cpu {
            precision: Precision::F32,
            threads: 2,
        },
        Backend::CpuReference {
            precision: Precision::F64,
            threads: 2,
        },
    ]
}

/// One scene timed end to end.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SceneRow {
    pub scene: String,
    pub elements: usize,
    pub backend: String,
    pub time_steps: u64,
    /// The whole loading through the driver, guards on, no frames (s).
    pub seconds: f64,
    pub element_steps_per_s: f64,
    pub compactions: u64,
}

/// Times every scene whole, through the loading driver as a run does (guards on, no frames,
/// no folder), on each backend of `backends`, telling `observer` each row.
pub fn scenes(
    files: &[std::path::PathBuf],
    backends: &[crate::backend::Backend],
    observer: &dyn Observer,
) -> Result<Vec<SceneRow>> {
    let mut rows = Vec::new();
    for f in files {
        let setup = Setup::new(Scene::load(f)?, false)?;
        for b in backends {
            let mut engine = crate::backend::engine(&setup, b, observer)?;
            let total = setup.scene.loading.compressive_steps;
            let run = drive(
                &setup,
                engine.as_mut(),
                &Plan::new(total),
                None,
                &mut NoHooks,
            )?;
            let time_steps = setup.time_steps(run.rows.len() as u64);
            let row = SceneRow {
                scene: setup.scene.name.clone(),
                elements: setup.lattice.len(),
                backend: match b {
                    // The quasi-static reading runs on the twin whichever CPU path is asked for.
                    crate::backend::Backend::Cpu { .. } if !setup.switches.cap_quasi_static => {
                        format!("{} (fast)", engine.describe())
                    }
                    crate::backend::Backend::Cpu { .. }
                    | crate::backend::Backend::CpuReference { .. } => {
                        format!("{} (reference)", engine.describe())
                    }
                    _ => engine.describe(),
                },
                time_steps,
                seconds: run.wall_s,
                element_steps_per_s: setup.lattice.len() as f64 * time_steps as f64 / run.wall_s,
                compactions: run.rows.last().map_or(0, |r| r.compactions),
            };
            if let Some(why) = &run.stopped {
                observer.note(&format!("{} {}: stopped: {why}", row.scene, row.backend));
            }
            observer.note(&format!(
                "{} {}: {:.2} s, {:.3e} element-steps/s",
                row.scene, row.backend, row.seconds, row.element_steps_per_s
            ));
            rows.push(row);
        }
    }
    Ok(rows)
}

/// Formats scene rows as a markdown table.
pub fn scene_table(rows: &[SceneRow]) -> String {
    let mut s = String::from("| scene | elements | backend | time steps | wall time (s) | element-steps/s | compactions |\n|---|---|---|---|---|---|---|\n");
    for r in rows {
        s += &format!(
            "| {} | {} | {} | {} | {:.2} | {:.3e} | {} |\n",
            r.scene,
            r.elements,
            r.backend,
            r.time_steps,
            r.seconds,
            r.element_steps_per_s,
            r.compactions
        );
    }
    s
}
