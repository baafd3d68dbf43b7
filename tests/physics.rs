//! Analytical cases: the kernels against closed-form answers (docs/model.md §3–§5).

use cbdem::cpu;
use cbdem::cpu::step::time_step;
use cbdem::model::setup::Setup;
use cbdem::model::state::{status, Model, State, StepCtx};
use cbdem::scene::Scene;

/// Two elements side by side, walls moved far away, no damping unless given.
fn pair(extra: &str) -> (Setup, Model<f64>, State<f64>) {
    let text = format!(
        "[lattice]\nrows = 1\ncolumns = 2\n[loading]\ncompressive_steps = 1\neta = 0.0\n{extra}"
    );
    let setup = Setup::new(Scene::parse(&text, "pair").unwrap(), false).unwrap();
    let mut model = setup.model::<f64>();
    for g in &mut model.elem_gap {
        *g = [1.0; 4];
    }
    let state = State::new(&model);
    (setup, model, state)
}

fn ctx() -> StepCtx<f64> {
    StepCtx {
        wall_disp: [0.0; 4],
        wall_disp_next: [0.0; 4],
        check_cap: true,
    }
}

/// Times at which the relative x displacement crosses zero upwards (linear interpolation).
fn upward_crossings(
    model: &Model<f64>,
    sw: &cbdem::model::switches::Switches,
    st: &mut State<f64>,
    steps: usize,
) -> Vec<f64> {
    let dt = model.params.dt;
    let rel = |st: &State<f64>| st.kin[1].u[0] - st.kin[0].u[0];
    let mut out = Vec::new();
    let mut prev = rel(st);
    for n in 1..=steps {
        time_step(model, sw, &ctx(), st);
        let x = rel(st);
        if prev < 0.0 && x >= 0.0 {
            out.push(dt * (n as f64 - 1.0 + prev / (prev - x)));
        }
        prev = x;
    }
    out
}

#[test]
fn two_element_spring_oscillates_at_sqrt_2kn_over_m() {
    let (setup, model, mut st) = pair("");
    // Stretch the bond by 1e-7 m (below Xb = 4.1e-7 m), both ends at rest.
    st.kin[1].u[0] = 1e-7;
    let crossings = upward_crossings(&model, &setup.switches, &mut st, 2000);
    assert!(crossings.len() > 20, "only {} periods", crossings.len());
    let periods = (crossings.len() - 1) as f64;
    let measured =
        periods / (crossings.last().unwrap() - crossings[0]) * 2.0 * std::f64::consts::PI;
    let expected = (2.0 * setup.derived.kn / mass_from_scene(&setup)).sqrt();
    let err = (measured - expected).abs() / expected;
    println!("ω measured {measured:.6e}, analytical {expected:.6e}, relative error {err:.2e}");
    assert!(err < 1e-3, "relative frequency error {err}");
    // Sharper: velocity Verlet's own dispersion, ω_num = (2/dt)·asin(ω·dt/2).
    let dt = setup.scene.loading.dt;
    let discrete = 2.0 / dt * (expected * dt / 2.0).asin();
    assert!(
        ((measured - discrete) / discrete).abs() < 2e-5,
        "against the discrete ω {discrete:.6e}"
    );
    assert_eq!(st.bond_status[0], status::INTACT);
}

#[test]
fn viscous_damping_decays_at_eta_over_2m() {
    let (setup, model, mut st) = pair("");
    let mut model = model;
    let eta = 0.05;
    model.params.eta = eta;
    st.kin[1].u[0] = 1e-7;
    let dt = model.params.dt;
    // Peaks of the relative displacement.
    let mut peaks = Vec::new();
    let rel = |st: &State<f64>| st.kin[1].u[0] - st.kin[0].u[0];
    let (mut a, mut b) = (rel(&st), rel(&st));
    for n in 1..=1500 {
        time_step(&model, &setup.switches, &ctx(), &mut st);
        let c = rel(&st);
        if b > a && b >= c && n > 1 {
            peaks.push(((n - 1) as f64 * dt, b));
        }
        (a, b) = (b, c);
    }
    assert!(peaks.len() > 10);
    let (t0, x0) = peaks[1];
    let (t1, x1) = *peaks.last().unwrap();
    let measured = (x0 / x1).ln() / (t1 - t0);
    // Relative coordinate: (m/2)·ẍ = −Kn·x − (η/2)·ẋ, so the envelope decays as exp(−η/(2m)·t).
    let expected = eta / (2.0 * mass_from_scene(&setup));
    let err = (measured - expected).abs() / expected;
    println!(
        "decay rate measured {measured:.5e} /s, analytical {expected:.5e} /s, error {err:.2e}"
    );
    assert!(err < 1e-2, "relative decay-rate error {err}");
}

/// One bond step with the second element displaced by `du` relative to the first.
fn bond_after(extra: &str, du: [f64; 2]) -> (Setup, State<f64>) {
    let (setup, model, mut st) = pair(extra);
    st.kin[1].u = du;
    time_step(&model, &setup.switches, &ctx(), &mut st);
    (setup, st)
}

#[test]
fn tension_breaks_exactly_past_xb() {
    let (setup, _, _) = pair("");
    let xb = setup.derived.xb;
    let (_, st) = bond_after("", [xb * (1.0 - 1e-9), 0.0]);
    assert_eq!(st.bond_status[0] & status::STATE_MASK, status::INTACT);
    assert!((st.bond[0].fn_ + setup.derived.fb).abs() < 1e-6 * setup.derived.fb);
    let (_, st) = bond_after("", [xb * (1.0 + 1e-9), 0.0]);
    assert_eq!(
        st.bond_status[0] & status::STATE_MASK,
        status::BROKEN_TENSION
    );
    assert_eq!(
        st.bond[0].fn_, 0.0,
        "a bond broken in tension carries no force while apart"
    );
}

/// Shear displacement s (relative, along y) that puts a bond compressed by c
/// exactly on the Coulomb line Ks·Xs = Fs0 + μp·Kn·Xn, from the bond's own geometry.
fn shear_threshold(d: &cbdem::model::params::Derived, l0: f64, c: f64) -> f64 {
    let g = |s: f64| {
        let len = ((l0 - c).powi(2) + s * s).sqrt();
        let xn = l0 - len;
        let xs = s * l0 / len;
        let limit = d.fs0 + d.mu_p * d.kn * xn;
        d.ks * xs - limit
    };
    let (mut lo, mut hi) = (0.0, 1e-4);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) > 0.0 {
            hi = mid
        } else {
            lo = mid
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn shear_breaks_exactly_past_the_coulomb_line() {
    let (setup, _, _) = pair("");
    let d = setup.derived.clone();
    let l0 = 1e-3;
    for c in [0.0, 5e-7, 2e-6] {
        let s = shear_threshold(&d, l0, c);
        let (_, st) = bond_after("", [-c, s * (1.0 - 1e-6)]);
        assert_eq!(
            st.bond_status[0] & status::STATE_MASK,
            status::INTACT,
            "c = {c}"
        );
        let (_, st) = bond_after("", [-c, s * (1.0 + 1e-6)]);
        assert_eq!(
            st.bond_status[0] & status::STATE_MASK,
            status::BROKEN_SHEAR,
            "c = {c}"
        );
        // The broken contact slides: |Fs| is held at μp·Fn.
        let b = st.bond[0];
        assert!(
            (b.fs.abs() - d.mu_p * b.fn_.max(0.0)).abs() < 1e-9,
            "c = {c}: {b:?}"
        );
    }
}

#[test]
fn shear_limit_in_tension_follows_the_reading() {
    let (setup, _, _) = pair("");
    let d = setup.derived.clone();
    // Stretched by half of Xb: Fn = −Fb/2. Paper: limit Fs0 − μp·Fb/2; MatDEM: Fs0.
    let stretch = 0.5 * d.xb;
    let paper = d.fs0 + d.mu_p * (-0.5 * d.fb);
    let between = 0.5 * (paper + d.fs0) / d.ks; // a shear displacement between the two limits
    let (_, st) = bond_after("", [stretch, between]);
    assert_eq!(st.bond_status[0] & status::STATE_MASK, status::BROKEN_SHEAR);
    let (_, st) = bond_after(
        "[readings]\ntension_shear_limit = \"matdem\"\n",
        [stretch, between],
    );
    assert_eq!(st.bond_status[0] & status::STATE_MASK, status::INTACT);
}

/// Puts a force state on bond 0 and runs the element's yield check.
fn cap_reached(k: f64, fn_: f64, fs: f64) -> bool {
    let extra = format!(
        "[cap]\nk = {}\n",
        if k.is_finite() {
            format!("{k}")
        } else {
            "inf".into()
        }
    );
    let (setup, model, mut st) = pair(&extra);
    st.bond[0].fn_ = fn_;
    st.bond[0].fs = fs;
    let (flags, contacts) = (&mut st.flags[0], &mut st.contacts[0]);
    cpu::yield_check(
        0,
        &model,
        &setup.switches,
        &ctx(),
        &st.bond,
        &st.bond_status,
        &st.kin[0],
        flags,
        contacts,
    )
}

#[test]
fn cap_triggers_on_the_ellipse_for_several_k() {
    let (setup, _, _) = pair("");
    let ff = setup.derived.ff;
    for k in [0.5, 1.0, 2.0] {
        for theta in [0.0f64, 0.3, 0.7, 1.2, 1.5] {
            let (fn_, fs) = (ff * theta.cos(), k * ff * theta.sin());
            assert!(
                cap_reached(k, fn_ * (1.0 + 1e-9), fs * (1.0 + 1e-9)),
                "k={k} θ={theta}"
            );
            assert!(
                !cap_reached(k, fn_ * (1.0 - 1e-9), fs * (1.0 - 1e-9)),
                "k={k} θ={theta}"
            );
            assert!(
                cap_reached(k, fn_ * (1.0 + 1e-9), -fs * (1.0 + 1e-9)),
                "sign of Fs, k={k}"
            );
        }
        // Tension never reaches the cap.
        assert!(!cap_reached(k, -2.0 * ff, 0.0));
    }
    // k = ∞: Fn alone.
    for fs in [0.0, ff, 100.0 * ff] {
        assert!(cap_reached(f64::INFINITY, ff * (1.0 + 1e-9), fs));
        assert!(!cap_reached(f64::INFINITY, ff * (1.0 - 1e-9), fs));
    }
}

#[test]
fn compaction_shrinks_by_eps_r0_at_most_max_times_once_per_step() {
    // Overlap the pair far past the cap so that both elements are at it every step.
    let (setup, model, mut st) = pair("[cap]\nmax_compactions = 3\n");
    let ff = setup.derived.ff;
    let overlap = 10.0 * ff / setup.derived.kn;
    st.kin[1].u[0] = -overlap;
    let xn0 = {
        let mut probe = st.clone();
        time_step(&model, &setup.switches, &ctx(), &mut probe);
        probe.bond[0].xn
    };
    let mut history = Vec::new();
    for _ in 0..6 {
        // Hold the elements still so that only the radii change the overlap.
        for k in &mut st.kin {
            *k = cbdem::model::state::Kin {
                u: k.u,
                ..Default::default()
            };
        }
        st.kin[1].u = [-overlap, 0.0];
        st.kin[0].u = [0.0, 0.0];
        time_step(&model, &setup.switches, &ctx(), &mut st);
        history.push((
            st.flags[0].compactions,
            st.flags[1].compactions,
            st.bond[0].xn,
        ));
    }
    let counts: Vec<u32> = history.iter().map(|h| h.0).collect();
    assert_eq!(
        counts,
        vec![1, 2, 3, 3, 3, 3],
        "one compaction per step, at most max_compactions"
    );
    assert_eq!(history.iter().map(|h| h.1).collect::<Vec<_>>(), counts);
    // The overlap seen in step n reflects the compactions of the steps before it.
    let shrink = setup.derived.shrink;
    assert!((shrink - 0.005 * 0.5e-3).abs() < 1e-18);
    for (n, h) in history.iter().enumerate() {
        let before = if n == 0 { 0 } else { history[n - 1].0 };
        let expected = xn0 - 2.0 * before as f64 * shrink;
        assert!(
            (h.2 - expected).abs() < 1e-15,
            "step {n}: xn {} expected {expected}",
            h.2
        );
    }
    // Mass does not change with compaction: the parameter is per model (the kernels' one is
    // still the formula's from the scene's ρ and d), and the oscillation after compaction keeps
    // the frequency √(2Kn/m).
    let m = mass_from_scene(&setup);
    println!(
        "mass: model {:.6e} kg, ρ·√2·d³/2 {m:.6e} kg",
        model.params.mass
    );
    assert!(
        (model.params.mass - m).abs() <= 1e-12 * m,
        "model mass {} against ρ·√2·d³/2 = {m}",
        model.params.mass
    );
}

/// m = ρ·√2·d³/2 (docs/model.md: the volume share of a sphere in a close packing), from the
/// scene's ρ and d, independently of the set-up's own computation.
fn mass_from_scene(setup: &Setup) -> f64 {
    let (rho, d) = (setup.scene.material.rho, setup.scene.material.d);
    rho * 2f64.sqrt() * d.powi(3) / 2.0
}

#[test]
fn the_element_mass_is_rho_sqrt2_d3_over_2() {
    let (setup, model, _) = pair("");
    let m = mass_from_scene(&setup);
    println!(
        "ρ {} kg/m³, d {} m: m {m:.4e} kg; derived {:.4e} (relative difference {:.1e}), model {:.4e}",
        setup.scene.material.rho,
        setup.scene.material.d,
        setup.derived.mass,
        (setup.derived.mass - m).abs() / m,
        model.params.mass
    );
    // Both are the same product of f64 values, up to the order of the factors (measured: 0).
    // The reference rock (ρ = 2250 kg/m³, d = 1 mm): 1.591e-6 kg.
    assert!((m - 1.591e-6).abs() < 0.0005e-6, "reference mass {m:e}");
    for mass in [setup.derived.mass, model.params.mass] {
        assert!((mass - m).abs() <= 1e-12 * m, "mass {mass:e} against {m:e}");
    }
    // And for another ρ and d: the set-up follows both.
    let (other, _, _) = pair("[material]\nrho = 2650\nd = 2e-3\n");
    let m2 = 2650.0 * 2f64.sqrt() * 8e-9 / 2.0;
    assert!(
        (other.derived.mass - m2).abs() <= 1e-12 * m2,
        "mass {:e} against {m2:e}",
        other.derived.mass
    );
}

#[test]
fn compacted_pair_keeps_its_frequency() {
    // After two compactions the pair oscillates about a new rest length at the same ω: mass is unchanged.
    let (setup, model, mut st) = pair("[cap]\nenabled = true\n");
    st.flags[0].compactions = 2;
    st.flags[1].compactions = 2;
    let rest = -4.0 * setup.derived.shrink; // both radii smaller: rest at u1 = −4 ε R0
    st.kin[1].u[0] = rest + 1e-7;
    let dt = model.params.dt;
    let rel = |st: &State<f64>| st.kin[1].u[0] - st.kin[0].u[0] - rest;
    let mut crossings = Vec::new();
    let mut prev = rel(&st);
    for n in 1..=2000 {
        time_step(&model, &setup.switches, &ctx(), &mut st);
        let x = rel(&st);
        if prev < 0.0 && x >= 0.0 {
            crossings.push(dt * (n as f64 - 1.0 + prev / (prev - x)));
        }
        prev = x;
    }
    let measured = (crossings.len() - 1) as f64 / (crossings.last().unwrap() - crossings[0])
        * 2.0
        * std::f64::consts::PI;
    let expected = (2.0 * setup.derived.kn / mass_from_scene(&setup)).sqrt();
    assert!(((measured - expected) / expected).abs() < 1e-3);
}

#[test]
fn a_seed_compacts_before_a_regular_element_under_the_same_load() {
    // A 7×10 lattice loaded 200× faster than the reference, one seed in the middle.
    let text = "[lattice]\nrows = 7\ncolumns = 10\n[seeds]\nelements = [[3, 4]]\n\
                [walls]\nstep_y = 4.08e-7\nstep_x = 1.226e-7\n[loading]\ncompressive_steps = 400\n";
    let setup = Setup::new(Scene::parse(text, "seeded").unwrap(), false).unwrap();
    let mut engine = cbdem::cpu::engine::CpuEngine::<f64>::new(&setup, 1);
    let out = cbdem::run::folder::run(&setup, &mut engine, 400).unwrap();
    let compactions: Vec<_> = out
        .events
        .iter()
        .filter(|e| e.kind == cbdem::engine::EventKind::Compaction)
        .collect();
    assert!(
        compactions.len() > 2,
        "the load must compact more than the seed"
    );
    let seed = setup.lattice.index(3, 4);
    assert_eq!(
        compactions[0].index, seed,
        "first compaction {:?}",
        compactions[0]
    );
    let first_regular = compactions.iter().find(|e| e.index != seed).unwrap();
    assert!(first_regular.step > compactions[0].step);
    assert!(first_regular.sigma_yy > compactions[0].sigma_yy);
}
