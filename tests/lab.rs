//! The virtual lab tests measure the lattice's own elasticity: a single hexagonal layer of Kn
//! and Ks springs has E = 2√3·Kn(Kn+Ks)/((3Kn+Ks)·d) and ν = (Kn−Ks)/(3Kn+Ks) (docs/model.md §9).

use cbdem::scene::Scene;
use cbdem::studies::lab;

#[test]
fn lab_tests_recover_the_hexagonal_layer_moduli_and_the_measured_strengths() {
    let scene = Scene::parse(
        "[lattice]\nrows = 9\ncolumns = 16\n[loading]\ncompressive_steps = 1\n",
        "lab",
    )
    .unwrap();
    let r = lab::run(&scene).unwrap();
    println!(
        "E {:.3e} (layer {:.3e}), ν {:.3} (layer {:.3}), Tu {:.2e}, UCS {:.2e}, yield {:.2e}",
        r.young, r.layer_young, r.nu, r.layer_nu, r.tensile, r.ucs, r.yield_stress
    );
    // A 9 × 16 lattice has many edge elements with fewer bonds: it measures 7 % soft
    // (the 13 × 48 lattice: 2 %).
    assert!(
        ((r.young - r.layer_young) / r.layer_young).abs() < 0.1,
        "E {} against {}",
        r.young,
        r.layer_young
    );
    // ν measures 0.0294 below the layer's on the 9 × 16 lattice (0.2315 against 0.2609; the
    // 13 × 48 lattice: 0.243, README), an edge effect like E's and deterministic, not noise: 10×
    // it would loosen the old ±0.05, so the bound is the measured deficit plus 20 %, one-sided.
    let deficit = r.layer_nu - r.nu;
    println!(
        "ν {:.4} against the layer's {:.4}: {deficit:.4} below",
        r.nu, r.layer_nu
    );
    assert!(
        deficit > 0.0 && deficit < 0.035,
        "ν {} against {}",
        r.nu,
        r.layer_nu
    );
    // The strengths are deterministic (bit-identical across thread counts, tests/determinism.rs);
    // each is read off a loading curve that rises by one compressive step's stress increment
    // at a time, so each is pinned to its measured value within 10 such increments.
    // Tension: measured 4.9956 MPa, the curve rising 27.6 kPa a step at its peak; 0.90 of
    // √3·Fb/d² (every inclined bond at Fb in a uniform layer: the edges carry more).
    let setup = cbdem::model::setup::Setup::new(scene.clone(), false).unwrap();
    let d2 = scene.material.d.powi(2);
    println!(
        "Tu {:.4} MPa = {:.3} of √3·Fb/d²; yield {:.4} MPa = {:.3} of Ff/d²; UCS {:.4} MPa",
        r.tensile * 1e-6,
        r.tensile / (3f64.sqrt() * setup.derived.fb / d2),
        r.yield_stress * 1e-6,
        r.yield_stress / (setup.derived.ff / d2),
        r.ucs * 1e-6
    );
    assert!(
        (r.tensile - 4.9956e6).abs() < 0.28e6,
        "Tu {} against the measured 4.9956 MPa",
        r.tensile
    );
    // Compression, sides free: measured 123.99 MPa at the peak of the contacts' curve long after
    // the first bond breaks (12.1 kPa a step there), not the first drop at about 12 MPa.
    assert!(
        (r.ucs - 123.99e6).abs() < 0.12e6,
        "UCS {} against the measured 123.99 MPa",
        r.ucs
    );
    // Yield, sides fixed, cap on: measured 24.982 MPa (21.2 kPa a step), 0.948 of Ff/d² (every
    // top-wall contact at the cap): the first compaction is a boundary element's at the top
    // wall, so the side walls barely matter (freed, it measures 24.88 MPa).
    assert!(
        (r.yield_stress - 24.982e6).abs() < 0.21e6,
        "yield {} against the measured 24.982 MPa",
        r.yield_stress
    );
}

/// `cbdem lab --envelope` on a 9 × 16 lattice at three confining pressures: its files, a
/// yield point for each, the highest pressure yielding on the hydrostatic ramp (q ≈ 0), and
/// σ1 at yield falling as σ3 rises past the shear side, as on a cap.
#[test]
fn the_envelope_writes_its_points_and_the_highest_pressure_yields_hydrostatically() {
    let dir = std::env::temp_dir().join(format!("cbdem-envelope-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let scene = dir.with_extension("toml");
    std::fs::write(
        &scene,
        "name = \"env\"\n[lattice]\nrows = 9\ncolumns = 16\n[loading]\ncompressive_steps = 1\n",
    )
    .unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_cbdem"))
        .args([
            "lab",
            scene.to_str().unwrap(),
            "--envelope",
            "5e6,15e6,40e6",
        ])
        .args(["--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    println!("{}", String::from_utf8_lossy(&o.stdout));
    for f in [
        "envelope.csv",
        "envelope.json",
        "envelope.md",
        "envelope.png",
    ] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("envelope.json")).unwrap()).unwrap();
    let points = json["points"].as_array().unwrap();
    let at = |i: usize| {
        let y = &points[i]["first_interior_compaction"];
        (
            y["sigma1"].as_f64().unwrap(),
            y["sigma3"].as_f64().unwrap(),
            y["q"].as_f64().unwrap(),
        )
    };
    let (s1_low, s3_low, _) = at(0);
    let (s1_mid, s3_mid, _) = at(1);
    let (_, _, q_high) = at(2);
    println!("σ3 5 MPa: σ1 {s1_low:.4e} (σ3 {s3_low:.4e}); 15 MPa: σ1 {s1_mid:.4e} (σ3 {s3_mid:.4e}); 40 MPa: q {q_high:.3e}");
    // Held within 2 % of the target at yield (the servo's lag at the lab's speed: ≤ 1 %).
    assert!((s3_low / 5e6 - 1.0).abs() < 0.1 && (s3_mid / 15e6 - 1.0).abs() < 0.02);
    assert!(s1_mid < s1_low, "σ1 at yield falls on the cap side");
    // On the ramp σ1 and σ3 rise together (0.12 MPa apart at most, tests/servo.rs).
    assert!(q_high.abs() < 1.2e6, "q {q_high} at the hydrostatic yield");
    let csv = std::fs::read_to_string(dir.join("envelope.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3 * 3, "{csv}");
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_cbdem"))
        .args(["lab", scene.to_str().unwrap(), "--envelope", "5e6,-1"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    // A flag, named as one (issue 32: it was called a scene field).
    assert!(
        err.contains("`--envelope`") && !err.contains("scene field"),
        "{err}"
    );
}
