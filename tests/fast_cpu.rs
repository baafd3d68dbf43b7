//! The fast CPU path (src/fast) is the reference twin bit for bit: every measure row, every
//! event and the final state, in f64 and f32, on 1 and 2 threads, over 2,000 time steps of the
//! small model loaded fast enough that it compacts and breaks; and under other readings that
//! select the other compiled variants.

use cbdem::backend::{self, Backend, Precision};
use cbdem::base::observe::Silent;
use cbdem::base::real::Real;
use cbdem::cpu::engine::CpuEngine;
use cbdem::engine::{Engine, Event};
use cbdem::fast::features::Variant;
use cbdem::fast::numbering::Layout;
use cbdem::fast::FastEngine;
use cbdem::model::measure::Row;
use cbdem::model::setup::Setup;
use cbdem::model::state::State;
use cbdem::scene::readings::{
    CapCheck, RepeatCompaction, Shrink, TensionShearLimit, Trigger, WallStiffness,
};
use cbdem::scene::Scene;

/// 40 compressive steps of 50 time steps.
const STEPS: u64 = 40;

/// The small model with its walls moving `factor` times as fast.
fn small(factor: f64, edit: impl FnOnce(&mut Scene)) -> Setup {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/small_k2.toml");
    let mut scene = Scene::load(std::path::Path::new(path)).unwrap();
    scene.walls.step_y *= factor;
    scene.walls.step_x *= factor;
    scene.loading.compressive_steps = STEPS;
    edit(&mut scene);
    Setup::new(scene, false).unwrap()
}

fn row_bits(r: &Row) -> Vec<u64> {
    vec![
        r.compressive_step,
        r.eps_yy.to_bits(),
        r.eps_xx.to_bits(),
        r.sigma_yy.to_bits(),
        r.sigma_xx.to_bits(),
        r.compacted as u64,
        r.compactions,
        r.broken_bonds as u64,
        r.kinetic.to_bits(),
    ]
}

fn event_bits(e: &Event) -> Vec<u64> {
    vec![
        e.step,
        e.kind as u64,
        e.index as u64,
        e.number as u64,
        e.fn_.to_bits(),
        e.fs.to_bits(),
        e.wall.map_or(99, |w| w as u64),
        e.sigma_yy.to_bits(),
        e.trigger as u64,
        e.runner as u64,
        e.runner_r.to_bits(),
        e.settled_fn.to_bits(),
    ]
}

fn state_bits(s: &State<f64>) -> Vec<u64> {
    let mut v = Vec::new();
    for k in &s.kin {
        v.extend(
            [k.u, k.u_comp, k.v, k.a]
                .iter()
                .flatten()
                .map(|x| x.to_bits()),
        );
    }
    for a in &s.contacts {
        v.extend(a.wall.iter().map(|x| x.to_bits()));
        v.extend([a.ev_fn, a.ev_fs, a.runner_r, a._pad].map(f64::to_bits));
    }
    for f in &s.flags {
        v.extend([f.compactions, f.armed, f.event, f.runner].map(u64::from));
    }
    for b in &s.bond {
        v.extend(
            [
                b.fn_,
                b.fs,
                b.n[0],
                b.n[1],
                b.xn,
                b.ut,
                b.slip,
                b.fs_elastic,
            ]
            .map(f64::to_bits),
        );
    }
    v.extend(s.bond_status.iter().map(|&x| x as u64));
    v
}

/// What a run reports: rows, events (with the settled Fn the driver reads), the final state.
struct Run {
    rows: Vec<Vec<u64>>,
    events: Vec<Event>,
    state: State<f64>,
}

fn run(setup: &Setup, engine: &mut dyn Engine) -> Run {
    let mut events = Vec::new();
    let mut rows = Vec::new();
    for cs in 1..=STEPS {
        let first = events.len();
        engine.compressive_step(setup, cs, &mut events).unwrap();
        let bonds: Vec<usize> = events[first..]
            .iter()
            .filter_map(|e: &Event| Event::bond_of(e.trigger))
            .collect();
        let fns = engine.bond_normal_forces(&bonds).unwrap();
        let mut fns = fns.into_iter();
        for e in &mut events[first..] {
            if Event::bond_of(e.trigger).is_some() {
                e.settled_fn = fns.next().unwrap();
            }
        }
        rows.push(row_bits(&engine.measure(setup, cs)));
        engine.guard(setup, cs).unwrap();
    }
    Run {
        rows,
        events,
        state: engine.state_f64(),
    }
}

/// The fast path against the twin on `setup` in precision `T` on `threads` threads.
fn same<T: Real>(setup: &Setup, threads: usize) -> Run {
    let twin = run(setup, &mut CpuEngine::<T>::new(setup, threads));
    let fast = run(setup, &mut FastEngine::<T>::new(setup, threads));
    let what = format!("{} ×{threads}", T::NAME);
    assert_eq!(twin.rows.len(), fast.rows.len());
    for (a, b) in twin.rows.iter().zip(&fast.rows) {
        assert_eq!(a, b, "{what}: row of compressive step {}", a[0]);
    }
    assert_eq!(twin.events.len(), fast.events.len(), "{what}: events");
    for (a, b) in twin.events.iter().zip(&fast.events) {
        assert_eq!(event_bits(a), event_bits(b), "{what}: {a:?} vs {b:?}");
    }
    assert!(
        state_bits(&twin.state) == state_bits(&fast.state),
        "{what}: final state"
    );
    twin
}

fn counts(r: &Run) -> (usize, usize) {
    let c = r
        .events
        .iter()
        .filter(|e| e.kind == cbdem::engine::EventKind::Compaction)
        .count();
    (c, r.events.len() - c)
}

#[test]
fn small_model_with_compactions_is_the_twin_bit_for_bit() {
    // step_y and step_x × 400: 40 compressive steps reach the peak, with a band of compactions.
    let setup = small(400.0, |_| {});
    assert_eq!(Variant::of(&setup.switches), Variant::Default);
    for threads in [1, 2] {
        let r64 = same::<f64>(&setup, threads);
        let r32 = same::<f32>(&setup, threads);
        for (name, r) in [("f64", &r64), ("f32", &r32)] {
            let (compactions, breaks) = counts(r);
            eprintln!("{name} ×{threads}: {compactions} compactions, {breaks} breaks");
            assert!(
                compactions > 50 && breaks > 50,
                "{name}: {compactions} compactions, {breaks} breaks"
            );
        }
    }
}

/// `--threads 0` on more than one core: the engine moves between one thread and the team
/// every few compressive steps as it measures them (src/fast/pick.rs), and still gives the
/// twin's results bit for bit.
#[test]
fn the_picked_thread_count_is_the_twin_bit_for_bit() {
    let setup = small(400.0, |_| {});
    let mut engine = FastEngine::<f64>::new(&setup, 0);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let picked = run(&setup, &mut engine);
    let twin = run(&setup, &mut CpuEngine::<f64>::new(&setup, 1));
    assert!(twin.rows == picked.rows, "rows");
    assert_eq!(twin.events.len(), picked.events.len());
    for (a, b) in twin.events.iter().zip(&picked.events) {
        assert_eq!(event_bits(a), event_bits(b));
    }
    assert!(
        state_bits(&twin.state) == state_bits(&picked.state),
        "final state"
    );
    match engine.thread_steps() {
        // Measuring runs blocks on each team in turn: both ran.
        Some([one, team]) => {
            eprintln!("{one} compressive steps on one thread, {team} on the team of {cores}");
            assert!(cores > 1 && one > 0 && team > 0 && one + team == STEPS);
        }
        None => assert_eq!(
            cores, 1,
            "the engine picks wherever there are cores to pick from"
        ),
    }
}

#[test]
fn other_readings_are_the_twin_bit_for_bit() {
    let scenes: Vec<(&str, Setup)> = vec![
        (
            "no shear, front end, every step",
            small(400.0, |s| {
                s.interelement.shear = false;
                s.readings.shrink = Shrink::FrontEnd;
                s.readings.cap_check = CapCheck::EveryStep;
            }),
        ),
        (
            "MatDEM limit, more loaded end, after relief, intact trigger",
            small(400.0, |s| {
                s.readings.tension_shear_limit = TensionShearLimit::Matdem;
                s.readings.shrink = Shrink::MoreLoadedEnd;
                s.readings.repeat_compaction = RepeatCompaction::AfterRelief;
                s.readings.trigger = Trigger::IntactBonds;
            }),
        ),
        (
            "boundary layer, k strips, gravity (generic)",
            small(400.0, |s| {
                s.readings.wall_stiffness = WallStiffness::BoundaryLayer;
                s.cap.k_strips = vec![0.5, 1.0, 2.0, 1.0, 0.5];
                s.loading.gravity = 9.81;
            }),
        ),
        (
            "no breakage, no cap (generic)",
            small(400.0, |s| {
                s.interelement.breakable = false;
                s.cap.enabled = false;
            }),
        ),
    ];
    let variants: Vec<Variant> = scenes
        .iter()
        .map(|(_, s)| Variant::of(&s.switches))
        .collect();
    assert_eq!(
        variants,
        [
            Variant::NoShear,
            Variant::Matdem,
            Variant::Generic,
            Variant::Generic
        ]
    );
    for (name, setup) in &scenes {
        let r64 = same::<f64>(setup, 1);
        let r32 = same::<f32>(setup, 2);
        eprintln!(
            "{name}: f64 {:?}, f32 {:?} (compactions, breaks)",
            counts(&r64),
            counts(&r32)
        );
    }
}

#[test]
fn a_checkpoint_moves_between_the_paths() {
    let setup = small(400.0, |_| {});
    let mut twin = CpuEngine::<f32>::new(&setup, 1);
    let mut fast = FastEngine::<f32>::new(&setup, 2);
    let mut events = Vec::new();
    for cs in 1..=20 {
        twin.compressive_step(&setup, cs, &mut events).unwrap();
    }
    let (st, steps) = twin.saved_state().unwrap().unwrap();
    fast.restore(&setup, 20, steps, &st).unwrap();
    let (back, back_steps) = fast.saved_state().unwrap().unwrap();
    assert_eq!((back == st, back_steps), (true, steps));
    let (mut e1, mut e2) = (Vec::new(), Vec::new());
    for cs in 21..=STEPS {
        twin.compressive_step(&setup, cs, &mut e1).unwrap();
        fast.compressive_step(&setup, cs, &mut e2).unwrap();
        assert_eq!(
            row_bits(&twin.measure(&setup, cs)),
            row_bits(&fast.measure(&setup, cs))
        );
    }
    assert_eq!(
        e1.iter().map(event_bits).collect::<Vec<_>>(),
        e2.iter().map(event_bits).collect::<Vec<_>>()
    );
    assert!(!e1.is_empty());
    // f64 state does not resume on f32.
    let f64_state =
        cbdem::engine::checkpoint::AnyState::of(&CpuEngine::<f64>::new(&setup, 1).state);
    assert!(fast.restore(&setup, 20, steps, &f64_state).is_err());
}

#[test]
fn backend_cpu_is_the_fast_path_and_cpu_reference_the_twin() {
    let setup = small(400.0, |_| {});
    let open = |b: Backend| backend::engine(&setup, &b, &Silent).unwrap();
    let fast = run(
        &setup,
        open(Backend::Cpu {
            precision: Precision::F32,
            threads: 2,
        })
        .as_mut(),
    );
    let twin = run(
        &setup,
        open(Backend::CpuReference {
            precision: Precision::F32,
            threads: 1,
        })
        .as_mut(),
    );
    assert_eq!(fast.rows, twin.rows);
    assert_eq!(state_bits(&fast.state), state_bits(&twin.state));
}

#[test]
fn the_layout_covers_every_bond_and_element_once() {
    for (rows, cols) in [(13, 48), (27, 96), (3, 4), (1, 3)] {
        let text = format!(
            "[lattice]\nrows = {rows}\ncolumns = {cols}\n[loading]\ncompressive_steps = 1\n"
        );
        let setup = Setup::new(Scene::parse(&text, "t").unwrap(), false).unwrap();
        let model = setup.model::<f64>();
        let l = Layout::new(&model);
        let mut seen = vec![0; model.bonds()];
        for r in &l.bond_runs {
            for k in 0..r.len {
                let b = l.perm[r.start + k] as usize;
                assert_eq!(model.bond_ends[b], [(r.i0 + k) as u32, (r.j0 + k) as u32]);
                seen[r.start + k] += 1;
            }
        }
        assert!(seen.iter().all(|&s| s == 1));
        let covered: usize = l.elem_runs.iter().map(|r| r.len).sum();
        assert_eq!(covered, model.elements());
        eprintln!(
            "{rows}×{cols}: {} bonds in {} runs, {} elements in {} runs",
            model.bonds(),
            l.bond_runs.len(),
            model.elements(),
            l.elem_runs.len()
        );
    }
}
