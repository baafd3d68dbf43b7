//! The stiff and extreme scenes of scenarios/stress/: each runs stably or is refused clearly.
//!
//! Shortening (stated here, as the issue asks): scenes of the small model run 900 compressive
//! steps with the walls moving 20× further per step — the whole strain of the 18,000-step
//! protocol, through the first compactions — instead of 18,000; `fast_loading` runs as it is;
//! `million` runs one compressive step of 50 time steps.

use std::path::Path;

use cbdem::cpu::engine::CpuEngine;
use cbdem::engine::Engine;
use cbdem::model::setup::Setup;
use cbdem::run::folder::run;
use cbdem::scene::Scene;
use cbdem::Error;

fn scene(name: &str) -> Scene {
    Scene::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios/stress")
            .join(format!("{name}.toml")),
    )
    .unwrap()
}

fn shortened(mut s: Scene) -> Scene {
    s.walls.step_x *= 20.0;
    s.walls.step_y *= 20.0;
    s.loading.compressive_steps = 900;
    s
}

/// Runs the scene and checks that it stayed physical: no guard stop, finite and bounded energy,
/// σyy within the cap's reach and its peak within 5 % of `peak_mpa`, the peak measured on this
/// scene. The same model at dt = 0.5 and 0.9 of the critical step peaks 1.5 % apart (30.05 and
/// 29.60 MPa): the peak's numerical spread, which the 5 % covers three times over.
fn runs_stably(s: Scene, peak_mpa: f64) -> cbdem::run::folder::RunOutput {
    let name = s.name.clone();
    let steps = s.loading.compressive_steps;
    let setup = Setup::new(s, false).unwrap_or_else(|e| panic!("{name} refused: {e}"));
    let mut engine = CpuEngine::<f64>::new(&setup, 2);
    let out = run(&setup, &mut engine, steps).unwrap();
    assert!(out.stopped.is_none(), "{name}: {:?}", out.stopped);
    assert_eq!(out.rows.len() as u64, steps);
    // Bounded energy: the run's own energy guard (kinetic ≤ 10× the walls' work) did not stop
    // it; here the kinetic energy must also stay below the elastic energy the walls could store,
    // σyy·εyy·volume at the peak stress.
    let vol = setup.lattice.width * setup.lattice.height * setup.lattice.d;
    let peak = out.rows.iter().map(|r| r.sigma_yy).fold(0.0, f64::max);
    let cap = 3f64.sqrt() * setup.derived.ff / setup.lattice.d.powi(2);
    assert!(
        (peak * 1e-6 / peak_mpa - 1.0).abs() < 0.05,
        "{name}: peak σyy {:.3} MPa, measured {peak_mpa} MPa",
        peak * 1e-6
    );
    for r in &out.rows {
        assert!(
            r.sigma_yy.is_finite() && r.sigma_xx.is_finite() && r.kinetic.is_finite(),
            "{name}: {r:?}"
        );
        // The walls push only, so σyy ≥ 0; the cap keeps each contact near Ff, so σyy stays
        // below √3·Ff/d², a layer's σyy with every inclined bond at Ff (measured: at most
        // 1.28·Ff/d², small_d; 1.00 to 1.14 on the d = 1 mm scenes).
        assert!(
            r.sigma_yy >= 0.0 && r.sigma_yy < cap,
            "{name}: σyy {} at step {}, √3·Ff/d² {cap}",
            r.sigma_yy,
            r.compressive_step
        );
        // A compaction can put at most its six bonds into tension by the radius lost.
        let injected = r.compactions as f64 * 3.0 * setup.derived.kn * setup.derived.shrink.powi(2);
        assert!(
            r.kinetic < peak * r.eps_yy.max(1e-6) * vol + injected,
            "{name}: kinetic {} J at step {}",
            r.kinetic,
            r.compressive_step
        );
    }
    let last = out.rows.last().unwrap();
    if name != "all_compact" {
        assert!(
            last.sigma_yy > 0.0,
            "{name}: the loaded model carries compression"
        );
    }
    println!(
        "{name}: σyy {:.2} MPa at εyy {:.3} %, {} compactions, {} broken bonds",
        last.sigma_yy * 1e-6,
        last.eps_yy * 100.0,
        last.compactions,
        last.broken_bonds
    );
    out
}

fn refused(s: Scene) -> Error {
    let name = s.name.clone();
    match Setup::new(s, false) {
        Ok(_) => panic!("{name} was accepted"),
        Err(e) => e,
    }
}

#[test]
fn stiff_rock_runs() {
    runs_stably(shortened(scene("stiff_e46")), 26.374);
}

#[test]
fn dt_at_half_and_0_9_of_critical_run() {
    let half = runs_stably(shortened(scene("dt_half_critical")), 30.050);
    let near = runs_stably(shortened(scene("dt_0.9_critical")), 29.598);
    assert!(half.summary.compactions > 0 && near.summary.compactions > 0);
}

#[test]
fn extreme_cap_aspect_ratios_run() {
    // k = 0.1 puts the shear force into the cap: its elements yield at about half the stress.
    for (k, peak) in [("k_0.1", 15.970), ("k_10", 29.137), ("k_inf", 29.137)] {
        let out = runs_stably(shortened(scene(k)), peak);
        assert!(out.summary.compactions > 0, "{k} compacted nothing");
    }
}

#[test]
fn every_element_compacting_runs_and_stops_at_max_compactions() {
    // Every element reaches its cap at the first load; shrinking tears the intact bonds, the
    // lattice loosens (most bonds break) and loses contact with the walls — but stays finite.
    let setup = Setup::new(shortened(scene("all_compact")), false).unwrap();
    let mut engine = CpuEngine::<f64>::new(&setup, 2);
    let out = run(&setup, &mut engine, 900).unwrap();
    assert!(out.stopped.is_none(), "{:?}", out.stopped);
    let last = out.rows.last().unwrap();
    assert!(
        last.compacted as f64 > 0.7 * setup.lattice.len() as f64,
        "most elements compact: {}",
        last.compacted
    );
    assert!(
        engine.state.flags.iter().all(|f| f.compactions <= 2),
        "never more than max_compactions"
    );
    assert!(out
        .rows
        .iter()
        .all(|r| r.sigma_yy.is_finite() && r.kinetic.is_finite()));
    // Its peak is the first load's, 19.9 kPa, before the elements shrink away from the walls.
    runs_stably(shortened(scene("all_compact")), 0.019914);
}

#[test]
fn loading_100_times_faster_runs() {
    runs_stably(scene("fast_loading"), 28.507);
}

#[test]
fn small_elements_are_refused_with_the_default_dt_and_run_with_a_scaled_one() {
    let e = refused(scene("small_d_default_dt"));
    assert!(matches!(e, Error::Unstable { .. }), "{e}");
    assert!(e.to_string().contains("loading.dt"));
    runs_stably(shortened(scene("small_d")), 33.610);
}

#[test]
fn dt_above_critical_is_refused() {
    let e = refused(scene("dt_above_critical"));
    match e {
        Error::Unstable { dt, dt_crit, .. } => {
            assert!((dt / dt_crit - 1.1).abs() < 0.01, "{dt} / {dt_crit}")
        }
        other => panic!("{other}"),
    }
}

#[test]
fn a_million_elements_run_one_compressive_step() {
    let mut s = scene("million");
    s.loading.compressive_steps = 1;
    let setup = Setup::new(s, false).unwrap();
    assert_eq!(setup.lattice.len(), 1_000_758);
    let mut engine = CpuEngine::<f32>::new(&setup, 2);
    let mut events = Vec::new();
    engine.compressive_step(&setup, 1, &mut events).unwrap();
    engine.guard(&setup, 1).unwrap();
    let row = engine.measure(&setup, 1);
    assert!(row.sigma_yy.is_finite() && row.sigma_yy > 0.0, "{row:?}");
}

#[test]
fn an_unstable_run_allowed_anyway_is_stopped_with_the_step_and_element() {
    // 2 × the bound is above the lattice's true limit (the bound is 0.72 of it); without damping it blows up.
    let dir = std::env::temp_dir().join(format!("cbdem-unstable-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = Setup::new(scene("dt_half_critical"), false).unwrap();
    let dt = 2.0 * base.derived.dt_crit;
    let path = dir.join("unstable.toml");
    std::fs::write(
        &path,
        format!("[lattice]\nrows = 13\ncolumns = 48\n[loading]\ncompressive_steps = 400\ndt = {dt:e}\neta = 0.0\n[output]\nframes_every = 0\n"),
    )
    .unwrap();
    let bin = env!("CARGO_BIN_EXE_cbdem");
    let out = std::process::Command::new(bin)
        .arg("run")
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("stability limit"));
    let out_dir = dir.join("out");
    let out = std::process::Command::new(bin)
        .args(["run", "--allow-unstable", "--quiet", "--out"])
        .arg(&out_dir)
        .arg(&path)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("run stopped at time step") && err.contains("of element"),
        "{err}"
    );
    assert!(
        !err.contains("panicked") && !err.to_lowercase().contains("nan,"),
        "{err}"
    );
    let csv = std::fs::read_to_string(out_dir.join("stress_strain.csv")).unwrap();
    assert!(
        !csv.contains("NaN") && !csv.contains("inf"),
        "outputs up to the stop are clean"
    );
    let summary = std::fs::read_to_string(out_dir.join("summary.json")).unwrap();
    assert!(summary.contains("run stopped"), "{summary}");
    std::fs::remove_dir_all(&dir).ok();
}
