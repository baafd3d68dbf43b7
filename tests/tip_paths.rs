//! `cbdem tip DIR --plot`: the replay reaches the tip element's compaction in the very state the
//! run had there, so the paths end where the run's own event says the trigger stood.
//!
//! `cbdem tip DIR --decisions`: the replay is the run itself (CPU f64), each decision's k* is
//! where its two contacts' cap ratios tie, the counterfactual at the run's own k names the
//! run's own trigger, and gravity (the paper's §2.1 force sum) breaks the up–down mirror the
//! run keeps without it.

use std::path::{Path, PathBuf};
use std::process::Command;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cbdem-tip-paths-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn cbdem(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_cbdem"))
        .args(args)
        .output()
        .expect("cbdem runs");
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "cbdem {args:?}: {text}");
    text
}

const SMALL_K2: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/scenarios/bench/sweep/small_k2_default.toml"
);

/// Runs `scene` into `out` without frames, on one thread.
fn run_scene(scene: &str, out: &str, extra: &[&str]) {
    let mut args = vec![
        "run",
        scene,
        "--out",
        out,
        "--frames-every",
        "0",
        "--quiet",
        "--threads",
        "1",
    ];
    args.extend_from_slice(extra);
    cbdem(&args);
}

/// Runs the small model at k = 2, loaded 20× faster, into `out` without frames.
fn run_k2(out: &str, extra: &[&str]) {
    run_scene(SMALL_K2, out, extra);
}

#[test]
fn the_tip_paths_end_at_the_runs_own_trigger_state() {
    let out = dir("k2");
    let o = out.to_str().unwrap();
    // The small model at k = 2 loaded 20× faster (900 compressive steps): its central onset is
    // element 260 at compressive step 698.
    run_k2(o, &[]);
    let text = cbdem(&["tip", o, "--plot", "--element", "260"]);
    assert!(text.contains("← trigger"), "{text}");
    let t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("tip_paths.json")).unwrap())
            .unwrap();
    let a = t["element"].as_u64().unwrap();
    let cs = t["compressive_step"].as_u64().unwrap();
    let bonds = t["bonds"].as_array().unwrap();
    assert_eq!(bonds.len(), 6, "an interior element has six bonds");
    let trigger: Vec<&serde_json::Value> = bonds.iter().filter(|b| b["trigger"] == true).collect();
    assert_eq!(trigger.len(), 1);
    let path = trigger[0]["path"].as_array().unwrap();
    assert_eq!(
        path.len() as u64,
        cs,
        "one point per compressive step from the first"
    );
    // The run's event of A's first compaction: Fn and |Fs| of its trigger.
    let events = std::fs::read_to_string(out.join("events.csv")).unwrap();
    let ev: Vec<&str> = events
        .lines()
        .find(|l| {
            let f: Vec<&str> = l.split(',').collect();
            f[1] == "compaction" && f[2] == a.to_string()
        })
        .expect("A compacted")
        .split(',')
        .collect();
    assert_eq!(ev[0].parse::<u64>().unwrap().div_ceil(50), cs);
    let (fn_, fs) = (ev[4].parse::<f64>().unwrap(), ev[5].parse::<f64>().unwrap());
    let last = path.last().unwrap().as_array().unwrap();
    let (pf, ps) = (last[0].as_f64().unwrap(), last[1].as_f64().unwrap());
    // events.csv holds 10 significant digits.
    assert!(
        (pf - fn_).abs() <= 1e-8 * fn_,
        "Fn {pf} against the event's {fn_}"
    );
    assert!(
        (ps - fs).abs() <= 1e-8 * fs.max(1.0),
        "|Fs| {ps} against the event's {fs}"
    );
    assert!(
        trigger[0]["r_at_compaction"].as_f64().unwrap() >= 1.0,
        "the trigger is at its cap"
    );
    // Every other bond of A is inside the cap at that step.
    for b in bonds.iter().filter(|b| b["trigger"] == false) {
        assert!(b["r_at_compaction"].as_f64().unwrap() < 1.0);
    }
    let png = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(out.join("tip_paths.png")).unwrap(),
    ));
    let info = png.read_info().unwrap().info().clone();
    assert_eq!((info.width, info.height), (1800, 800));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn an_element_without_a_tip_record_is_refused_by_name() {
    let out = dir("refused");
    let o = out.to_str().unwrap();
    run_k2(o, &["--steps", "100"]);
    let res = Command::new(env!("CARGO_BIN_EXE_cbdem"))
        .args(["tip", o, "--plot", "--element", "0"])
        .output()
        .unwrap();
    assert!(!res.status.success());
    let err = String::from_utf8_lossy(&res.stderr);
    assert!(err.contains("tip --element"), "{err}");
    let _ = std::fs::remove_dir_all(&out);
}

/// The small model at k = 2 loaded 20× faster (900 compressive steps), with `gravity` m/s².
fn run(out: &Path, gravity: f64) {
    let base = std::fs::read_to_string(SMALL_K2).unwrap();
    let text = base.replace("[loading]", &format!("[loading]\ngravity = {gravity:?}"));
    std::fs::create_dir_all(out).unwrap();
    let scene = out.with_extension("toml");
    std::fs::write(&scene, text).unwrap();
    run_scene(scene.to_str().unwrap(), out.to_str().unwrap(), &["--force"]);
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn r(c: &serde_json::Value, inv_k: f64) -> f64 {
    let (f, s, ff) = (
        c["fn_"].as_f64().unwrap(),
        c["fs"].as_f64().unwrap(),
        c["ff"].as_f64().unwrap(),
    );
    (f * f + (s * inv_k).powi(2)) / (ff * ff)
}

#[test]
fn decisions_replay_the_run_and_their_k_star_is_a_tie() {
    let out = dir("decisions-k2");
    run(&out, 0.0);
    let o = out.to_str().unwrap();
    let text = cbdem(&["tip", o, "--decisions"]);
    assert!(!text.contains("parts from the run"), "{text}");
    let s = json(&out.join("decisions.json"));
    assert!(
        s["diverged_at"].is_null(),
        "the replay is the run: {}",
        s["diverged_at"]
    );
    let decisions = s["decisions"].as_array().unwrap();
    let cf = s["counterfactual"].as_array().unwrap();
    assert_eq!(cf.len() as u64, s["compactions"].as_u64().unwrap());
    println!(
        "{} decision points of {} compactions",
        decisions.len(),
        cf.len()
    );
    assert!(!decisions.is_empty(), "{text}");
    for d in decisions {
        let (w, l) = (&d["winner"], &d["loser"]);
        // The run's own k = 2: the winner is at its cap and ahead, within 3 % on √r.
        let (rw, rl) = (r(w, 0.5), r(l, 0.5));
        assert!(rw >= 1.0 && rw >= rl, "{d}");
        assert!((rw.sqrt() - rl.sqrt()) <= 0.03 * rw.sqrt(), "{d}");
        let shear = |c: &serde_json::Value| c["fs"].as_f64().unwrap() / c["fn_"].as_f64().unwrap();
        assert!((shear(w) - shear(l)).abs() > 0.05, "{d}");
        if let Some(k) = d["k_star"].as_f64() {
            // At k* the two tie; on either side each leads once.
            let (a, b) = (r(w, 1.0 / k), r(l, 1.0 / k));
            assert!((a - b).abs() <= 1e-12 * a, "k* {k}: {a} against {b}");
            let lead = |kk: f64| r(w, 1.0 / kk) > r(l, 1.0 / kk);
            assert_ne!(lead(0.9 * k), lead(1.1 * k), "{d}");
        }
        // The counterfactual at k = 2 (the fifth k of the set) names the run's trigger.
        let step = d["step"].as_u64().unwrap();
        let element = d["element"].as_u64().unwrap();
        let row = cf
            .iter()
            .find(|c| c["step"] == step && c["element"] == element)
            .unwrap();
        let partner = w["partner"].as_u64().unwrap();
        assert!(
            row["winners"][4]
                .as_str()
                .unwrap()
                .ends_with(&format!(" to {partner}")),
            "{row} against {d}"
        );
    }
    for f in ["decisions.csv", "counterfactual_k.csv"] {
        let t = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(t.lines().count() > 1, "{f}");
    }
    // Without gravity this run is mirror-symmetric about the middle row as it grows: the
    // compaction counts are those of the mirror image, exactly (measured 0 at every sample).
    for p in s["symmetry"].as_array().unwrap() {
        assert_eq!(p["up_down"].as_f64(), Some(0.0), "{p}");
        assert_eq!(p["left_right"].as_f64(), Some(0.0), "{p}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// Largest up–down (about the middle row: u_x equal, u_y opposite) and left–right mirror
/// difference of the displacements after `steps` compressive steps, relative to the largest |u|.
fn mirror_asymmetry(gravity: f64, steps: u64) -> (f64, f64) {
    use cbdem::engine::Engine;
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/small_k2.toml"
    ))
    .unwrap();
    let mut scene = cbdem::scene::Scene::parse(&text, "small_k2").unwrap();
    scene.loading.gravity = gravity;
    let setup = cbdem::model::setup::Setup::new(scene, false).unwrap();
    let mut e = cbdem::cpu::engine::CpuEngine::<f64>::new(&setup, 1);
    let mut events = Vec::new();
    for cs in 1..=steps {
        e.compressive_step(&setup, cs, &mut events).unwrap();
    }
    let u: Vec<[f64; 2]> = e.state.kin.iter().map(|k| k.u).collect();
    let scale = u.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    let (mut ud, mut lr) = (0.0f64, 0.0f64);
    for i in 0..u.len() {
        let m = cbdem::studies::decisions::replay::up_down_mirror(&setup, i).unwrap();
        ud = ud
            .max((u[i][0] - u[m][0]).abs())
            .max((u[i][1] + u[m][1]).abs());
        let m = setup.lattice.mirror(i);
        lr = lr
            .max((u[i][0] + u[m][0]).abs())
            .max((u[i][1] - u[m][1]).abs());
    }
    (ud / scale, lr / scale)
}

#[test]
fn gravity_breaks_the_up_down_mirror_and_keeps_the_left_right_one() {
    // 400 compressive steps of the small model: loaded, before the first compaction.
    let (ud0, lr0) = mirror_asymmetry(0.0, 400);
    let (ud, lr) = mirror_asymmetry(9.81, 400);
    println!("up–down / left–right mirror asymmetry of u: no gravity {ud0:.2e} / {lr0:.2e}, gravity {ud:.2e} / {lr:.2e}");
    // Measured on x86 CPU f64 (2-core Zen 3 VM): no gravity 2.4e-12 / 5.6e-12 (round-off),
    // gravity 1.08e-4 / 5.6e-12; bounds about 10× off each.
    assert!(ud0 < 3e-11 && lr0 < 6e-11, "{ud0} {lr0}");
    assert!(lr < 6e-11, "gravity pulls in −y only: {lr}");
    assert!(ud > 1e-5, "gravity breaks the up–down mirror: {ud}");
}
