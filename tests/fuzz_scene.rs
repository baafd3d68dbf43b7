//! Property test: random scene text never panics the parser or the set-up; it ends in a clear
//! error or a valid scene.

use proptest::prelude::*;

use cbdem::base::error::Error;
use cbdem::model::setup::Setup;
use cbdem::scene::Scene;

const KEYS: &[(&str, &[&str])] = &[
    (
        "material",
        &[
            "E",
            "nu",
            "Tu",
            "Cu",
            "mu_i",
            "rho",
            "d",
            "conversion",
            "bogus",
        ],
    ),
    (
        "interelement",
        &[
            "Kn",
            "Ks",
            "Fb",
            "Fs0",
            "mu_p",
            "Ff",
            "fb_factor",
            "shear",
            "breakable",
        ],
    ),
    (
        "cap",
        &[
            "enabled",
            "c",
            "k",
            "k_strips",
            "epsilon",
            "max_compactions",
        ],
    ),
    ("lattice", &["rows", "columns"]),
    ("seeds", &["factor", "elements"]),
    ("walls", &["Kw", "step_y", "step_x", "moving", "sides"]),
    (
        "loading",
        &["compressive_steps", "substeps", "dt", "eta", "gravity"],
    ),
    (
        "readings",
        &[
            "shrink",
            "cap_on_walls",
            "tension_shear_limit",
            "cap_check",
            "repeat_compaction",
            "wall_stiffness",
        ],
    ),
    ("output", &["every", "frames_every", "vtk", "vtk_compress"]),
];

fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|x| if x.is_finite() {
            format!("{x:e}")
        } else {
            "nan".into()
        }),
        prop_oneof![
            Just("inf"),
            Just("-inf"),
            Just("nan"),
            Just("0.0"),
            Just("-0.0"),
            Just("1e308"),
            Just("4e-8"),
            Just("0.16"),
            Just("0.2")
        ]
        .prop_map(str::to_string),
        (-5i64..200).prop_map(|x| x.to_string()),
        any::<i64>().prop_map(|x| x.to_string()),
        any::<bool>().prop_map(|b| b.to_string()),
        "[a-z_\"]{0,12}".prop_map(|s| format!("\"{s}\"")),
        prop_oneof![
            Just("\"2d\""),
            Just("\"3d\""),
            Just("\"more_loaded_end\""),
            Just("\"boundary_layer\""),
            Just("\"top\"")
        ]
        .prop_map(str::to_string),
        prop::collection::vec(-3i64..60, 0..4).prop_map(|v| format!("{v:?}")),
        prop::collection::vec((-2i64..30, -2i64..60), 0..4).prop_map(|v| format!(
            "[{}]",
            v.iter()
                .map(|(a, b)| format!("[{a}, {b}]"))
                .collect::<Vec<_>>()
                .join(", ")
        )),
        Just("[\"left\", \"up\"]".to_string()),
    ]
}

fn scene_text() -> impl Strategy<Value = String> {
    let entry = (0..KEYS.len(), any::<prop::sample::Index>(), value());
    prop::collection::vec(entry, 0..14).prop_map(|entries| {
        let mut by_section: Vec<Vec<String>> = vec![Vec::new(); KEYS.len()];
        for (s, k, v) in entries {
            let keys = KEYS[s].1;
            by_section[s].push(format!("{} = {v}", keys[k.index(keys.len())]));
        }
        let mut text = String::new();
        for (s, lines) in by_section.iter().enumerate() {
            if !lines.is_empty() {
                text += &format!("[{}]\n", KEYS[s].0);
                // A repeated key is itself malformed TOML, which must be refused cleanly too.
                for l in lines {
                    text += l;
                    text += "\n";
                }
            }
        }
        text
    })
}

/// Where a message points a reader: the field (`section.key`, maybe with an index) of an
/// out-of-range or missing value, `loading.dt` for an unstable one, or the parser's line and
/// column (with the line itself) for malformed TOML, an unknown key or a value of the wrong type.
fn pointer(e: &Error) -> Option<String> {
    let msg = e.to_string();
    match e {
        Error::Invalid { field, .. } | Error::Missing { field, .. } => {
            (msg.contains(&format!("`{field}`")) && !field.is_empty()).then(|| field.clone())
        }
        Error::Unstable { .. } => msg.contains("loading.dt").then(|| "loading.dt".to_string()),
        // Too large for the memory available: it names the lattice and the run length.
        Error::Memory { .. } => (msg.contains("`lattice.rows`")
            && msg.contains("`loading.compressive_steps`"))
        .then(|| "lattice.rows / loading.compressive_steps".to_string()),
        Error::Toml { message, .. } => {
            let at = message.find("line ")?;
            let line: String = message[at + 5..]
                .chars()
                .take_while(char::is_ascii_digit)
                .collect();
            (!line.is_empty()).then(|| format!("line {line}"))
        }
        _ => None,
    }
}

/// Whether `e` names the field `section.key` that was given the random value. A value out of
/// range names the field itself; malformed TOML, an unknown key or a wrong type is the
/// parser's message, which quotes the line (`key = value`) or names the key in backticks.
fn names_the_field(e: &Error, section: &str, key: &str) -> bool {
    match e {
        Error::Invalid { field, .. } | Error::Missing { field, .. } => {
            let full = format!("{section}.{key}");
            field == &full || field.starts_with(&format!("{full}["))
        }
        Error::Toml { message, .. } => {
            message.contains(&format!("`{key}`")) || message.contains(&format!("{key} ="))
        }
        Error::Memory { .. } => {
            let full = format!("{section}.{key}");
            matches!(
                full.as_str(),
                "lattice.rows" | "lattice.columns" | "loading.compressive_steps"
            ) && e.to_string().contains(&format!("`{full}`"))
        }
        _ => false,
    }
}

/// Whether `v` is a TOML value at all: an unclosed string such as `"""` makes the rest of
/// the file malformed, and the parser then points at the line where it gave up, not the key.
fn is_toml_value(v: &str) -> bool {
    format!("x = {v}\n").parse::<toml::Table>().is_ok()
}

/// Errors about what the set-up derives from the fields rather than about one field: the
/// stability limit (it names `loading.dt`, the field to lower, and the element that bounds
/// it), and rock properties that give a non-positive interelement parameter (it names the
/// `material` table and the parameter, e.g. `mu_p = -3.5e-1` from `mu_i = 0.16`).
fn derived_from(e: &Error, section: &str) -> bool {
    match e {
        Error::Unstable { .. } => true,
        Error::Invalid { field, value, .. } => {
            section == "material" && field == "material" && value.contains(" = ")
        }
        _ => false,
    }
}

/// Parses and sets up `text`: an error must point somewhere (and, where one field was given
/// a random TOML value, name that field or be about what is derived from it), a scene must set up
/// with a finite positive dt_crit.
fn check(text: &str, fuzzed: Option<(&str, &str, &str)>) {
    let named = |e: &Error| {
        let at = pointer(e);
        assert!(
            at.is_some(),
            "the error names no field: {e}\n--- scene:\n{text}"
        );
        if let Some((section, key, v)) = fuzzed.filter(|f| is_toml_value(f.2)) {
            assert!(
                names_the_field(e, section, key) || derived_from(e, section),
                "the error does not name {section}.{key} (= {v}): {e}\n--- scene:\n{text}"
            );
        }
    };
    match Scene::parse(text, "fuzz") {
        Err(e) => named(&e),
        Ok(scene) => {
            if scene.lattice.rows * scene.lattice.columns <= 100_000 {
                match Setup::new(scene, false) {
                    Ok(setup) => {
                        assert!(setup.derived.dt_crit > 0.0 && setup.derived.dt_crit.is_finite())
                    }
                    Err(e) => named(&e),
                }
            } else {
                // The large-lattice path without allocating gigabytes per case: the memory
                // estimate that guards it must be finite and monotone in the lattice, and a
                // scene it says will not fit must be refused before any allocation, naming
                // the lattice fields.
                let est = cbdem::model::setup::MemoryEstimate::of(&scene);
                let (n, b) = cbdem::model::setup::MemoryEstimate::counts(
                    scene.lattice.rows as u64,
                    scene.lattice.columns as u64,
                );
                assert_eq!((est.elements, est.bonds), (n, b));
                assert!(est.total() >= est.elements * 100, "{est:?}");
                if let Err(e) = est.check(Some(est.total() - 1)) {
                    let t = e.to_string();
                    assert!(
                        t.contains("lattice.rows") || t.contains("loading.compressive_steps"),
                        "{t}"
                    );
                } else {
                    panic!("a scene one byte short of its estimate was accepted: {est:?}");
                }
            }
        }
    }
}

/// The valid base scene with `section.key = v`.
fn one_value(section: usize, k: &str, v: &str) -> String {
    let mut text =
        String::from("[lattice]\nrows = 5\ncolumns = 6\n[loading]\ncompressive_steps = 2\n");
    if KEYS[section].0 == "lattice" || KEYS[section].0 == "loading" {
        text = text.replace(
            &format!("[{}]\n", KEYS[section].0),
            &format!("[{}]\n{k} = {v}\n", KEYS[section].0),
        );
    } else {
        text += &format!("[{}]\n{k} = {v}\n", KEYS[section].0);
    }
    text
}

#[test]
fn every_key_with_a_bad_value_is_named_in_the_error() {
    let values = [
        "inf",
        "-inf",
        "nan",
        "0.0",
        "-0.0",
        "1e308",
        "1e-300",
        "-1e10",
        "4e-8",
        "0.16",
        "0.2",
        "-1",
        "0",
        "1",
        "3",
        "199",
        "9223372036854775807",
        "-9223372036854775808",
        "true",
        "\"\"",
        "\"x\"",
        "\"2d\"",
        "\"top\"",
        "\"a\"b\"",
        "[]",
        "[1, 2]",
        "[[1, 2]]",
        "[[-1, 5]]",
        "[\"left\", \"up\"]",
    ];
    let (mut errors, mut named, mut derived) = (0, 0, 0);
    let mut unnamed = Vec::new();
    for (s, (section, keys)) in KEYS.iter().enumerate() {
        for key in *keys {
            for v in values {
                let text = one_value(s, key, v);
                let e = match Scene::parse(&text, "fuzz") {
                    Err(e) => e,
                    Ok(scene) => match Setup::new(scene, false) {
                        Err(e) => e,
                        Ok(_) => continue,
                    },
                };
                errors += 1;
                assert!(pointer(&e).is_some(), "{section}.{key} = {v}: {e}");
                if names_the_field(&e, section, key) {
                    named += 1;
                } else if derived_from(&e, section) {
                    derived += 1;
                } else {
                    unnamed.push(format!("{section}.{key} = {v}: {e}"));
                }
            }
        }
    }
    println!(
        "{errors} errors: {named} name the field given the bad value, {derived} what the set-up derives from it"
    );
    for u in &unnamed {
        println!("UNNAMED {u}");
    }
    assert!(
        unnamed.is_empty(),
        "{} errors do not name their field",
        unnamed.len()
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn random_scenes_end_in_an_error_or_a_valid_scene(text in scene_text()) {
        check(&text, None);
    }

    #[test]
    fn random_bytes_never_panic(text in "\\PC{0,200}") {
        check(&text, None);
    }

    #[test]
    fn a_valid_base_with_one_random_value_never_panics(section in 0..KEYS.len(), key in any::<prop::sample::Index>(), v in value()) {
        let keys = KEYS[section].1;
        let k = keys[key.index(keys.len())];
        check(&one_value(section, k, &v), Some((KEYS[section].0, k, &v)));
    }
}

/// The large-lattice path the random scenes rarely reach (their lattices stay under 1e5
/// elements): lattices from 1e5 to the 5e7 maximum go through the memory estimate's checks.
#[test]
fn large_lattices_go_through_the_memory_estimate() {
    for (rows, columns) in [
        (317, 317),
        (1000, 1000),
        (2, 50_000),
        (7071, 7071),
        (5000, 10_000),
    ] {
        let text = format!(
            "[lattice]\nrows = {rows}\ncolumns = {columns}\n[loading]\ncompressive_steps = 10\n"
        );
        check(&text, None);
    }
}

fn flag() -> impl Strategy<Value = Vec<String>> {
    let word = prop_oneof![
        Just("--steps".to_string()),
        Just("--threads".to_string()),
        Just("--frames-every".to_string()),
        Just("--precision".to_string()),
        Just("--backend".to_string()),
        Just("--gpu-path".to_string()),
        Just("--color-by".to_string()),
        Just("--checkpoint-every".to_string()),
        Just("--adapter".to_string()),
        Just("--quiet".to_string()),
        Just("--force".to_string()),
        Just("--no-bonds".to_string()),
        Just("--allow-unstable".to_string()),
    ];
    let arg = prop_oneof![
        Just("0".to_string()),
        Just("1".to_string()),
        Just("3".to_string()),
        Just("-1".to_string()),
        Just("18446744073709551615".to_string()),
        Just("f64".to_string()),
        Just("f32".to_string()),
        Just("cpu".to_string()),
        Just("gpu".to_string()),
        Just("fused".to_string()),
        Just("stress".to_string()),
        Just("nope".to_string()),
        Just("".to_string()),
    ];
    prop::collection::vec((word, prop::option::of(arg)), 0..5).prop_map(|v| {
        v.into_iter()
            .flat_map(|(w, a)| std::iter::once(w).chain(a))
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]
    /// `cbdem run` on a tiny scene with random flags: an error or a run, never a panic.
    #[test]
    fn random_run_flags_never_panic(flags in flag()) {
        let dir = std::env::temp_dir().join(format!("cbdem-fuzz-flags-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let scene = dir.join("tiny.toml");
        std::fs::write(&scene, "[lattice]\nrows = 3\ncolumns = 4\n[loading]\ncompressive_steps = 3\n[output]\nframes_every = 0\n").unwrap();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_cbdem"))
            .arg("run")
            .arg(&scene)
            .arg("--out")
            .arg(dir.join("out"))
            .arg("--force")
            .args(&flags)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stderr);
        prop_assert!(!text.contains("panicked"), "{flags:?}: {text}");
        prop_assert_ne!(out.status.code(), Some(101), "{:?}: {}", flags, text);
    }
}
