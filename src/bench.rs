//! Throughput of the backends in element-steps per second (`cbdem bench`, `benches/`).

use std::time::Instant;

use crate::engine::{CpuEngine, Engine};
use crate::real::Real;
use crate::scene::Scene;
use crate::setup::Setup;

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

/// Times `engine` over `compressive_steps` compressive steps of the loaded elastic phase.
pub fn time_engine(setup: &Setup, engine: &mut dyn Engine, compressive_steps: u64) -> BenchRow {
    let mut events = Vec::new();
    // One compressive step first, untimed, so allocation, pipeline compilation and thread
    // start-up are not counted; then the horizon lets a GPU batch the timed steps.
    engine.set_horizon(1);
    engine
        .compressive_step(setup, 1, &mut events)
        .expect("benchmark step");
    engine.set_horizon(compressive_steps + 1);
    let start = Instant::now();
    for cs in 2..compressive_steps + 2 {
        engine
            .compressive_step(setup, cs, &mut events)
            .expect("benchmark step");
    }
    let seconds = start.elapsed().as_secs_f64();
    let time_steps = setup.time_steps(compressive_steps);
    BenchRow {
        lattice: format!(
            "{}×{}",
            setup.scene.lattice.rows, setup.scene.lattice.columns
        ),
        elements: setup.lattice.len(),
        backend: engine.describe(),
        time_steps,
        seconds,
        element_steps_per_s: setup.lattice.len() as f64 * time_steps as f64 / seconds,
    }
}

/// Benchmarks the CPU reference in precision `T` with `threads` threads.
pub fn bench_cpu<T: Real>(
    rows: usize,
    columns: usize,
    threads: usize,
    compressive_steps: u64,
) -> BenchRow {
    let setup = Setup::new(reference_scene(rows, columns, compressive_steps + 1), false)
        .expect("reference setup");
    let mut engine = CpuEngine::<T>::new(&setup, threads);
    time_engine(&setup, &mut engine, compressive_steps)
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
