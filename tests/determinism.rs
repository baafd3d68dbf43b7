//! Determinism across thread counts, and mirror symmetry before the first compaction (MODEL §8).

use cbdem::engine::{CpuEngine, Engine};
use cbdem::real::Real;
use cbdem::scene::Scene;
use cbdem::setup::Setup;

fn small() -> Setup {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/small_k2.toml"
    ))
    .unwrap();
    Setup::new(Scene::parse(&text, "small_k2").unwrap(), false).unwrap()
}

fn advance<T: Real>(setup: &Setup, threads: usize, compressive_steps: u64) -> CpuEngine<T> {
    let mut engine = CpuEngine::<T>::new(setup, threads);
    let mut events = Vec::new();
    for cs in 1..=compressive_steps {
        engine.compressive_step(setup, cs, &mut events).unwrap();
    }
    engine
}

fn bytes<T: Real>(e: &CpuEngine<T>) -> Vec<u8> {
    let s = &e.state;
    [
        bytemuck::cast_slice::<_, u8>(&s.kin).to_vec(),
        bytemuck::cast_slice(&s.aux).to_vec(),
        bytemuck::cast_slice(&s.flags).to_vec(),
        bytemuck::cast_slice(&s.bond).to_vec(),
        bytemuck::cast_slice(&s.bond_status).to_vec(),
    ]
    .concat()
}

#[test]
fn one_and_two_threads_give_bit_identical_state() {
    let setup = small();
    // 40 compressive steps × 50 = 2,000 time steps.
    for (one, two) in [
        (
            bytes(&advance::<f64>(&setup, 1, 40)),
            bytes(&advance::<f64>(&setup, 2, 40)),
        ),
        (
            bytes(&advance::<f32>(&setup, 1, 40)),
            bytes(&advance::<f32>(&setup, 2, 40)),
        ),
    ] {
        assert_eq!(one.len(), two.len());
        assert!(one == two, "state differs between 1 and 2 threads");
    }
    // And three threads (uneven chunks) too.
    assert!(bytes(&advance::<f64>(&setup, 1, 10)) == bytes(&advance::<f64>(&setup, 3, 10)));
}

/// Largest |u(i) − mirror(u(m(i)))| over all elements, relative to the largest |u|.
fn asymmetry<T: Real>(setup: &Setup, e: &CpuEngine<T>) -> (f64, f64) {
    let u: Vec<[f64; 2]> = e
        .state
        .kin
        .iter()
        .map(|k| [k.u[0].to_f64(), k.u[1].to_f64()])
        .collect();
    let mut worst = 0.0f64;
    let mut scale = 0.0f64;
    for i in 0..u.len() {
        let m = setup.lattice.mirror(i);
        worst = worst
            .max((u[i][0] + u[m][0]).abs())
            .max((u[i][1] - u[m][1]).abs());
        scale = scale.max(u[i][0].abs()).max(u[i][1].abs());
    }
    (worst, worst / scale)
}

#[test]
fn the_small_model_stays_mirror_symmetric_before_the_first_compaction() {
    let setup = small();
    // 400 compressive steps (20,000 time steps): loaded, no compaction yet.
    let f64_run = advance::<f64>(&setup, 2, 400);
    let f32_run = advance::<f32>(&setup, 2, 400);
    assert!(f64_run.state.flags.iter().all(|f| f.compactions == 0));
    let (a64, r64) = asymmetry(&setup, &f64_run);
    let (a32, r32) = asymmetry(&setup, &f32_run);
    println!("mirror asymmetry after 20,000 time steps: f64 {a64:.3e} m ({r64:.2e} of max |u|), f32 {a32:.3e} m ({r32:.2e})");
    assert!(r64 < 1e-9, "f64 asymmetry {r64}");
    assert!(r32 < 1e-3, "f32 asymmetry {r32}");
}

#[test]
fn the_error_check_separates_precision_from_time_step() {
    use cbdem::analysis::error_check::check;
    let setup = small();
    let rows = |precision_f32: bool| {
        let mut e: Box<dyn Engine> = if precision_f32 {
            Box::new(CpuEngine::<f32>::new(&setup, 2))
        } else {
            Box::new(CpuEngine::<f64>::new(&setup, 2))
        };
        cbdem::run::run(&setup, e.as_mut(), 300, |_| {})
            .unwrap()
            .rows
    };
    let c64 = check(&setup, &rows(false), 0.5).unwrap().unwrap();
    let c32 = check(&setup, &rows(true), 0.5).unwrap().unwrap();
    println!("f64: {c64:?}\nf32: {c32:?}");
    assert_eq!(c64.compressive_steps, 50);
    assert_eq!(
        c64.precision_rel_l2, 0.0,
        "an f64 run is its own same-dt reference, bit for bit"
    );
    assert!(c32.precision_rel_l2 > 0.0 && c32.precision_rel_l2 < 1e-5);
    assert!(
        c64.sigma_yy_rel_l2 > 10.0 * c32.precision_rel_l2,
        "dt, not precision, dominates"
    );
}
