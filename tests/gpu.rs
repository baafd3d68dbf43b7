//! The GPU backend against the CPU reference on whatever adapter is there (lavapipe in CI).
//!
//! With `CI` set, a missing adapter fails these tests; elsewhere they are reported ignored, with
//! the reason (libtest-mimic harness, tests/common).

#[macro_use]
mod common;

use cbdem::backend::Backend;
use cbdem::base::observe::Silent;
use cbdem::cpu::engine::CpuEngine;
use cbdem::engine::{Engine, EventKind};
use cbdem::gpu::GpuEngine;
use cbdem::model::setup::Setup;
use cbdem::model::state::State;
use cbdem::run::folder::{run, RunOutput};
use cbdem::scene::Scene;
use common::{adapter, gpu, Outcome};

fn main() {
    common::run(trials![
        one_time_step_and_1000_time_steps_agree_with_the_cpu_in_f32,
        first_compactions_match_and_the_whole_run_follows_the_f64_reference,
        the_fused_path_agrees_with_the_dispatch_path,
        two_gpu_runs_are_bit_identical,
        a_scene_without_the_cap_runs_a_pipeline_without_it_with_the_same_result,
        a_scene_too_large_for_the_adapter_is_refused_with_the_numbers,
        an_unknown_adapter_name_is_a_clear_error,
        gpu_sweeps_packed_or_not_equal_each_scene_run_alone,
        an_ensemble_of_five_scenes_equals_each_scene_run_alone,
        a_fused_dispatch_cut_short_is_an_error_not_garbage,
        an_ensemble_member_cut_short_fails_alone,
        an_ensemble_member_resumes_from_its_saved_state,
        the_paper_scene_set_as_one_ensemble_equals_its_runs_alone,
    ]);
}

fn scene(extra: &str, substeps: u32) -> Setup {
    let text = format!(
        "[lattice]\nrows = 13\ncolumns = 48\n[seeds]\nelements = [[6, 23], [6, 24], [5, 23], [7, 23]]\n\
         [loading]\ncompressive_steps = 18000\nsubsteps = {substeps}\n{extra}"
    );
    Setup::new(Scene::parse(&text, "small").unwrap(), false).unwrap()
}

/// The small model loaded 20× faster per compressive step (900 compressive steps reach the
/// strain of the full 18,000), so that its whole loading history fits a CI test.
fn fast(extra: &str) -> Setup {
    let text = format!(
        "[lattice]\nrows = 13\ncolumns = 48\n[seeds]\nelements = [[6, 23], [6, 24], [5, 23], [7, 23]]\n\
         [walls]\nstep_y = 4.08e-8\nstep_x = 1.226e-8\n[loading]\ncompressive_steps = 900\n{extra}"
    );
    Setup::new(Scene::parse(&text, "small_fast").unwrap(), false).unwrap()
}

fn advance(setup: &Setup, engine: &mut dyn Engine, compressive_steps: u64) -> State<f64> {
    engine.set_horizon(compressive_steps);
    let mut events = Vec::new();
    for cs in 1..=compressive_steps {
        engine.compressive_step(setup, cs, &mut events).unwrap();
    }
    engine.state_f64()
}

/// Largest |Δu| relative to the largest |u|, and the same for bond normal forces.
fn distance(a: &State<f64>, b: &State<f64>) -> (f64, f64) {
    let (mut du, mut u) = (0.0f64, 0.0f64);
    for (x, y) in a.kin.iter().zip(&b.kin) {
        for c in 0..2 {
            du = du.max((x.u[c] - y.u[c]).abs());
            u = u.max(x.u[c].abs());
        }
    }
    let (mut df, mut f) = (0.0f64, 0.0f64);
    for (x, y) in a.bond.iter().zip(&b.bond) {
        df = df.max((x.fn_ - y.fn_).abs());
        f = f.max(x.fn_.abs());
    }
    (du / u, df / f)
}

fn one_time_step_and_1000_time_steps_agree_with_the_cpu_in_f32() -> Outcome {
    // After 1 time step the GPU equals CPU f32 bit for bit (measured on lavapipe, Vulkan and GL);
    // after 1,000 they differ by 3.04e-7 (u) and 2.41e-6 (Fn) of the largest, measured.
    for (substeps, compressive_steps, tol) in [(1u32, 1u64, None), (50, 20, Some(1e-5))] {
        let setup = scene("", substeps);
        let mut g = gpu(&setup)?;
        let gpu_state = advance(&setup, &mut g, compressive_steps);
        let cpu32 = advance(
            &setup,
            &mut CpuEngine::<f32>::new(&setup, 2),
            compressive_steps,
        );
        let cpu64 = advance(
            &setup,
            &mut CpuEngine::<f64>::new(&setup, 2),
            compressive_steps,
        );
        let (du, df) = distance(&gpu_state, &cpu32);
        let (du64, df64) = distance(&gpu_state, &cpu64);
        let (cu64, cf64) = distance(&cpu32, &cpu64);
        println!(
            "{} time steps: GPU vs CPU f32: |Δu| {du:.2e}, |ΔFn| {df:.2e}; GPU vs CPU f64: {du64:.2e}, {df64:.2e}; CPU f32 vs f64: {cu64:.2e}, {cf64:.2e} (relative to max)",
            substeps as u64 * compressive_steps
        );
        println!(
            "  GPU state == CPU f32 state (bit for bit): {}",
            gpu_state == cpu32
        );
        match tol {
            // None: bit for bit.
            None => assert!(
                gpu_state == cpu32,
                "after one time step GPU and CPU f32 differ by {du:e} (u), {df:e} (Fn)"
            ),
            Some(tol) => assert!(
                du < tol && df < tol,
                "GPU and CPU f32 differ by {du:e} (u), {df:e} (Fn)"
            ),
        }
        assert!(
            du64 < 1e-4 && df64 < 1e-4,
            "GPU far from f64: {du64:e}, {df64:e}"
        );
        assert_eq!(gpu_state.flags, cpu32.flags);
        assert_eq!(gpu_state.bond_status, cpu32.bond_status);
    }
    Ok(())
}

fn full_run(setup: &Setup, engine: &mut dyn Engine) -> RunOutput {
    run(setup, engine, setup.scene.loading.compressive_steps).unwrap()
}

fn first_compactions_match_and_the_whole_run_follows_the_f64_reference() -> Outcome {
    let setup = fast("");
    let mut g = gpu(&setup)?;
    let on_gpu = full_run(&setup, &mut g);
    let cpu32 = full_run(&setup, &mut CpuEngine::<f32>::new(&setup, 2));
    let cpu64 = full_run(&setup, &mut CpuEngine::<f64>::new(&setup, 2));
    let compactions = |o: &RunOutput| -> Vec<(u64, usize)> {
        o.events
            .iter()
            .filter(|e| e.kind == EventKind::Compaction)
            .map(|e| (e.step, e.index))
            .collect()
    };
    let (g, c32, c64) = (
        compactions(&on_gpu),
        compactions(&cpu32),
        compactions(&cpu64),
    );
    println!(
        "compactions: GPU {}, CPU f32 {}, CPU f64 {}",
        g.len(),
        c32.len(),
        c64.len()
    );
    assert!(g.len() >= 20, "only {} compactions", g.len());
    assert_eq!(
        g[..20],
        c32[..20],
        "first 20 compaction events (time step, element), GPU vs CPU f32"
    );
    // Stress–strain: relative L2 distance of the σyy curves from the f64 reference.
    let l2 = |a: &RunOutput| {
        let num: f64 = a
            .rows
            .iter()
            .zip(&cpu64.rows)
            .map(|(x, y)| (x.sigma_yy - y.sigma_yy).powi(2))
            .sum();
        let den: f64 = cpu64.rows.iter().map(|y| y.sigma_yy.powi(2)).sum();
        (num / den).sqrt()
    };
    // Band: overlap (Jaccard) of the sets of compacted elements.
    let set = |o: &RunOutput| -> std::collections::BTreeSet<usize> {
        o.events
            .iter()
            .filter(|e| e.kind == EventKind::Compaction)
            .map(|e| e.index)
            .collect()
    };
    let jaccard = |a: &RunOutput| {
        let (x, y) = (set(a), set(&cpu64));
        x.intersection(&y).count() as f64 / x.union(&y).count().max(1) as f64
    };
    let (eg, e32) = (l2(&on_gpu), l2(&cpu32));
    let (jg, j32) = (jaccard(&on_gpu), jaccard(&cpu32));
    println!("σyy curve vs CPU f64: GPU {eg:.3e}, CPU f32 {e32:.3e}; compacted-set overlap: GPU {jg:.4}, CPU f32 {j32:.4}");
    assert!(eg < 0.05, "GPU stress–strain curve {eg} from f64");
    // measured 0.990 on lavapipe (Vulkan and GL): at least 1 − 10 × (1 − 0.990).
    assert!(jg >= 0.9, "GPU band overlaps the f64 band by only {jg}");
    Ok(())
}

fn the_fused_path_agrees_with_the_dispatch_path() -> Outcome {
    use cbdem::gpu::layout::GpuPath;
    let setup = fast("");
    adapter()?;
    let mut d = GpuEngine::with_path(&setup, None, Some(GpuPath::Dispatches)).unwrap();
    let mut f = GpuEngine::with_path(&setup, None, Some(GpuPath::Fused)).unwrap();
    let (a, b) = (
        full_run_n(&setup, &mut d, 300),
        full_run_n(&setup, &mut f, 300),
    );
    let (du, df) = distance(&a.1, &b.1);
    println!("fused vs dispatches after 15,000 time steps: |Δu| {du:.2e}, |ΔFn| {df:.2e} (relative), bit-identical: {}", a.1 == b.1);
    // Same functions in the same order per item: on lavapipe the two paths agree bit for bit.
    assert!(
        a.1 == b.1,
        "fused and dispatch paths differ: {du:e} (u), {df:e} (Fn)"
    );
    assert_eq!(a.0, b.0, "the σyy rows of the two paths");
    Ok(())
}

fn full_run_n(setup: &Setup, engine: &mut dyn Engine, n: u64) -> (Vec<f64>, State<f64>) {
    let out = run(setup, engine, n).unwrap();
    let rows = out
        .rows
        .iter()
        .map(|r| (r.sigma_yy * 1e-3).round())
        .collect();
    (rows, engine.state_f64())
}

fn two_gpu_runs_are_bit_identical() -> Outcome {
    let setup = fast("");
    let mut a = gpu(&setup)?;
    let mut b = gpu(&setup)?;
    let (sa, sb) = (advance(&setup, &mut a, 300), advance(&setup, &mut b, 300));
    assert!(sa == sb, "two GPU runs differ");
    Ok(())
}

fn a_scene_without_the_cap_runs_a_pipeline_without_it_with_the_same_result() -> Outcome {
    // cap.enabled = false compiles the cap out (CAP = false); Ff = 1e9 N keeps it in but unreachable.
    let off = fast("[cap]\nenabled = false\n");
    let unreachable = fast("[interelement]\nFf = 1e9\n");
    assert!(!off.switches.cap && unreachable.switches.cap);
    let cpu_off = advance(&off, &mut CpuEngine::<f32>::new(&off, 1), 300);
    let cpu_on = advance(
        &unreachable,
        &mut CpuEngine::<f32>::new(&unreachable, 1),
        300,
    );
    assert!(
        cpu_off == cpu_on,
        "CPU: cap compiled out differs from cap unreachable"
    );
    let mut g_off = gpu(&off)?;
    let mut g_on = gpu(&unreachable)?;
    let (a, b) = (
        advance(&off, &mut g_off, 300),
        advance(&unreachable, &mut g_on, 300),
    );
    assert!(a == b, "GPU: cap compiled out differs from cap unreachable");
    assert!(a.kin.iter().any(|k| k.u[1] != 0.0), "the scene was loaded");
    Ok(())
}

fn a_scene_too_large_for_the_adapter_is_refused_with_the_numbers() -> Outcome {
    // 1300 × 1300 elements: the bond buffer alone is ~162 MB (5.1e6 bonds × 32 B), beyond a
    // 128 MiB binding, while the scene fits this machine's memory (the set-up refuses scenes
    // that do not, before any GPU check).
    let text = "[lattice]\nrows = 1300\ncolumns = 1300\n[loading]\ncompressive_steps = 1\n";
    let setup = Setup::new(Scene::parse(text, "huge").unwrap(), false).unwrap();
    adapter()?;
    match GpuEngine::new(&setup, None) {
        Ok(_) => panic!("a 16e6-element scene was accepted"),
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.contains("too large") && msg.contains("bytes"), "{msg}");
        }
    }
    Ok(())
}

fn an_unknown_adapter_name_is_a_clear_error() -> Outcome {
    let setup = scene("", 1);
    let e = GpuEngine::new(&setup, Some("no-such-adapter-xyz"))
        .err()
        .expect("must fail");
    assert!(e.to_string().contains("no-such-adapter-xyz"), "{e}");
    Ok(())
}

/// Four scenes with different kernels (k = 0.5 and 2, the cap compiled out, the front-end
/// shrink), swept on one shared device twice, as GPU ensembles (three packs, one submission a
/// batch: what `cbdem sweep --backend gpu` does) and two at a time each its own engine
/// (`--no-ensemble`), give each scene's own single-scene GPU run byte for byte.
fn gpu_sweeps_packed_or_not_equal_each_scene_run_alone() -> Outcome {
    adapter()?;
    let dir = std::env::temp_dir().join(format!("cbdem-gpu-sweep-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let base =
        "[lattice]\nrows = 13\ncolumns = 48\n[walls]\nstep_y = 1.632e-7\nstep_x = 4.904e-8\n\
                [loading]\ncompressive_steps = 250\n[output]\nframes_every = 0\n";
    let mut files = Vec::new();
    for (name, extra) in [
        ("k05", "[cap]\nk = 0.5\n"),
        ("k2", "[cap]\nk = 2.0\n"),
        ("nocap", "[cap]\nenabled = false\n"),
        ("front", "[readings]\nshrink = \"front_end\"\n"),
    ] {
        let f = dir.join(format!("{name}.toml"));
        std::fs::write(&f, format!("name = \"{name}\"\n{base}{extra}")).unwrap();
        files.push(f);
    }
    let gpu = Backend::Gpu {
        adapter: None,
        path: None,
    };
    let mut swept = Vec::new();
    for ensemble in [true, false] {
        let out = dir.join(if ensemble { "ensemble" } else { "engines" });
        let opts = cbdem::run::sweep::SweepOptions {
            jobs: 2,
            ensemble,
            ..cbdem::run::sweep::SweepOptions::new(&out, gpu.clone())
        };
        let outcomes = cbdem::run::sweep::run_all(&files, &opts, &Silent).unwrap();
        for o in &outcomes {
            o.result.as_ref().expect("the scene ran");
        }
        swept.push((out, outcomes));
    }
    let mut compactions = 0;
    for (k, f) in files.iter().enumerate() {
        let setup = Setup::new(Scene::load(f).unwrap(), false).unwrap();
        let mut engine = cbdem::backend::engine(&setup, &gpu, &Silent).unwrap();
        let alone = dir.join("alone").join(&setup.scene.name);
        let steps = setup.scene.loading.compressive_steps;
        let opts = cbdem::run::folder::RunOptions::frames(0);
        let lock = cbdem::output::lock::FolderLock::take(&alone).unwrap();
        cbdem::run::folder::run_to_folder(&setup, engine.as_mut(), steps, &lock, opts, &Silent)
            .unwrap();
        for (out, outcomes) in &swept {
            let summary = outcomes[k].result.as_ref().unwrap();
            assert!(
                summary.backend.contains("ensemble") == out.ends_with("ensemble"),
                "{} ran on {}",
                setup.scene.name,
                summary.backend
            );
            for file in ["events.csv", "stress_strain.csv"] {
                let a = std::fs::read(out.join(&setup.scene.name).join(file)).unwrap();
                let b = std::fs::read(alone.join(file)).unwrap();
                assert!(
                    a == b,
                    "{} {file}: the sweep in {} differs from the run alone",
                    setup.scene.name,
                    out.display()
                );
            }
            compactions += summary.compactions;
        }
    }
    assert!(compactions > 0, "the scenes compacted");
    Ok(())
}

/// Everything a run hands the driver: each compressive step's row and events, and the state at
/// the end.
fn course(setup: &Setup, engine: &mut dyn Engine, n: u64) -> (Vec<String>, State<f64>) {
    steps(engine, setup, 1, n)
}

/// Five scenes in one ensemble: three packs (k = 0.5 and 2 share their switches; the cap
/// compiled out; the front-end shrink), two lattice sizes, two substep counts and two run
/// lengths (the shorter one leaves the lockstep early). Each member's rows, events and final
/// state are bit for bit those of the scene run alone on the GPU, each on its own thread.
fn an_ensemble_of_five_scenes_equals_each_scene_run_alone() -> Outcome {
    use std::sync::Arc;
    adapter()?;
    let scene = |name: &str, rows: u32, substeps: u32, extra: &str| {
        let text = format!(
            "name = \"{name}\"\n[lattice]\nrows = {rows}\ncolumns = 48\n[walls]\nstep_y = 1.632e-7\n\
             step_x = 4.904e-8\n[loading]\ncompressive_steps = 250\nsubsteps = {substeps}\n{extra}"
        );
        Setup::new(Scene::parse(&text, name).unwrap(), false).unwrap()
    };
    let setups = vec![
        scene("k05", 13, 50, "[cap]\nk = 0.5\n"),
        scene("k2", 13, 50, "[cap]\nk = 2.0\n"),
        scene("k2_tall", 17, 40, "[cap]\nk = 2.0\n"),
        scene("nocap", 13, 50, "[cap]\nenabled = false\n"),
        scene("front", 13, 50, "[readings]\nshrink = \"front_end\"\n"),
    ];
    let lengths = [250u64, 250, 250, 250, 170];
    let gpu_ctx = Arc::new(cbdem::gpu::GpuContext::new(None).unwrap());
    let refs: Vec<&Setup> = setups.iter().collect();
    let members = cbdem::gpu::ensemble::ensemble(gpu_ctx.clone(), &refs).unwrap();
    let together: Vec<(Vec<String>, State<f64>, u64)> = std::thread::scope(|t| {
        let runs: Vec<_> = members
            .into_iter()
            .zip(&setups)
            .zip(lengths)
            .map(|((mut m, s), n)| {
                t.spawn(move || {
                    let (rows, state) = course(s, &mut m, n);
                    (rows, state, m.batches())
                })
            })
            .collect();
        runs.into_iter().map(|r| r.join().unwrap()).collect()
    });
    let mut compactions = 0;
    for ((s, n), (rows, state, _)) in setups.iter().zip(lengths).zip(&together) {
        let mut alone = GpuEngine::on(gpu_ctx.clone(), s, None).unwrap();
        let (a_rows, a_state) = course(s, &mut alone, n);
        for (k, (x, y)) in rows.iter().zip(&a_rows).enumerate() {
            assert_eq!(
                x,
                y,
                "{}: compressive step {} differs from the run alone",
                s.scene.name,
                k + 1
            );
        }
        assert_eq!(rows.len(), a_rows.len());
        assert!(
            *state == a_state,
            "{}: the final state differs from the run alone",
            s.scene.name
        );
        compactions += a_state.flags.iter().map(|f| f.compactions).sum::<u32>();
    }
    assert!(compactions > 0, "the scenes compacted");
    // One submission per batch of all five: 250 compressive steps, 20 a batch.
    let batches = together.iter().map(|t| t.2).max().unwrap();
    println!("5 scenes, 3 packs: {batches} batches, {compactions} compactions");
    assert_eq!(batches, 250u64.div_ceil(20));
    Ok(())
}

/// A fused dispatch of 400 time steps of the 618-element front-end scene: lavapipe cuts it
/// short (measured: it stops after about 300, the same place each time), and the engine must
/// say so instead of handing out the rows of a half-run step. Where the adapter runs it whole
/// (a real GPU), it must equal the dispatch path.
fn a_fused_dispatch_cut_short_is_an_error_not_garbage() -> Outcome {
    use cbdem::gpu::layout::GpuPath;
    adapter()?;
    let setup = scene("[readings]\nshrink = \"front_end\"\n", 400);
    let mut fused = GpuEngine::with_path(&setup, None, Some(GpuPath::Fused)).unwrap();
    fused.set_horizon(20);
    let mut events = Vec::new();
    match fused.compressive_step(&setup, 1, &mut events) {
        Err(e) => {
            let e = e.to_string();
            println!("{e}");
            assert!(
                e.contains("cut a fused dispatch short") && e.contains("--gpu-path dispatches"),
                "{e}"
            );
            assert!(e.contains("400 time steps each"), "{e}");
        }
        Ok(()) => {
            let mut f = GpuEngine::with_path(&setup, None, Some(GpuPath::Fused)).unwrap();
            let mut d = GpuEngine::with_path(&setup, None, Some(GpuPath::Dispatches)).unwrap();
            let (a, b) = (advance(&setup, &mut f, 20), advance(&setup, &mut d, 20));
            assert!(a == b, "a whole fused run differs from the dispatch path");
        }
    }
    Ok(())
}

/// Two members: the front-end scene at 400 time steps per compressive step, which lavapipe
/// cuts short, and k = 2 at 50. The cut member fails with the words that say so; the other
/// runs on to the end and equals its run alone. A sweep would not pack the first on a CPU
/// adapter (`suits`), and its loop-iteration bound is past lavapipe's 65,535. On an adapter
/// that runs the long dispatch whole, both must equal their runs alone.
fn an_ensemble_member_cut_short_fails_alone() -> Outcome {
    use std::sync::Arc;
    adapter()?;
    let long = scene("[readings]\nshrink = \"front_end\"\n", 400);
    let short = fast("[cap]\nk = 2.0\n");
    let gpu_ctx = Arc::new(cbdem::gpu::GpuContext::new(None).unwrap());
    let cpu_adapter = gpu_ctx.info.device_type == wgpu::DeviceType::Cpu;
    assert!(cbdem::gpu::ensemble::loop_iterations(&long) > 65_535);
    assert_eq!(
        cbdem::gpu::ensemble::suits(&long, &gpu_ctx.info),
        !cpu_adapter
    );
    assert!(cbdem::gpu::ensemble::suits(&short, &gpu_ctx.info));
    let members = cbdem::gpu::ensemble::ensemble(gpu_ctx.clone(), &[&long, &short]).unwrap();
    let n = 60;
    type Course = Result<(Vec<String>, State<f64>), String>;
    let results: Vec<Course> = std::thread::scope(|t| {
        let runs: Vec<_> = members
            .into_iter()
            .zip([&long, &short])
            .map(|(mut m, s)| {
                t.spawn(move || {
                    m.set_horizon(n);
                    let mut out = Vec::new();
                    for cs in 1..=n {
                        let mut events = Vec::new();
                        m.compressive_step(s, cs, &mut events)
                            .map_err(|e| e.to_string())?;
                        out.push(format!("{:?} {:?}", m.measure(s, cs), events));
                    }
                    Ok((out, m.state_f64()))
                })
            })
            .collect();
        runs.into_iter().map(|r| r.join().unwrap()).collect()
    });
    for (s, r) in [&long, &short].into_iter().zip(&results) {
        let cut = cpu_adapter && std::ptr::eq(s, &long);
        match r {
            Err(e) if cut => {
                println!("{e}");
                assert!(e.contains("cut an ensemble dispatch short"), "{e}");
                assert!(
                    e.contains("400 time steps each") && e.contains("--no-ensemble"),
                    "{e}"
                );
            }
            Ok((rows, state)) if !cut => {
                let mut alone = GpuEngine::on(gpu_ctx.clone(), s, None).unwrap();
                let (a_rows, a_state) = course(s, &mut alone, n);
                assert_eq!(
                    rows, &a_rows,
                    "{}: rows differ from the run alone",
                    s.scene.name
                );
                assert!(
                    state == &a_state,
                    "{}: state differs from the run alone",
                    s.scene.name
                );
            }
            other => panic!(
                "{}: expected {}, got {:?}",
                s.scene.name,
                if cut { "the cut error" } else { "a whole run" },
                other.as_ref().map(|_| "a whole run")
            ),
        }
    }
    Ok(())
}

/// Rows `from..=to` of a member's run and its state at the end.
fn steps(m: &mut dyn Engine, s: &Setup, from: u64, to: u64) -> (Vec<String>, State<f64>) {
    m.set_horizon(to);
    let mut out = Vec::new();
    for cs in from..=to {
        let mut events = Vec::new();
        m.compressive_step(s, cs, &mut events).unwrap();
        out.push(format!("{:?} {:?}", m.measure(s, cs), events));
    }
    (out, m.state_f64())
}

/// The second member of a pack (its bonds and codes offset in the packed buffers) saves its
/// state at the end of a batch; a new ensemble restores it there and runs on. Its rows and
/// final state are those of the run that never stopped.
fn an_ensemble_member_resumes_from_its_saved_state() -> Outcome {
    use std::sync::Arc;
    adapter()?;
    let scene = |name: &str, k: f64| {
        let text = format!(
            "name = \"{name}\"\n[lattice]\nrows = 13\ncolumns = 48\n[walls]\nstep_y = 1.632e-7\n\
             step_x = 4.904e-8\n[loading]\ncompressive_steps = 250\n[cap]\nk = {k}\n"
        );
        Setup::new(Scene::parse(&text, name).unwrap(), false).unwrap()
    };
    let (first, second) = (scene("k2", 2.0), scene("k05", 0.5));
    let (save_at, end) = (160u64, 250u64);
    let gpu_ctx = Arc::new(cbdem::gpu::GpuContext::new(None).unwrap());
    let mut members = cbdem::gpu::ensemble::ensemble(gpu_ctx.clone(), &[&first, &second]).unwrap();
    let mut m2 = members.pop().unwrap();
    let mut m1 = members.pop().unwrap();
    let (saved, whole) = std::thread::scope(|t| {
        let f = &first;
        let other = t.spawn(move || steps(&mut m1, f, 1, end));
        steps(&mut m2, &second, 1, save_at);
        let saved = m2
            .saved_state()
            .expect("the state at a batch's end")
            .unwrap();
        let whole = steps(&mut m2, &second, save_at + 1, end);
        other.join().unwrap();
        (saved, whole)
    });
    let (state, time_steps) = saved;
    assert_eq!(time_steps, second.time_steps(save_at));
    let mut members = cbdem::gpu::ensemble::ensemble(gpu_ctx, &[&first, &second]).unwrap();
    let mut resumed = members.pop().unwrap();
    drop(members);
    resumed
        .restore(&second, save_at, time_steps, &state)
        .unwrap();
    let again = steps(&mut resumed, &second, save_at + 1, end);
    assert_eq!(again.0, whole.0, "the resumed member's rows");
    assert!(again.1 == whole.1, "the resumed member's final state");
    let compacted = whole.1.flags.iter().filter(|f| f.compactions > 0).count();
    println!("resumed at {save_at} of {end}: {compacted} elements compacted by the end");
    assert!(compacted > 0, "the member compacted");
    Ok(())
}

/// The paper's scene set (scenarios/paper: k = 0.5 to 2, strips of per-element k, cement,
/// the yield-4 and both-effects sets, the small and the large model), each shortened to 40
/// compressive steps with walls 400× faster per step so that it compacts, as one ensemble
/// (the scenes that suit one on this adapter): every member equals its run alone.
fn the_paper_scene_set_as_one_ensemble_equals_its_runs_alone() -> Outcome {
    use std::sync::Arc;
    adapter()?;
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/paper");
    let files = cbdem::run::sweep::scene_files(&[dir.into()]).unwrap();
    assert_eq!(files.len(), 14, "the paper's scene set");
    let n = 40;
    let gpu_ctx = Arc::new(cbdem::gpu::GpuContext::new(None).unwrap());
    let setups: Vec<Setup> = files
        .iter()
        .map(|f| {
            let mut v: toml::Value = std::fs::read_to_string(f).unwrap().parse().unwrap();
            let t = v.as_table_mut().unwrap();
            let table = |t: &mut toml::Table, k: &str| -> toml::Table {
                t.remove(k)
                    .and_then(|x| x.as_table().cloned())
                    .unwrap_or_default()
            };
            let mut loading = table(t, "loading");
            loading.insert("compressive_steps".into(), (n as i64).into());
            t.insert("loading".into(), loading.into());
            let mut walls = table(t, "walls");
            walls.insert("step_y".into(), 8.16e-7.into());
            walls.insert("step_x".into(), 2.452e-7.into());
            t.insert("walls".into(), walls.into());
            let text = toml::to_string(&v).unwrap();
            Setup::new(Scene::parse(&text, "paper").unwrap(), false).unwrap()
        })
        .filter(|s| cbdem::gpu::ensemble::suits(s, &gpu_ctx.info))
        .collect();
    let refs: Vec<&Setup> = setups.iter().collect();
    let members = cbdem::gpu::ensemble::ensemble(gpu_ctx.clone(), &refs).unwrap();
    let together: Vec<(Vec<String>, State<f64>)> = std::thread::scope(|t| {
        let runs: Vec<_> = members
            .into_iter()
            .zip(&setups)
            .map(|(mut m, s)| t.spawn(move || course(s, &mut m, n)))
            .collect();
        runs.into_iter().map(|r| r.join().unwrap()).collect()
    });
    let mut compacted = 0;
    for (s, (rows, state)) in setups.iter().zip(&together) {
        let mut alone = GpuEngine::on(gpu_ctx.clone(), s, None).unwrap();
        let (a_rows, a_state) = course(s, &mut alone, n);
        assert_eq!(
            rows, &a_rows,
            "{}: rows differ from the run alone",
            s.scene.name
        );
        assert!(
            state == &a_state,
            "{}: state differs from the run alone",
            s.scene.name
        );
        compacted += (a_state.flags.iter().any(|f| f.compactions > 0)) as usize;
    }
    let names: Vec<&str> = setups.iter().map(|s| s.scene.name.as_str()).collect();
    println!(
        "{} paper scenes in one ensemble ({}), {compacted} of them compacting",
        setups.len(),
        names.join(", ")
    );
    assert!(
        setups.len() >= 12,
        "only {} paper scenes suit an ensemble here",
        setups.len()
    );
    assert!(
        compacted >= setups.len() / 2,
        "{compacted} scenes compacted"
    );
    Ok(())
}
