//! The readings added for the k-effect search (docs/model.md §9), on the CPU: each does what its
//! sentence says, and each bad combination is refused with the field named.

use cbdem::cpu;
use cbdem::model::setup::Setup;
use cbdem::model::state::{status, Model, State, StepCtx};
use cbdem::scene::Scene;

fn setup(extra: &str) -> Setup {
    let text =
        format!("[lattice]\nrows = 13\ncolumns = 48\n[loading]\ncompressive_steps = 10\n{extra}");
    Setup::new(Scene::parse(&text, "t").unwrap(), false).unwrap()
}

fn refused(extra: &str) -> String {
    let text =
        format!("[lattice]\nrows = 13\ncolumns = 48\n[loading]\ncompressive_steps = 10\n{extra}");
    match Scene::parse(&text, "t").and_then(|s| Setup::new(s, false)) {
        Ok(_) => panic!("accepted: {extra}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn ks_from_the_tested_nu_gives_that_nu_on_one_layer() {
    let s = setup("[readings]\nks = \"tested_nu\"");
    let (kn, ks) = (s.derived.kn, s.derived.ks);
    // Kn stays the 3-D conversion's 7.799e6 N/m; Ks = Kn·(1 − 3·0.19)/(1 + 0.19) = 2.818e6 N/m.
    assert!((kn - 7.799e6).abs() < 1e3, "Kn {kn}");
    assert!((ks - 2.818e6).abs() < 1e3, "Ks {ks}");
    let nu = (kn - ks) / (3.0 * kn + ks);
    assert!((nu - 0.19).abs() < 1e-12, "single-layer ν {nu}");
    assert!(
        refused("[interelement]\nKs = 1e6\n[readings]\nks = \"tested_nu\"")
            .contains("interelement.Ks")
    );
}

#[test]
fn wall_stiffness_as_a_multiple_of_kn() {
    let s = setup("[walls]\nkw_factor = 10");
    assert_eq!(s.derived.kw, 10.0 * s.derived.kn);
    assert!(refused("[walls]\nkw_factor = 10\nKw = 1e7").contains("walls.kw_factor"));
    // 1000 Kn puts dt far above the wall contact's critical step.
    assert!(refused("[walls]\nkw_factor = 1000").contains("stability limit"));
}

#[test]
fn seed_shapes_sit_at_the_centre_and_mirror_onto_themselves() {
    let diamond = setup("[seeds]\nshape = \"diamond\"");
    assert_eq!(
        diamond.scene.seeds.elements,
        vec![[6, 23], [6, 24], [5, 23], [7, 23]],
        "the paper's four central seeds"
    );
    for shape in ["diamond", "row3", "triangle3"] {
        let s = setup(&format!("[seeds]\nshape = \"{shape}\""));
        let seeds: Vec<usize> = (0..s.lattice.len()).filter(|&i| s.seeds[i]).collect();
        assert_eq!(
            seeds.len(),
            if shape == "diamond" { 4 } else { 3 },
            "{shape}"
        );
        for &i in &seeds {
            assert!(
                s.seeds[s.lattice.mirror(i)],
                "{shape}: seed {i} has no mirror seed"
            );
            let [x, y] = s.lattice.pos[i];
            assert!(
                (x - 0.024).abs() < 1.6e-3 && (y - s.lattice.height / 2.0).abs() < 1.8e-3,
                "{shape}: seed at {x}, {y}"
            );
        }
    }
    assert!(refused("[seeds]\nshape = \"row3\"\nelements = [[1, 1]]").contains("seeds.shape"));
}

#[test]
fn a_perturbation_is_reproducible_small_and_its_own() {
    let a = setup("[perturbation]\nseed = 7\namplitude = 1e-6");
    let b = setup("[perturbation]\nseed = 7\namplitude = 1e-6");
    let c = setup("[perturbation]\nseed = 8\namplitude = 1e-6");
    let st = |s: &Setup| s.initial_state(&s.model::<f64>());
    let (sa, sb, sc) = (st(&a), st(&b), st(&c));
    assert_eq!(sa, sb, "same seed, same state");
    assert_ne!(sa, sc, "another seed, another state");
    let max = sa
        .kin
        .iter()
        .flat_map(|k| k.u)
        .fold(0.0f64, |m, x| m.max(x.abs()));
    // Uniform in ±1e-9 m: over 1236 draws the largest is within a few per cent of the bound.
    assert!(max <= 1e-9 && max > 0.9e-9, "largest jitter {max}");
    assert!(setup("")
        .initial_state(&setup("").model::<f64>())
        .kin
        .iter()
        .all(|k| k.u == [0.0; 2]));
    assert!(
        refused("[perturbation]\nseed = 1\namplitude = 1e-5").contains("perturbation.amplitude")
    );
}

fn pair(extra: &str) -> (Setup, Model<f64>, State<f64>) {
    let text =
        format!("[lattice]\nrows = 1\ncolumns = 3\n[loading]\ncompressive_steps = 1\n{extra}");
    let setup = Setup::new(Scene::parse(&text, "row").unwrap(), false).unwrap();
    let model = setup.model::<f64>();
    let state = State::new(&model);
    (setup, model, state)
}

const CTX: StepCtx<f64> = StepCtx {
    wall_disp: [0.0; 4],
    wall_disp_next: [0.0; 4],
    check_cap: true,
};

#[test]
fn front_end_marks_the_end_ahead_of_the_band() {
    // A row of three, 0 – 1 – 2, with 0 compacted. Bond 1–2: element 1 has a compacted
    // neighbour besides its partner, element 2 none, so 2 is the front. Bond 0–1: neither end
    // has one besides its partner (the partner is not counted), so it is a tie.
    let (setup, model, mut st) = pair("[readings]\nshrink = \"front_end\"");
    st.flags[0].compactions = 1;
    let bond = |a: u32, b: u32| model.bond_ends.iter().position(|e| *e == [a, b]).unwrap();
    let (b01, b12) = (bond(0, 1), bond(1, 2));
    for b in [b01, b12] {
        let mut s = status::INTACT;
        cpu::front_end(b, &model, &setup.switches, &st.flags, &mut s);
        st.bond_status[b] = s;
    }
    assert_eq!(
        st.bond_status[b12] & (status::FRONT_I | status::FRONT_J),
        status::FRONT_J
    );
    assert_eq!(
        st.bond_status[b01] & (status::FRONT_I | status::FRONT_J),
        status::FRONT_I | status::FRONT_J,
        "0 and 1 have no compacted neighbour besides each other: a tie"
    );
    // An end with no compaction left is never the front.
    st.flags[0].compactions = setup.scene.cap.max_compactions;
    let mut s = status::INTACT;
    cpu::front_end(b01, &model, &setup.switches, &st.flags, &mut s);
    assert_eq!(s & (status::FRONT_I | status::FRONT_J), status::FRONT_J);
    // Only the marked end may shrink through the bond at its cap.
    st.bond[b12].fn_ = 1.5 * setup.derived.ff;
    st.bond_status[b12] = status::FRONT_J;
    let sw = setup.switches;
    let compacts = |st: &mut State<f64>, i: usize| {
        let (flags, contacts) = (&mut st.flags[i], &mut st.contacts[i]);
        let mut f = *flags;
        let r = cpu::yield_check(
            i,
            &model,
            &sw,
            &CTX,
            &st.bond,
            &st.bond_status,
            &st.kin[i],
            &mut f,
            contacts,
        );
        *flags = f;
        r
    };
    assert!(
        !compacts(&mut st, 1),
        "element 1 is behind the front of bond 1–2"
    );
    assert!(compacts(&mut st, 2), "element 2 is the front of bond 1–2");
    assert_eq!(st.flags[2].event, 1 + b12 as u32);
}

#[test]
fn only_intact_bonds_trigger_under_that_reading() {
    for (reading, expect) in [("any_contact", true), ("intact_bonds", false)] {
        let (setup, model, mut st) = pair(&format!("[readings]\ntrigger = \"{reading}\""));
        let b = 0;
        st.bond[b].fn_ = 1.5 * setup.derived.ff;
        st.bond_status[b] = status::BROKEN_TENSION;
        let i = model.bond_ends[b][0] as usize;
        let (flags, contacts) = (&mut st.flags[i], &mut st.contacts[i]);
        let r = cpu::yield_check(
            i,
            &model,
            &setup.switches,
            &CTX,
            &st.bond,
            &st.bond_status,
            &st.kin[i],
            flags,
            contacts,
        );
        assert_eq!(r, expect, "{reading}: a broken contact at the cap");
    }
}

#[test]
fn the_runner_up_contact_and_its_cap_ratio_are_recorded() {
    let (setup, model, mut st) = pair("[cap]\nk = inf");
    // Element 1 has bonds to 0 and to 2: the first at 1.2·Ff, the second at 0.9·Ff.
    let b01 = model.bond_ends.iter().position(|e| *e == [0, 1]).unwrap();
    let b12 = model.bond_ends.iter().position(|e| *e == [1, 2]).unwrap();
    let ff = setup.derived.ff;
    st.bond[b01].fn_ = 1.2 * ff;
    st.bond[b12].fn_ = 0.9 * ff;
    let (flags, contacts) = (&mut st.flags[1], &mut st.contacts[1]);
    assert!(cpu::yield_check(
        1,
        &model,
        &setup.switches,
        &CTX,
        &st.bond,
        &st.bond_status,
        &st.kin[1],
        flags,
        contacts
    ));
    assert_eq!(st.flags[1].event, 1 + b01 as u32);
    assert_eq!(st.flags[1].runner, 1 + b12 as u32);
    assert!(
        (st.contacts[1].runner_r - 0.81).abs() < 1e-12,
        "runner-up r {}",
        st.contacts[1].runner_r
    );
}

#[test]
fn seeds_are_pairs_and_unique_and_names_are_file_names() {
    assert!(refused("[seeds]\nelements = [[2, 2, 2]]").contains("seeds.elements[0]"));
    assert!(refused("[seeds]\nelements = [[1, 1], [1, 1]]").contains("seeds.elements[1]"));
    for name in ["../../x", "/abs", "a/b", ".hidden", ""] {
        assert!(
            refused(&format!("name = \"{name}\"")).contains("`name`"),
            "{name:?}"
        );
    }
}

#[test]
fn strips_of_one_k_are_that_k_everywhere() {
    let s = setup("[cap]\nk = 2\nk_strips = [0.5, 0.5]");
    assert_eq!(s.scene.cap.k, 0.5);
    assert!(s.scene.cap.k_strips.is_empty());
    assert_eq!(s.model::<f64>().params.inv_k, 2.0);
}

#[test]
fn stiff_walls_within_the_stability_limit_are_not_taken_for_a_run_away() {
    // Kw = 100·Kn puts dt at 0.63 of the stability limit; the first wall step then kicks the
    // touching elements before the walls' measured work has risen (the guard once stopped this
    // run at compressive step 1).
    let s = setup("[seeds]\nshape = \"diamond\"\n[walls]\nkw_factor = 100");
    let mut engine = cbdem::cpu::engine::CpuEngine::<f64>::new(&s, 1);
    let out = cbdem::run::folder::run(&s, &mut engine, 10).unwrap();
    assert_eq!(out.stopped, None);
    assert_eq!(out.rows.len(), 10);
    assert!(out
        .rows
        .iter()
        .all(|r| r.kinetic > 0.0 && r.kinetic.is_finite()));
}

#[test]
fn a_lattice_whose_size_overflows_is_refused_not_wrapped() {
    // 4294967295² overflows 64-bit arithmetic: the check must refuse it, not wrap past 5e7.
    let text =
        "[lattice]\nrows = 4294967295\ncolumns = 4294967295\n[loading]\ncompressive_steps = 1\n";
    let e = Scene::parse(text, "t").unwrap_err().to_string();
    assert!(e.contains("lattice.rows") && e.contains("5e7"), "{e}");
}
