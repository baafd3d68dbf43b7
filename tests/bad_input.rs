//! Every bad scene gets a clear error naming the field and the allowed range.

use std::process::Command;

use cbdem::model::setup::Setup;
use cbdem::scene::Scene;
use cbdem::Error;

const BASE: &str = "[lattice]\nrows = 13\ncolumns = 48\n[loading]\ncompressive_steps = 10\n";

/// BASE with `key = value` set in `section` (a table edit, then written back as TOML).
fn with(section: &str, key: &str, value: &str) -> String {
    let mut doc: toml::Table = BASE.parse().unwrap();
    let v: toml::Table = format!("v = {value}").parse().unwrap();
    let table = doc
        .entry(section)
        .or_insert_with(|| toml::Value::Table(Default::default()))
        .as_table_mut()
        .unwrap();
    table.insert(key.into(), v["v"].clone());
    toml::to_string(&doc).unwrap()
}

fn error_of(text: &str) -> Error {
    match Scene::parse(text, "bad").and_then(|s| Setup::new(s, false)) {
        Ok(_) => panic!("scene accepted:\n{text}"),
        Err(e) => e,
    }
}

fn assert_names(e: &Error, field: &str, range_hint: &str) {
    let msg = e.to_string();
    assert!(
        msg.contains(field),
        "message does not name `{field}`: {msg}"
    );
    assert!(
        msg.contains(range_hint),
        "message does not state the range ({range_hint}): {msg}"
    );
}

#[test]
fn malformed_toml_is_refused_with_its_line() {
    let e = error_of("[lattice\nrows = 13\n");
    assert!(matches!(e, Error::Toml { .. }), "{e}");
    assert!(e.to_string().contains("line 1"), "{e}");
}

#[test]
fn unknown_keys_are_refused_by_name() {
    let e = error_of(&format!("{BASE}[cap]\nkk = 2.0\n"));
    assert!(matches!(e, Error::Toml { .. }));
    assert!(e.to_string().contains("kk"), "{e}");
    let e = error_of(&format!("{BASE}[capp]\nk = 2.0\n"));
    assert!(e.to_string().contains("capp"), "{e}");
    let e = error_of(&format!("{BASE}[readings]\nshrink = \"both\"\n"));
    assert!(
        e.to_string().contains("every_element"),
        "lists the allowed readings: {e}"
    );
}

#[test]
fn missing_required_values_are_named() {
    let e = error_of("[lattice]\nrows = 13\n[loading]\ncompressive_steps = 10\n");
    assert!(matches!(e, Error::Missing { .. }));
    assert_names(&e, "lattice.columns", "integer ≥ 2");
    let e = error_of("[lattice]\nrows = 13\ncolumns = 48\n");
    assert_names(&e, "loading.compressive_steps", "integer ≥ 1");
}

#[test]
fn wrong_types_are_refused() {
    let e = error_of(&with("lattice", "rows", "\"thirteen\""));
    assert!(e.to_string().contains("rows"), "{e}");
}

#[test]
fn zero_and_negative_sizes_are_refused() {
    for (section, key, value, field, hint) in [
        ("lattice", "rows", "0", "lattice.rows", "≥ 1"),
        ("lattice", "columns", "1", "lattice.columns", "≥ 2"),
        ("lattice", "rows", "-3", "lattice.rows", "≥ 1"),
        ("material", "d", "0.0", "material.d", "> 0"),
        ("material", "d", "-1e-3", "material.d", "> 0"),
        ("material", "E", "0.0", "material.E", "> 0"),
        ("material", "rho", "-2250.0", "material.rho", "> 0"),
        ("cap", "epsilon", "0.0", "cap.epsilon", "> 0"),
        ("cap", "k", "0.0", "cap.k", "> 0"),
        ("cap", "max_compactions", "-1", "cap.max_compactions", "≥ 0"),
        ("loading", "dt", "0.0", "loading.dt", "> 0"),
        ("loading", "eta", "-0.1", "loading.eta", "≥ 0"),
        ("walls", "step_y", "-1e-9", "walls.step_y", "≥ 0"),
        ("seeds", "factor", "0.0", "seeds.factor", "> 0"),
        // Found by tests/fuzz_scene.rs: d = 4e194 m made the mass infinite and the critical step infinite.
        ("material", "d", "4e194", "material.d", "≤ 1e0"),
        ("material", "E", "1e300", "material.E", "≤ 1e13"),
    ] {
        let e = error_of(&with(section, key, value));
        assert!(matches!(e, Error::Invalid { .. }), "{field}: {e}");
        assert_names(&e, field, hint);
    }
}

#[test]
fn non_finite_values_are_refused() {
    for (section, key, field) in [
        ("material", "E", "material.E"),
        ("material", "nu", "material.nu"),
        ("loading", "dt", "loading.dt"),
        ("cap", "k", "cap.k"),
    ] {
        let e = error_of(&with(section, key, "nan"));
        assert_names(&e, field, "");
    }
    let e = error_of(&with("loading", "dt", "inf"));
    assert_names(&e, "loading.dt", "finite");
}

#[test]
fn poisson_ratio_at_or_above_the_limit_is_refused() {
    for nu in ["0.2", "0.25", "0.49"] {
        let e = error_of(&with("material", "nu", nu));
        assert_names(&e, "material.nu", "< 0.2000");
        assert!(e.to_string().contains("Ks ≤ 0"), "{e}");
    }
    // The 2-D conversion allows up to 1/3.
    let ok = format!("{}conversion = \"2d\"\n", with("material", "nu", "0.25"));
    assert!(Scene::parse(&ok, "ok").is_ok());
    let e = error_of(&format!(
        "{}conversion = \"2d\"\n",
        with("material", "nu", "0.34")
    ));
    assert_names(&e, "material.nu", "< 0.3333");
}

#[test]
fn zero_steps_are_refused() {
    let e = error_of(&with("loading", "compressive_steps", "0"));
    assert_names(&e, "loading.compressive_steps", "≥ 1");
    let e = error_of(&with("loading", "substeps", "0"));
    assert_names(&e, "loading.substeps", "≥ 1");
}

#[test]
fn a_dt_above_the_stability_limit_is_refused_with_both_numbers() {
    let setup = Setup::new(Scene::parse(BASE, "ok").unwrap(), false).unwrap();
    let crit = setup.derived.dt_crit;
    let text = with("loading", "dt", &format!("{:e}", crit * 1.1));
    let e = error_of(&text);
    match &e {
        Error::Unstable { dt, dt_crit, .. } => {
            assert!((dt / dt_crit - 1.1).abs() < 1e-9);
        }
        other => panic!("expected Unstable, got {other}"),
    }
    assert_names(&e, "loading.dt", "stability limit");
    assert!(e.to_string().contains(&format!("{crit:.4e}")), "{e}");
    // Just below the limit is accepted; --allow-unstable accepts it too.
    assert!(Setup::new(
        Scene::parse(&with("loading", "dt", &format!("{:e}", crit * 0.99)), "x").unwrap(),
        false
    )
    .is_ok());
    assert!(Setup::new(Scene::parse(&text, "x").unwrap(), true).is_ok());
    // Stiffer walls lower the limit.
    let stiff = format!("{BASE}[walls]\nKw = 1e9\n");
    let stiff = Setup::new(Scene::parse(&stiff, "stiff").unwrap(), true).unwrap();
    assert!(stiff.derived.dt_crit < crit);
}

#[test]
fn seeds_outside_the_lattice_are_refused() {
    let e = error_of(&format!("{BASE}[seeds]\nelements = [[6, 23], [13, 0]]\n"));
    assert_names(&e, "seeds.elements[1]", "0..13");
    let e = error_of(&format!("{BASE}[seeds]\nelements = [[5, 47]]\n"));
    assert_names(&e, "seeds.elements[0]", "0..47");
}

#[test]
fn the_cli_reports_bad_scenes_without_panicking() {
    let dir = std::env::temp_dir().join(format!("cbdem-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(&path, with("material", "nu", "0.3")).unwrap();
    for cmd in ["check", "run"] {
        let out = Command::new(env!("CARGO_BIN_EXE_cbdem"))
            .arg(cmd)
            .arg(&path)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{cmd}: {err}");
        assert!(
            err.contains("material.nu") && !err.contains("panicked"),
            "{cmd}: {err}"
        );
    }
    let out = Command::new(env!("CARGO_BIN_EXE_cbdem"))
        .args(["run", "/nonexistent/scene.toml"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("/nonexistent/scene.toml") && !err.contains("panicked"),
        "{err}"
    );
    let ok = dir.join("ok.toml");
    std::fs::write(&ok, BASE).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_cbdem"))
        .args(["run"])
        .arg(&ok)
        .args(["--steps", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--steps"));
    std::fs::remove_dir_all(&dir).ok();
}

/// Issue 32: a viscosity the explicit damping cannot take (η·dt/m ≥ 2) passed `check` and
/// gave the lab E = NaN and a UCS of 2.6e299 MPa with exit code 0.
#[test]
fn damping_too_strong_for_the_time_step_is_refused_by_name() {
    let e = error_of(&with("loading", "eta", "1000.0"));
    assert_names(&e, "loading.eta", "η·dt/m below 2");
    // The paper's η (0.5023 N·s/m, η·dt/m = 0.0126) and a value just below the bound
    // (η·dt/m = 1.96: 1.96 · m/dt = 78.0 N·s/m) are accepted; just above it is not.
    let e = error_of(&with("loading", "eta", "80.0"));
    assert_names(&e, "loading.eta", "η·dt/m below 2");
    for eta in ["0.5023", "78.0"] {
        let text = with("loading", "eta", eta);
        Setup::new(Scene::parse(&text, "ok").unwrap(), false).unwrap();
    }
}

/// Issue 32: the lab takes the same refusal before any test runs (it reported NaN as a result).
#[test]
fn the_lab_refuses_the_unstable_damping_by_name() {
    let scene = Scene::parse(&with("loading", "eta", "1000.0"), "eta1000").unwrap();
    let msg = cbdem::studies::lab::run(&scene)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(msg.contains("loading.eta"), "{msg}");
}
