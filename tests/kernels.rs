//! Each kernel alone, from one loaded mid-run state, through the twin and the fast path: a
//! difference names the kernel, where the whole-run comparisons of tests/fast_cpu.rs only say
//! that a run differs. So far the yield check (issue 20 has the rest).

use cbdem::checkpoint::AnyState;
use cbdem::cpu::engine::CpuEngine;
use cbdem::drive::{drive, NoHooks, Plan};
use cbdem::engine::Engine;
use cbdem::fast::state::FastModel;
use cbdem::real::Real;
use cbdem::scene::Scene;
use cbdem::setup::Setup;
use cbdem::state::{Model, State, StepCtx};

/// The small model loaded 20× faster per compressive step (tests/checkpoint.rs), with `extra`.
fn setup(extra: &str) -> Setup {
    let text = format!(
        "[lattice]\nrows = 13\ncolumns = 48\n[seeds]\nshape = \"diamond\"\n\
         [walls]\nstep_y = 4.08e-8\nstep_x = 1.226e-8\n[loading]\ncompressive_steps = 1000\n\
         [output]\nframes_every = 0\n{extra}"
    );
    Setup::new(Scene::parse(&text, "kernels").unwrap(), false).unwrap()
}

/// The twin's state after `steps` compressive steps, in precision `T`.
fn loaded<T: Real>(s: &Setup, steps: u64) -> State<T> {
    let mut engine = CpuEngine::<T>::new(s, 1);
    drive(s, &mut engine, &Plan::new(steps), None, &mut NoHooks).unwrap();
    let (state, _): (AnyState, u64) = engine.saved_state().unwrap().unwrap();
    state.to::<T>().unwrap()
}

/// What the yield check wrote for one element: event, runner, armed, and the bits of the
/// trigger's Fn, Fs and the runner's ratio.
type Written = (u32, u32, u32, u64, u64, u64);

/// `cpu::yield_check` and the fast path's (through `fast::cap::yield_and_shrink`) on every
/// element of `st` under `model`, checking the cap this time step: what each wrote.
fn yield_both<T: Real>(s: &Setup, model: &Model<T>, st: &State<T>) -> (Vec<Written>, Vec<Written>) {
    let sw = &s.switches;
    let ctx = StepCtx {
        wall_disp: [T::ZERO; 4],
        wall_disp_next: [T::ZERO; 4],
        check_cap: true,
    };
    let bits = |x: T| x.to_f64().to_bits();
    let twin = (0..st.kin.len())
        .map(|i| {
            let (mut flags, mut contacts) = (st.flags[i], st.contacts[i]);
            cbdem::cpu::yield_check(
                i,
                model,
                sw,
                &ctx,
                &st.bond,
                &st.bond_status,
                &st.kin[i],
                &mut flags,
                &mut contacts,
            );
            let (ev_fn, ev_fs, r) = (contacts.ev_fn, contacts.ev_fs, contacts.runner_r);
            (
                flags.event,
                flags.runner,
                flags.armed,
                bits(ev_fn),
                bits(ev_fs),
                bits(r),
            )
        })
        .collect();
    let fm = FastModel::new(model.clone());
    let (mut e, b) = fm.from_state(st);
    for i in 0..st.kin.len() {
        let mut all = e.part();
        let mut one = all.sub(i, 1);
        cbdem::fast::cap::yield_and_shrink(i, 0, &fm, sw, &ctx, &b.shared(), &mut one);
    }
    let fast = (0..st.kin.len())
        .map(|i| {
            (
                e.event[i],
                e.runner[i],
                e.armed[i],
                bits(e.ev_fn[i]),
                bits(e.ev_fs[i]),
                bits(e.runner_r[i]),
            )
        })
        .collect();
    (twin, fast)
}

/// The yield check alone agrees bit for bit under `extra`'s reading, in f64 and f32, on a state
/// whose cap strengths are lowered so that many contacts sit at the cap at once.
fn yield_check_agrees(extra: &str) {
    let s = setup(extra);
    fn check<T: Real>(s: &Setup, extra: &str) {
        let st = loaded::<T>(s, 300);
        let mut model = s.model::<T>();
        for ff in &mut model.elem_ff {
            *ff = *ff * T::of(0.6);
        }
        let (twin, fast) = yield_both(s, &model, &st);
        let events = twin.iter().filter(|w| w.0 != 0).count();
        println!(
            "{extra:?} {}: {events} of {} elements compact",
            T::NAME,
            twin.len()
        );
        // Measured: 101 of 618 elements compact in f64 under the default reading.
        assert!(
            events > 20,
            "{extra} {}: only {events} compactions",
            T::NAME
        );
        for (i, (a, b)) in twin.iter().zip(&fast).enumerate() {
            assert_eq!(
                a,
                b,
                "yield_check differs at element {i} ({extra}, {})",
                T::NAME
            );
        }
    }
    check::<f64>(&s, extra);
    check::<f32>(&s, extra);
}

#[test]
fn yield_check_alone_agrees_between_twin_and_fast_path() {
    yield_check_agrees("");
}

#[test]
fn yield_check_alone_agrees_under_more_loaded_end_and_k_strips() {
    yield_check_agrees("[readings]\nshrink = \"more_loaded_end\"\n[cap]\nk_strips = [0.5, 2, 1]\n");
}
