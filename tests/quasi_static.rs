//! Reading `cap_check = "quasi_static"`: after every compressive step no contact is left at its
//! cap, and compactions come one contact (and its mirror twin) at a time (the GPU's agreement
//! with the CPU f32 twin is in tests/gpu_readings.rs).

use cbdem::backend::quasi_static::QuasiStatic;
use cbdem::backend::{self as pipeline, Backend, Precision};
use cbdem::cpu::engine::CpuEngine;
use cbdem::engine::{Engine, EventKind};
use cbdem::model::setup::Setup;
use cbdem::scene::Scene;

/// The small model loaded 20× faster per compressive step (900 steps reach the paper's strain).
fn fast(extra: &str) -> Setup {
    let text = format!(
        "[lattice]\nrows = 13\ncolumns = 48\n[seeds]\nshape = \"diamond\"\n\
         [walls]\nstep_y = 4.08e-8\nstep_x = 1.226e-8\n[loading]\ncompressive_steps = 900\n\
         [readings]\ncap_check = \"quasi_static\"\n{extra}"
    );
    Setup::new(Scene::parse(&text, "qs").unwrap(), false).unwrap()
}

/// Largest cap ratio over the contacts of elements that can still compact.
fn max_ratio(setup: &Setup, st: &cbdem::model::state::State<f64>) -> f64 {
    let model = setup.model::<f64>();
    let inv_k = model.params.inv_k;
    let mut best = 0.0f64;
    for i in 0..model.elements() {
        if st.flags[i].compactions >= setup.scene.cap.max_compactions {
            continue;
        }
        let ff = model.elem_ff[i];
        for &e in &model.adj[model.adj_start[i] as usize..model.adj_start[i + 1] as usize] {
            let f = st.bond[(e >> 1) as usize];
            if f.fn_ > 0.0 {
                best = best.max((f.fn_ * f.fn_ + (f.fs * inv_k).powi(2)) / (ff * ff));
            }
        }
        for w in 0..4 {
            let fw = st.contacts[i].wall[w];
            best = best.max(fw * fw / (ff * ff));
        }
    }
    best
}

#[test]
fn every_compressive_step_ends_with_no_contact_at_its_cap() {
    let setup = fast("");
    let mut engine = QuasiStatic::<f64>::new(&setup, 1);
    let mut events = Vec::new();
    let mut worst = 0.0f64;
    for cs in 1..=400 {
        engine.compressive_step(&setup, cs, &mut events).unwrap();
        worst = worst.max(max_ratio(&setup, &engine.inner.state));
    }
    let compactions: Vec<_> = events
        .iter()
        .filter(|e| e.kind == EventKind::Compaction)
        .collect();
    println!(
        "{} compactions in 400 compressive steps, largest r left {worst:.4}",
        compactions.len()
    );
    assert!(
        compactions.len() >= 20,
        "only {} compactions",
        compactions.len()
    );
    assert!(worst < 1.0, "a contact was left at its cap: r = {worst}");
    // One contact (its two ends) and its mirror image per round: at most four elements a step.
    let mut per_step = std::collections::BTreeMap::<u64, usize>::new();
    for e in &compactions {
        *per_step.entry(e.step).or_default() += 1;
    }
    assert!(per_step.values().all(|&n| n <= 4), "{per_step:?}");
    assert!(engine
        .inner
        .state
        .flags
        .iter()
        .all(|f| f.compactions <= setup.scene.cap.max_compactions));
    // Mirror-symmetric: each compaction's mirror element compacted in the same round.
    for e in &compactions {
        let m = setup.lattice.mirror(e.index);
        assert!(
            compactions.iter().any(|x| x.step == e.step && x.index == m),
            "element {} compacted at {} without its mirror {m}",
            e.index,
            e.step
        );
    }
}

/// Compressive steps of the fast small model through its first compactions under this reading
/// (three, at compressive steps 71 and 72, f64 and f32 alike).
const FIRST_COMPACTIONS: u64 = 80;

/// Runs `engine` for [`FIRST_COMPACTIONS`] compressive steps: its compaction events and the
/// largest cap ratio left after any compressive step.
fn compactions_and_worst_ratio(setup: &Setup, engine: &mut dyn Engine) -> (Vec<(u64, usize)>, f64) {
    let mut events = Vec::new();
    let mut worst = 0.0f64;
    for cs in 1..=FIRST_COMPACTIONS {
        engine.compressive_step(setup, cs, &mut events).unwrap();
        worst = worst.max(max_ratio(setup, &engine.state_f64()));
    }
    let compactions = events
        .iter()
        .filter(|e| e.kind == EventKind::Compaction)
        .map(|e| (e.step, e.index))
        .collect();
    (compactions, worst)
}

#[test]
fn the_cpu_backends_run_the_quasi_static_host_loop() {
    let setup = fast("");
    for precision in [Precision::F64, Precision::F32] {
        let backend = Backend::Cpu {
            precision,
            threads: 1,
        };
        let mut engine = pipeline::engine(&setup, &backend, &cbdem::base::observe::Silent).unwrap();
        let (compactions, worst) = compactions_and_worst_ratio(&setup, engine.as_mut());
        // The bare engine of the same precision: under this reading its own cap check is off,
        // so every compaction is the host loop's, and without it contacts pass their caps.
        let mut bare: Box<dyn Engine> = match precision {
            Precision::F64 => Box::new(CpuEngine::<f64>::new(&setup, 1)),
            Precision::F32 => Box::new(CpuEngine::<f32>::new(&setup, 1)),
        };
        let (bare_compactions, bare_worst) = compactions_and_worst_ratio(&setup, bare.as_mut());
        println!(
            "{precision:?}: {} compactions from step {:?}, largest r left {worst:.4}; bare: {} compactions, r up to {bare_worst:.4}",
            compactions.len(),
            compactions.first(),
            bare_compactions.len()
        );
        assert!(bare_compactions.is_empty(), "{bare_compactions:?}");
        assert!(
            bare_worst > 1.0,
            "the bare engine's contacts stayed below their caps"
        );
        assert!(
            !compactions.is_empty(),
            "{precision:?}: no compactions in {FIRST_COMPACTIONS} compressive steps"
        );
        assert!(
            worst < 1.0,
            "{precision:?}: a contact was left at its cap: r = {worst}"
        );
        // The same events as the quasi-static engine built by hand.
        let mut by_hand: Box<dyn Engine> = match precision {
            Precision::F64 => Box::new(QuasiStatic::<f64>::new(&setup, 1)),
            Precision::F32 => Box::new(QuasiStatic::<f32>::new(&setup, 1)),
        };
        assert_eq!(
            compactions_and_worst_ratio(&setup, by_hand.as_mut()).0,
            compactions,
            "{precision:?}"
        );
    }
}

#[test]
fn quasi_static_with_a_boundary_layer_is_refused() {
    let text = "[lattice]\nrows = 13\ncolumns = 48\n[loading]\ncompressive_steps = 10\n\
                [readings]\ncap_check = \"quasi_static\"\nwall_stiffness = \"boundary_layer\"\n";
    let e = Scene::parse(text, "qs").unwrap_err().to_string();
    assert!(
        e.contains("readings.cap_check") && e.contains("boundary_layer"),
        "{e}"
    );
}
