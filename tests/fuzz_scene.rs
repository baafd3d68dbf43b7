//! Property test: random scene text never panics the parser or the set-up; it ends in a clear
//! error or a valid scene.

use proptest::prelude::*;

use cbdem::scene::Scene;
use cbdem::setup::Setup;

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
    ("output", &["every", "frames_every"]),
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

fn check(text: &str) {
    match Scene::parse(text, "fuzz") {
        Err(e) => assert!(!e.to_string().is_empty()),
        Ok(scene) => {
            if scene.lattice.rows * scene.lattice.columns <= 100_000 {
                match Setup::new(scene, false) {
                    Ok(setup) => {
                        assert!(setup.derived.dt_crit > 0.0 && setup.derived.dt_crit.is_finite())
                    }
                    Err(e) => assert!(!e.to_string().is_empty()),
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn random_scenes_end_in_an_error_or_a_valid_scene(text in scene_text()) {
        check(&text);
    }

    #[test]
    fn random_bytes_never_panic(text in "\\PC{0,200}") {
        check(&text);
    }

    #[test]
    fn a_valid_base_with_one_random_value_never_panics(section in 0..KEYS.len(), key in any::<prop::sample::Index>(), v in value()) {
        let keys = KEYS[section].1;
        let k = keys[key.index(keys.len())];
        let mut text = String::from("[lattice]\nrows = 5\ncolumns = 6\n[loading]\ncompressive_steps = 2\n");
        if KEYS[section].0 == "lattice" || KEYS[section].0 == "loading" {
            text = text.replace(&format!("[{}]\n", KEYS[section].0), &format!("[{}]\n{k} = {v}\n", KEYS[section].0));
        } else {
            text += &format!("[{}]\n{k} = {v}\n", KEYS[section].0);
        }
        check(&text);
    }
}
