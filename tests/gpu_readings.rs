//! Every reading added for the k-effect search agrees between CPU f32 and the GPU (lavapipe in
//! CI): the same first 20 compactions (time step and element) on the small model loaded faster
//! per compressive step, and the same trigger contact unless two contacts of the element are
//! near a tie (GPU and CPU f32 differ in the last bits after thousands of steps — forces by
//! about 5e-4 after 20,000, measured — so such a tie may go either way without changing which
//! element compacts).
//!
//! With `CI` set, a missing adapter fails these tests; elsewhere they are reported ignored, with
//! the reason (libtest-mimic harness, tests/common).

#[macro_use]
mod common;

use cbdem::backend::quasi_static::GpuQuasiStatic;
use cbdem::backend::{self as pipeline, Backend, Precision};
use cbdem::engine::{Engine, Event, EventKind};
use cbdem::model::setup::Setup;
use cbdem::scene::Scene;
use common::{gpu, Outcome};

fn main() {
    common::run(trials![
        shrink_front_end_agrees,
        intact_bonds_trigger_agrees,
        stiff_walls_as_a_multiple_of_kn_agree,
        seed_shapes_agree,
        ks_from_the_tested_nu_agrees,
        a_perturbed_replica_agrees,
        a_combination_of_readings_agrees,
        the_quasi_static_reading_agrees,
    ]);
}

/// The small model loaded `speed` × faster per compressive step than the paper's (the run
/// reaches the paper's final strain); `walls` goes into the `[walls]` table.
fn fast(extra: &str, seeds: &str, walls: &str, speed: u32) -> Setup {
    let text = format!(
        "[lattice]\nrows = 13\ncolumns = 48\n[seeds]\n{seeds}\n\
         [walls]\nstep_y = {}\nstep_x = {}\n{walls}\n[loading]\ncompressive_steps = {}\n{extra}",
        2.04e-9 * speed as f64,
        6.13e-10 * speed as f64,
        18000 / speed
    );
    Setup::new(Scene::parse(&text, "small_fast").unwrap(), false).unwrap()
}

const DIAMOND: &str = "shape = \"diamond\"";

/// The first `n` compactions.
fn first_compactions(setup: &Setup, engine: &mut dyn Engine, n: usize) -> Vec<Event> {
    let last = setup.scene.loading.compressive_steps;
    engine.set_horizon(last);
    let mut events: Vec<Event> = Vec::new();
    let compactions = |ev: &[Event]| {
        ev.iter()
            .filter(|e| e.kind == EventKind::Compaction)
            .count()
    };
    for cs in 1..=last {
        engine.compressive_step(setup, cs, &mut events).unwrap();
        if compactions(&events) >= n {
            break;
        }
    }
    events
        .iter()
        .filter(|e| e.kind == EventKind::Compaction)
        .take(n)
        .copied()
        .collect()
}

fn agree(extra: &str, seeds: &str) -> Outcome {
    agree_walls(extra, seeds, "")
}

/// Where the band starts from a slow approach to the cap, the time step of a compaction is
/// ill-conditioned: float32 rounding alone moves it (CPU f32 and CPU f64 then part by up to 250
/// time steps, measured). A loading rate is used where CPU f32 still gives the f64 answer —
/// 20× first, then 80× and 40× — and there the GPU must give the same answer as CPU f32.
fn agree_walls(extra: &str, seeds: &str, walls: &str) -> Outcome {
    let key = |ev: &[Event]| ev.iter().map(|e| (e.step, e.index)).collect::<Vec<_>>();
    // The CPU engine the scene's readings ask for (the quasi-static host loop where it is on).
    let cpu = |setup: &Setup, precision| {
        pipeline::engine(
            setup,
            &Backend::Cpu {
                precision,
                threads: 2,
            },
            &cbdem::base::observe::Silent,
        )
        .unwrap()
    };
    let Some(setup) = [20, 80, 40].into_iter().find_map(|speed| {
        let setup = fast(extra, seeds, walls, speed);
        let c32 = first_compactions(&setup, cpu(&setup, Precision::F32).as_mut(), 20);
        let c64 = first_compactions(&setup, cpu(&setup, Precision::F64).as_mut(), 20);
        (c32.len() == 20 && key(&c32) == key(&c64)).then_some(setup)
    }) else {
        panic!("{extra}: no loading rate where CPU f32 reproduces the f64 compactions");
    };
    let g = gpu(&setup)?;
    let mut g: Box<dyn Engine> = if setup.switches.cap_quasi_static {
        Box::new(GpuQuasiStatic::new(g, &setup))
    } else {
        Box::new(g)
    };
    let on_gpu = first_compactions(&setup, g.as_mut(), 20);
    let cpu32 = first_compactions(&setup, cpu(&setup, Precision::F32).as_mut(), 20);
    assert_eq!(
        key(&on_gpu),
        key(&cpu32),
        "{extra} {seeds}: first 20 compactions (time step, element), GPU vs CPU f32"
    );
    let k = setup.scene.cap.k;
    let r = |e: &Event| {
        let ff = setup.derived.ff
            * if setup.seeds[e.index] {
                setup.scene.seeds.factor
            } else {
                1.0
            };
        (e.fn_ * e.fn_ + (e.fs / k).powi(2)) / (ff * ff)
    };
    let mut near_ties = 0;
    for (g, c) in on_gpu.iter().zip(&cpu32) {
        if g.trigger != c.trigger {
            // Two contacts of one element at the same force state: a near-tie either backend may break.
            // Either both picked contacts at the same force state, or they swapped the two
            // leading contacts and each backend's own gap between them is small.
            let (rg, rc) = (r(g), r(c));
            let swapped = g.trigger == c.runner
                && g.runner == c.trigger
                && (rg - g.runner_r).abs() < 1e-2 * rg
                && (rc - c.runner_r).abs() < 1e-2 * rc;
            assert!(
                swapped || (rg - rc).abs() < 1e-3 * rc,
                "{extra}: trigger of the compaction of {} at {}: GPU {g:?} CPU {c:?}",
                c.index,
                c.step
            );
            near_ties += 1;
        }
    }
    println!("{extra} {seeds}: {near_ties} of 20 triggers were near-ties");
    Ok(())
}

fn shrink_front_end_agrees() -> Outcome {
    agree("[readings]\nshrink = \"front_end\"", DIAMOND)
}

fn intact_bonds_trigger_agrees() -> Outcome {
    agree("[readings]\ntrigger = \"intact_bonds\"", DIAMOND)
}

fn stiff_walls_as_a_multiple_of_kn_agree() -> Outcome {
    agree_walls("[readings]\ncap_on_walls = true", DIAMOND, "kw_factor = 10")
}

fn seed_shapes_agree() -> Outcome {
    agree("", "shape = \"row3\"")?;
    agree("", "shape = \"triangle3\"")
}

fn ks_from_the_tested_nu_agrees() -> Outcome {
    agree("[readings]\nks = \"tested_nu\"", DIAMOND)
}

fn a_perturbed_replica_agrees() -> Outcome {
    agree("[perturbation]\nseed = 3\namplitude = 1e-6", DIAMOND)
}

fn a_combination_of_readings_agrees() -> Outcome {
    agree_walls(
        "[readings]\ncap_on_walls = true\nshrink = \"front_end\"\ncap_check = \"per_compressive_step\"\ntrigger = \"intact_bonds\"\nks = \"tested_nu\"",
        DIAMOND,
        "kw_factor = 10",
    )
}

/// The quasi-static cap check: the host step runs on the GPU's read-back float32 state, so the
/// GPU must give the CPU f32 twin's compactions.
fn the_quasi_static_reading_agrees() -> Outcome {
    agree("[readings]\ncap_check = \"quasi_static\"", DIAMOND)
}
