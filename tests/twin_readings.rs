//! The readings under exploration that live in the CPU reference alone (issue "The k = 2
//! chevron"): each changes what its sentence says, and every other backend refuses it by name.

use cbdem::backend::{self, Backend, Precision};
use cbdem::base::observe::Silent;
use cbdem::cpu;
use cbdem::model::setup::Setup;
use cbdem::model::state::{status, Model, State, StepCtx};
use cbdem::scene::Scene;

fn small(extra: &str) -> Setup {
    let text = format!(
        "[lattice]\nrows = 13\ncolumns = 48\n[seeds]\nfactor = 0.1\n\
         elements = [[6, 23], [6, 24], [5, 23], [7, 23]]\n\
         [loading]\ncompressive_steps = 10\n{extra}"
    );
    Setup::new(Scene::parse(&text, "t").unwrap(), false).unwrap()
}

fn ctx(disp: [f64; 4]) -> StepCtx<f64> {
    StepCtx {
        wall_disp: disp,
        wall_disp_next: disp,
        check_cap: true,
    }
}

/// The twin's yield check of element i on the state as it stands, at a checking time step.
fn yield_check_at(s: &Setup, model: &Model<f64>, st: &mut State<f64>, i: usize) -> bool {
    let State {
        kin,
        contacts,
        flags,
        bond,
        bond_status,
    } = st;
    cpu::yield_check(
        i,
        model,
        &s.switches,
        &ctx([0.0; 4]),
        bond,
        bond_status,
        &kin[i],
        &mut flags[i],
        &mut contacts[i],
    )
}

#[test]
fn boundary_elements_touch_wall_elements_at_their_offsets_and_are_pushed_sideways() {
    let s = small("[readings]\nwall_stiffness = \"wall_elements\"");
    let model = s.model::<f64>();
    let st = State::new(&model);
    let d = s.lattice.d;
    let kw = s.derived.kw;
    // Bottom and top walls moved in by 0.1 µm.
    let c = ctx([0.0, 0.0, 1e-7, 1e-7]);
    let mut touching = 0;
    for col in 0..48 {
        let i = s.lattice.index(0, col);
        let f = cpu::wall_elements::forces(i, &model, &c, &st.kin[i], &st.flags[i]);
        // The offsets along the bottom row from its nearest wall element are 0.1·d or 0.3·d.
        let [d0, _, h0, _, _] = model.wall_elems[i][2];
        let off = (d0.abs() / d * 10.0).round() as i32;
        assert!(off == 1 || off == 3, "column {col}: offset {} d", d0 / d);
        // Analytic: the wall element's centre comes 0.1 µm closer along the wall's normal.
        let dist = (d0 * d0 + (h0 - 1e-7) * (h0 - 1e-7)).sqrt();
        let want = kw * (d - dist).max(0.0);
        assert!(
            (f[2][2] - want).abs() <= 1e-6 * want.max(1e-3),
            "column {col}: contact force {} against {want}",
            f[2][2]
        );
        if off == 1 {
            touching += 1;
            assert!(
                want > 0.0,
                "column {col} (offset 0.1 d) touches its wall element"
            );
            // Inward normal part and the sideways push away from the wall element.
            assert!((f[2][0] - want * (h0 - 1e-7) / dist).abs() < 1e-9 * want);
            assert!(
                f[2][1] * d0 > 0.0,
                "column {col}: pushed away from the wall element"
            );
        } else {
            assert_eq!(
                f[2], [0.0; 3],
                "column {col} (offset 0.3 d) starts 39 µm away"
            );
        }
        // Mirror symmetry: the same normal force, the opposite sideways push.
        let m = s.lattice.mirror(i);
        let g = cpu::wall_elements::forces(m, &model, &c, &st.kin[m], &st.flags[m]);
        assert!((g[2][0] - f[2][0]).abs() <= 1e-12 * f[2][0].abs().max(1.0));
        assert!((g[2][1] + f[2][1]).abs() <= 1e-12 * f[2][1].abs().max(1.0));
    }
    assert_eq!(touching, 24, "half of the bottom row touches, in pairs");
    // One time step: the wall forces reach the contacts (for σ and the cap) and the sideways
    // push reaches the accelerations.
    let mut st = st;
    cbdem::cpu::step::time_step(&model, &s.switches, &c, &mut st);
    let i = s.lattice.index(0, 1);
    assert!(st.contacts[i].wall[2] > 0.0);
    let [d0, ..] = model.wall_elems[i][2];
    assert!(
        st.kin[i].a[0] * d0 > 0.0,
        "the push along the wall moves the element"
    );
    let j = s.lattice.index(0, 3);
    assert_eq!(st.contacts[j].wall[2], 0.0);
    // The plane walls push every bottom element alike and never sideways.
    let p = small("");
    let pm = p.model::<f64>();
    let mut ps = State::new(&pm);
    cbdem::cpu::step::time_step(&pm, &p.switches, &c, &mut ps);
    assert!(ps.contacts[i].wall[2] > 0.0 && ps.contacts[j].wall[2] == ps.contacts[i].wall[2]);
}

#[test]
fn under_the_weaker_end_rule_a_seeds_neighbours_yield_at_its_ff() {
    for (reading, neighbour_yields) in [("own_element", false), ("weaker_end", true)] {
        let s = small(&format!("[readings]\ncap_strength = \"{reading}\""));
        let model = s.model::<f64>();
        let mut st = State::new(&model);
        let seed = s.lattice.index(6, 23);
        assert!(s.seeds[seed]);
        // A bond of the seed to a regular element, at 0.2·Ff: above the seed's 0.1·Ff.
        let b = model
            .bond_ends
            .iter()
            .position(|e| e[0] as usize == seed && !s.seeds[e[1] as usize])
            .unwrap();
        let other = model.bond_ends[b][1] as usize;
        st.bond[b].fn_ = 0.2 * s.derived.ff;
        let check = |st: &mut State<f64>, i: usize| yield_check_at(&s, &model, st, i);
        assert!(check(&mut st, seed), "{reading}: the seed yields at 0.1·Ff");
        assert_eq!(
            check(&mut st, other),
            neighbour_yields,
            "{reading}: the seed's regular neighbour at 0.2·Ff"
        );
        if neighbour_yields {
            assert_eq!(st.flags[other].event, 1 + b as u32);
        }
        // Just below the seed's cap neither end yields, under either rule.
        st.bond[b].fn_ = 0.099 * s.derived.ff;
        assert!(!check(&mut st, seed) && !check(&mut st, other), "{reading}");
    }
}

#[test]
fn the_pre_slide_cap_sees_the_elastic_shear_force_of_a_shear_break_step() {
    for (reading, yields) in [("after_slide", false), ("before_slide", true)] {
        let s = small(&format!(
            "[cap]\nk = 2\n[readings]\ncap_shear_force = \"{reading}\""
        ));
        let model = s.model::<f64>();
        let mut st = State::new(&model);
        let p = &s.derived;
        // A horizontal bond between two regular elements of row 2: element j pushed in by
        // 0.9·Ff/Kn and sheared by 30 N/Ks, past the intact Coulomb limit Fs0 + μp·Fn (22.6 N).
        let (i, j) = (s.lattice.index(2, 10), s.lattice.index(2, 11));
        let b = model
            .bond_ends
            .iter()
            .position(|e| *e == [i as u32, j as u32])
            .unwrap();
        st.kin[j].u = [-0.9 * p.ff / p.kn, 30.0 / p.ks];
        let mut f = st.bond[b];
        let mut stat = st.bond_status[b];
        cpu::bond_forces(b, &model, &s.switches, &st.kin, &st.flags, stat, &mut f);
        assert!(cpu::break_check(&model, &s.switches, &mut f, &mut stat));
        assert_eq!(stat & status::STATE_MASK, status::BROKEN_SHEAR);
        // The slide holds |Fs| at μp·Fn (9.4 N); the elastic 30 N is kept only by this reading.
        assert!((f.fs.abs() - p.mu_p * f.fn_).abs() < 1e-9);
        // Ks·ut, 30.08 N (the tangent turns a little with the overlap).
        let elastic = if yields { p.ks * f.ut } else { 0.0 };
        assert!(
            (f.fs_elastic - elastic).abs() < 1e-9,
            "{reading}: {}",
            f.fs_elastic
        );
        assert!(!yields || f.fs_elastic.abs() > 29.0);
        st.bond[b] = f;
        st.bond_status[b] = stat;
        // At k = 2: (0.9 Ff)² + (9.4/2)² is inside the cap, (0.9 Ff)² + (30/2)² outside.
        let r = yield_check_at(&s, &model, &mut st, i);
        let contacts = &st.contacts;
        assert_eq!(r, yields, "{reading}");
        if yields {
            assert!(
                (contacts[i].ev_fs - p.ks * f.ut.abs()).abs() < 1e-9,
                "the event records the |Fs| the cap saw"
            );
        }
    }
}

#[test]
fn the_fast_path_and_the_gpu_refuse_a_reading_of_the_reference_alone_by_name() {
    for (key, value) in [
        ("wall_stiffness", "wall_elements"),
        ("cap_strength", "weaker_end"),
        ("cap_shear_force", "before_slide"),
    ] {
        let s = small(&format!("[readings]\n{key} = \"{value}\""));
        for b in [
            Backend::Cpu {
                precision: Precision::F64,
                threads: 1,
            },
            Backend::Gpu {
                adapter: None,
                path: None,
            },
            Backend::Auto {
                precision: Precision::F32,
                threads: 1,
                adapter: None,
                path: None,
            },
        ] {
            let e = backend::engine(&s, &b, &Silent)
                .err()
                .expect("refused")
                .to_string();
            assert!(
                e.contains(&format!("readings.{key} = \"{value}\""))
                    && e.contains("--backend cpu-reference"),
                "{b:?}: {e}"
            );
        }
        let reference = Backend::CpuReference {
            precision: Precision::F64,
            threads: 1,
        };
        assert!(backend::engine(&s, &reference, &Silent).is_ok(), "{key}");
        let quasi = small(&format!(
            "[readings]\n{key} = \"{value}\"\ncap_check = \"quasi_static\""
        ));
        let e = backend::engine(&quasi, &reference, &Silent)
            .err()
            .expect("refused")
            .to_string();
        assert!(e.contains("quasi-static"), "{e}");
    }
}
