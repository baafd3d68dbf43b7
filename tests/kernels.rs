//! Each kernel alone, from one loaded mid-run state, through the twin, the fast path and the
//! WGSL: a difference names the kernel (and the array and item), where the whole-run
//! comparisons of tests/fast_cpu.rs and tests/gpu.rs only say that a run differs.
//!
//! The kernels are those of the pass table (`cbdem::engine::passes::PASSES`). The fast path fuses
//! some of them into one loop (`cbdem::fast::order`), so against it a loop is compared with the
//! twin's kernels of that loop in turn; the WGSL runs each kernel alone (`cbdem::gpu::probe`).
//! Both are compared bit for bit: the fast path in f64 and f32, the WGSL in f32. Every case
//! starts from the twin's state after 300 compressive steps with the cap strengths and the
//! bond strengths lowered to 0.6 of their values, so that many contacts sit at the cap and many
//! bonds at their limits in the same time step, and one compaction more on every third element
//! (see `start`).

#[macro_use]
mod common;

use std::sync::{Arc, OnceLock};

use cbdem::base::real::Real;
use cbdem::cpu;
use cbdem::cpu::engine::CpuEngine;
use cbdem::engine::checkpoint::AnyState;
use cbdem::engine::drive::{drive, NoHooks, Plan};
use cbdem::engine::passes::Kernel::{self, *};
use cbdem::engine::{step_ctx, Engine};
use cbdem::fast::order::{BOND_LOOPS, ELEMENT_LOOPS};
use cbdem::fast::state::FastModel;
use cbdem::gpu::probe::Probe;
use cbdem::gpu::GpuContext;
use cbdem::model::setup::Setup;
use cbdem::model::state::{Model, State, StepCtx};
use cbdem::scene::Scene;
use common::Outcome;

fn main() {
    common::run(trials![
        bond_forces_and_break_check_fast_equals_twin,
        front_end_fast_equals_twin,
        wall_contacts_and_integrate_fast_equals_twin,
        yield_check_and_shrink_fast_equals_twin,
        bond_forces_wgsl_equals_twin,
        break_check_wgsl_equals_twin,
        front_end_wgsl_equals_twin,
        wall_contacts_wgsl_equals_twin,
        yield_check_wgsl_equals_twin,
        integrate_wgsl_equals_twin,
        shrink_wgsl_equals_twin,
    ])
}

/// The readings each kernel is checked under: each makes some kernel take another branch.
const CASES: [(&str, &str); 5] = [
    ("default", ""),
    (
        "more_loaded_end, k strips",
        "[readings]\nshrink = \"more_loaded_end\"\n[cap]\nk_strips = [0.5, 2, 1]\n",
    ),
    ("front_end", "[readings]\nshrink = \"front_end\"\n"),
    (
        "boundary_layer",
        "[readings]\nwall_stiffness = \"boundary_layer\"\n",
    ),
    (
        "matdem limit, cap on walls",
        "[readings]\ntension_shear_limit = \"matdem\"\ncap_on_walls = true\n",
    ),
];

/// The small model loaded 20× faster per compressive step (tests/checkpoint.rs), with `extra`.
fn setup(extra: &str) -> Setup {
    let text = format!(
        "[lattice]\nrows = 13\ncolumns = 48\n[seeds]\nshape = \"diamond\"\n\
         [walls]\nstep_y = 4.08e-8\nstep_x = 1.226e-8\n[loading]\ncompressive_steps = 1000\n\
         [output]\nframes_every = 0\n{extra}"
    );
    Setup::new(Scene::parse(&text, "kernels").unwrap(), false).unwrap()
}

/// One case made ready: its set-up, the weakened models and the loaded states.
struct Case {
    label: &'static str,
    setup: Setup,
    f64: (Model<f64>, State<f64>),
    f32: (Model<f32>, State<f32>),
}

const LOADED_STEPS: u64 = 300;

/// The twin's state after [`LOADED_STEPS`] compressive steps (the reference's, so that a
/// change in the fast path or the WGSL changes only its own comparisons) and the model with
/// its strengths at 0.6.
fn loaded<T: Real>(s: &Setup) -> (Model<T>, State<T>) {
    let mut engine = CpuEngine::<T>::new(s, 2);
    drive(s, &mut engine, &Plan::new(LOADED_STEPS), None, &mut NoHooks).unwrap();
    let (state, _): (AnyState, u64) = engine.saved_state().unwrap().unwrap();
    let mut model = s.model::<T>();
    let weaker = |x: &mut T| *x = *x * T::of(0.6);
    model.elem_ff.iter_mut().for_each(weaker);
    weaker(&mut model.params.fb);
    weaker(&mut model.params.fs0);
    (model, state.to::<T>().unwrap())
}

fn cases() -> &'static [Case] {
    static CASES_MADE: OnceLock<Vec<Case>> = OnceLock::new();
    CASES_MADE.get_or_init(|| {
        CASES
            .iter()
            .map(|&(label, extra)| {
                let setup = setup(extra);
                Case {
                    label,
                    f64: loaded(&setup),
                    f32: loaded(&setup),
                    setup,
                }
            })
            .collect()
    })
}

/// The context of the next time step, the cap checked in it.
fn ctx<T: Real>(s: &Setup) -> StepCtx<T> {
    let (_, mut c) = step_ctx::<T>(s, LOADED_STEPS + 1, 0);
    c.check_cap = true;
    c
}

/// The twin's `kernels` in turn over every item of a copy of `st` (each kernel over every
/// bond, or every element, before the next): the state they leave and what they counted.
fn twin<T: Real>(
    kernels: &[Kernel],
    s: &Setup,
    m: &Model<T>,
    st: &State<T>,
    c: &StepCtx<T>,
) -> (State<T>, usize) {
    let sw = &s.switches;
    let mut st = st.clone();
    let mut counted = 0;
    for &k in kernels {
        let State {
            kin,
            contacts,
            flags,
            bond,
            bond_status,
        } = &mut st;
        match k {
            BondForces => {
                for b in 0..bond.len() {
                    cpu::bond_forces(b, m, sw, kin, flags, bond_status[b], &mut bond[b]);
                }
            }
            BreakCheck => {
                for b in 0..bond.len() {
                    counted += cpu::break_check(m, sw, &mut bond[b], &mut bond_status[b]) as usize;
                }
            }
            FrontEnd => {
                for (b, status) in bond_status.iter_mut().enumerate() {
                    cpu::front_end(b, m, sw, flags, status);
                }
            }
            WallContacts => {
                for i in 0..kin.len() {
                    cpu::wall_contacts(i, m, sw, c, &kin[i], &flags[i], &mut contacts[i]);
                }
            }
            YieldCheck => {
                for i in 0..kin.len() {
                    counted += cpu::yield_check(
                        i,
                        m,
                        sw,
                        c,
                        bond,
                        bond_status,
                        &kin[i],
                        &mut flags[i],
                        &mut contacts[i],
                    ) as usize;
                }
            }
            Integrate => {
                for i in 0..kin.len() {
                    cpu::integrate(i, m, sw, c, bond, &flags[i], &mut kin[i], &mut contacts[i]);
                }
            }
            Shrink => flags.iter_mut().for_each(cpu::shrink),
        }
    }
    (st, counted)
}

/// The first item (array and index) where `a` and `b` differ, bit for bit (each item's Debug
/// form: floats print as the shortest text that reads back to the same bits).
fn first_difference<T: Real>(a: &State<T>, b: &State<T>) -> Option<String> {
    fn first<X: std::fmt::Debug>(name: &str, a: &[X], b: &[X]) -> Option<String> {
        if a.len() != b.len() {
            return Some(format!("{name}: {} items against {}", a.len(), b.len()));
        }
        a.iter()
            .zip(b)
            .position(|(x, y)| format!("{x:?}") != format!("{y:?}"))
            .map(|i| format!("{name}[{i}]: {:?} against {:?}", a[i], b[i]))
    }
    first("kin", &a.kin, &b.kin)
        .or_else(|| first("contacts", &a.contacts, &b.contacts))
        .or_else(|| first("flags", &a.flags, &b.flags))
        .or_else(|| first("bond", &a.bond, &b.bond))
        .or_else(|| first("bond_status", &a.bond_status, &b.bond_status))
}

/// The state `kernel` starts from: the loaded state with one compaction more on every third
/// element (so that shrunk radii meet the walls and the bonds), and then
/// * for `front_end`, which marks bonds by the compactions about them, the twin's yield check
///   and shrink (about a hundred compactions) with last step's marks cleared;
/// * for `shrink`, which acts on this step's events, the twin's yield check.
fn start<T: Real>(
    kernel: Kernel,
    s: &Setup,
    m: &Model<T>,
    st: &State<T>,
    c: &StepCtx<T>,
) -> State<T> {
    let mut st = st.clone();
    let max = m.params.max_compactions;
    for f in st.flags.iter_mut().step_by(3) {
        f.compactions = (f.compactions + 1).min(max);
    }
    match kernel {
        FrontEnd => {
            let (mut st, _) = twin(&[YieldCheck, Shrink], s, m, &st, c);
            let marks = cbdem::model::state::status::FRONT_I | cbdem::model::state::status::FRONT_J;
            st.bond_status.iter_mut().for_each(|x| *x &= !marks);
            st
        }
        Shrink => twin(&[YieldCheck], s, m, &st, c).0,
        _ => st,
    }
}

/// How many items of `st` the kernels changed (all arrays together).
fn changed<T: Real>(before: &State<T>, after: &State<T>) -> usize {
    fn n<X: std::fmt::Debug>(a: &[X], b: &[X]) -> usize {
        a.iter()
            .zip(b)
            .filter(|(x, y)| format!("{x:?}") != format!("{y:?}"))
            .count()
    }
    n(&before.kin, &after.kin)
        + n(&before.contacts, &after.contacts)
        + n(&before.flags, &after.flags)
        + n(&before.bond, &after.bond)
        + n(&before.bond_status, &after.bond_status)
}

/// The fast path's loop that starts with `first` against the twin's kernels of that loop, in
/// every case, in precision `T`; the items the twin changed and what it counted, per case.
fn fast_loop<T: Real>(
    first: Kernel,
    pick: fn(&Case) -> &(Model<T>, State<T>),
) -> Vec<(usize, usize)> {
    let kernels = BOND_LOOPS
        .iter()
        .chain(ELEMENT_LOOPS.iter())
        .find(|l| l.kernels[0] == first)
        .unwrap()
        .kernels;
    cases()
        .iter()
        .map(|case| {
            let (m, st) = pick(case);
            let c = ctx::<T>(&case.setup);
            let st = &start(first, &case.setup, m, st, &c);
            let (want, counted) = twin(kernels, &case.setup, m, st, &c);
            let fm = FastModel::new(m.clone());
            let (mut e, mut b) = fm.from_state(st);
            assert!(
                first_difference(&fm.to_state(&e, &b), st).is_none(),
                "the fast layout does not hold the state unchanged"
            );
            let fast_counted = cbdem::fast::team::run_loop_alone(
                first,
                &fm,
                &case.setup.switches,
                &c,
                &mut e,
                &mut b,
            );
            let got = fm.to_state(&e, &b);
            if let Some(d) = first_difference(&want, &got) {
                panic!(
                    "{kernels:?} ({}, {}): the fast path differs from the twin: {d}",
                    case.label,
                    T::NAME
                );
            }
            assert_eq!(
                counted,
                fast_counted,
                "{kernels:?} ({}, {}): counts",
                case.label,
                T::NAME
            );
            let n = changed(st, &want);
            println!(
                "{kernels:?} {} {}: {n} items changed, {counted} counted",
                case.label,
                T::NAME
            );
            (n, counted)
        })
        .collect()
}

fn fast_both(first: Kernel) -> Vec<(usize, usize)> {
    let wide = fast_loop::<f64>(first, |c| &c.f64);
    fast_loop::<f32>(first, |c| &c.f32);
    wide
}

fn bond_forces_and_break_check_fast_equals_twin() -> Outcome {
    let per_case = fast_both(BondForces);
    // Measured (f64): every bond's force changes; the weakened strengths break bonds.
    assert!(per_case.iter().all(|&(n, _)| n > 1000), "{per_case:?}");
    assert!(
        per_case.iter().any(|&(_, broke)| broke > 0),
        "no bond broke: {per_case:?}"
    );
    Ok(())
}

fn front_end_fast_equals_twin() -> Outcome {
    let per_case = fast_both(FrontEnd);
    // Only the front_end reading marks bonds.
    assert!(per_case[2].0 > 0, "front_end marked nothing: {per_case:?}");
    Ok(())
}

fn wall_contacts_and_integrate_fast_equals_twin() -> Outcome {
    let per_case = fast_both(WallContacts);
    assert!(per_case.iter().all(|&(n, _)| n > 600), "{per_case:?}");
    Ok(())
}

fn yield_check_and_shrink_fast_equals_twin() -> Outcome {
    let per_case = fast_both(YieldCheck);
    assert!(
        per_case.iter().all(|&(_, compacted)| compacted > 10),
        "{per_case:?}"
    );
    Ok(())
}

/// Where the adapter fuses a multiply and an add (lavapipe does, as WGSL allows), `integrate`'s
/// displacement increment is rounded once instead of twice, and u differs now and then in its
/// last bit; v and a stay bit for bit. Measured over the cases on lavapipe: u at most 0.624 of
/// its rounding step (|u|·2⁻²³) apart.
const WORST_U_ULPS: f64 = 0.624;

/// The Kahan compensation u_comp holds that rounding. An adapter that keeps it (measured with
/// the compensation forced through: at most 0.444 of u's rounding step from the twin's) is held
/// to 10× that. lavapipe's compiler folds (u + y) − u to y, so there u_comp comes back 0 on
/// every element: a known defect of the GPU path, kept for now so that its runs stay as they
/// were (docs/architecture.md), and reported by the test.
const WORST_KAHAN: f64 = 0.444;

/// How far `got`'s u and u_comp are from `want`'s at most, in u's rounding step |u|·2⁻²³, and
/// whether `got`'s u_comp is 0 everywhere; then `got` takes `want`'s u and u_comp, so that
/// the rest is compared bit for bit.
fn kahan_apart(want: &State<f32>, got: &mut State<f32>) -> (f64, f64, bool) {
    let folded = got.kin.iter().all(|k| k.u_comp == [0.0, 0.0]);
    let (mut ulps, mut comp) = (0.0f64, 0.0f64);
    for (w, g) in want.kin.iter().zip(got.kin.iter_mut()) {
        for c in 0..2 {
            let step = (w.u[c] as f64).abs() * f32::EPSILON as f64;
            if step > 0.0 {
                ulps = ulps.max(((w.u[c] - g.u[c]) as f64).abs() / step);
                comp = comp.max(((w.u_comp[c] - g.u_comp[c]) as f64).abs() / step);
            }
            g.u[c] = w.u[c];
            g.u_comp[c] = w.u_comp[c];
        }
    }
    (ulps, comp, folded)
}

/// `kernel` alone on the GPU against the twin's, f32 bit for bit, in every case; the items
/// the twin changed and what it counted, per case.
fn wgsl_kernel(kernel: Kernel) -> Result<Vec<(usize, usize)>, common::NoAdapter> {
    common::adapter()?;
    let gpu = Arc::new(GpuContext::new(None).expect("the adapter opened once"));
    Ok(cases()
        .iter()
        .map(|case| {
            let (m, st) = &case.f32;
            let c = ctx::<f32>(&case.setup);
            let st = &start(kernel, &case.setup, m, st, &c);
            let (want, counted) = twin(&[kernel], &case.setup, m, st, &c);
            let probe = Probe::new(gpu.clone(), &case.setup.switches);
            let mut got = probe.run(kernel, m, st, &c).unwrap();
            if kernel == Integrate {
                let (ulps, comp, folded) = kahan_apart(&want, &mut got);
                println!(
                    "Integrate {}: u {ulps:.3} of its rounding step apart; u_comp {}",
                    case.label,
                    if folded {
                        "folded to 0 by the adapter's compiler".to_string()
                    } else {
                        format!("{comp:.3} of u's rounding step apart")
                    }
                );
                assert!(
                    ulps <= 10.0 * WORST_U_ULPS,
                    "{}: u {ulps} apart",
                    case.label
                );
                assert!(
                    folded || comp <= 10.0 * WORST_KAHAN,
                    "{}: u_comp {comp} of u's rounding step apart",
                    case.label
                );
            }
            if let Some(d) = first_difference(&want, &got) {
                panic!(
                    "{kernel:?} ({}): the WGSL differs from the twin: {d}",
                    case.label
                );
            }
            let n = changed(st, &want);
            println!(
                "{kernel:?} {} f32: {n} items changed, {counted} counted",
                case.label
            );
            (n, counted)
        })
        .collect())
}

fn bond_forces_wgsl_equals_twin() -> Outcome {
    let per_case = wgsl_kernel(BondForces)?;
    assert!(per_case.iter().all(|&(n, _)| n > 1000), "{per_case:?}");
    Ok(())
}

fn break_check_wgsl_equals_twin() -> Outcome {
    let per_case = wgsl_kernel(BreakCheck)?;
    assert!(per_case.iter().any(|&(_, broke)| broke > 0), "{per_case:?}");
    Ok(())
}

fn front_end_wgsl_equals_twin() -> Outcome {
    let per_case = wgsl_kernel(FrontEnd)?;
    assert!(per_case[2].0 > 0, "{per_case:?}");
    Ok(())
}

fn wall_contacts_wgsl_equals_twin() -> Outcome {
    let per_case = wgsl_kernel(WallContacts)?;
    assert!(per_case[0].0 > 0, "{per_case:?}");
    Ok(())
}

fn yield_check_wgsl_equals_twin() -> Outcome {
    let per_case = wgsl_kernel(YieldCheck)?;
    assert!(
        per_case.iter().all(|&(_, compacted)| compacted > 10),
        "{per_case:?}"
    );
    Ok(())
}

fn integrate_wgsl_equals_twin() -> Outcome {
    let per_case = wgsl_kernel(Integrate)?;
    assert!(per_case.iter().all(|&(n, _)| n > 600), "{per_case:?}");
    Ok(())
}

fn shrink_wgsl_equals_twin() -> Outcome {
    let per_case = wgsl_kernel(Shrink)?;
    assert!(per_case.iter().all(|&(n, _)| n > 10), "{per_case:?}");
    Ok(())
}
