//! `cbdem tip DIR --plot`: the replay reaches the tip element's compaction in the very state the
//! run had there, so the paths end where the run's own event says the trigger stood.

use std::path::PathBuf;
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

/// Runs the small model at k = 2, loaded 20× faster, into `out` without frames.
fn run_k2(out: &str, extra: &[&str]) {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/bench/sweep/small_k2_default.toml"
    );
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
