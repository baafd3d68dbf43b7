//! Determinism across thread counts, and mirror symmetry before the first compaction (docs/model.md §8).

use cbdem::base::real::Real;
use cbdem::cpu::engine::CpuEngine;
use cbdem::engine::Engine;
use cbdem::model::setup::Setup;
use cbdem::scene::Scene;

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
        bytemuck::cast_slice(&s.contacts).to_vec(),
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
    assert!(r64 < 5e-11, "f64 asymmetry {r64}"); // measured 5.60e-12 on x86 CPU f64; ~10×
    assert!(r32 < 8e-7, "f32 asymmetry {r32}"); // measured 8.16e-8 on x86 CPU f32; ~10×
}

/// σyy of the first `steps` compressive steps on CPU f64 with dt divided by `factor` and the
/// substeps multiplied by it (the same loading per compressive step), built here rather than
/// by the error check.
fn sigma_yy_f64(setup: &Setup, factor: u32, steps: u64) -> Vec<f64> {
    let mut scene = setup.scene.clone();
    scene.loading.dt /= factor as f64;
    scene.loading.substeps *= factor;
    let fine = Setup::new(scene, false).unwrap();
    let mut e = CpuEngine::<f64>::new(&fine, 2);
    cbdem::run::folder::run(&fine, &mut e, steps)
        .unwrap()
        .rows
        .iter()
        .map(|r| r.sigma_yy)
        .collect()
}

/// Relative L2 distance of two σyy curves over the first `n` compressive steps.
fn rel_l2(a: &[f64], reference: &[f64], n: usize) -> f64 {
    let num: f64 = a[..n]
        .iter()
        .zip(&reference[..n])
        .map(|(x, y)| (x - y).powi(2))
        .sum();
    let den: f64 = reference[..n].iter().map(|y| y * y).sum();
    (num / den).sqrt()
}

#[test]
fn the_error_check_separates_precision_from_time_step() {
    use cbdem::studies::error_check::check;
    let setup = small();
    let rows = |precision_f32: bool| {
        let mut e: Box<dyn Engine> = if precision_f32 {
            Box::new(CpuEngine::<f32>::new(&setup, 2))
        } else {
            Box::new(CpuEngine::<f64>::new(&setup, 2))
        };
        cbdem::run::folder::run(&setup, e.as_mut(), 300)
            .unwrap()
            .rows
    };
    let (rows64, rows32) = (rows(false), rows(true));
    let c64 = check(&setup, &rows64, 0.5).unwrap().unwrap();
    let c32 = check(&setup, &rows32, 0.5).unwrap().unwrap();
    println!("f64: {c64:?}\nf32: {c32:?}");
    assert_eq!(c64.compressive_steps, 50);
    let n = c64.compressive_steps as usize;
    // The same two shares computed here, from runs the error check does not make: the f32
    // run against the f64 run at the same dt (precision), and each run against an f64 run at
    // dt/2 with twice the substeps (time step). The check's references must give the same
    // numbers; an f64 run's precision share is 0 by definition (it is its own reference).
    let s64: Vec<f64> = rows64.iter().map(|r| r.sigma_yy).collect();
    let s32: Vec<f64> = rows32.iter().map(|r| r.sigma_yy).collect();
    let half = sigma_yy_f64(&setup, 2, n as u64);
    let quarter = sigma_yy_f64(&setup, 4, n as u64);
    let precision32 = rel_l2(&s32, &s64, n);
    let (dt64, dt32) = (rel_l2(&s64, &half, n), rel_l2(&s32, &half, n));
    let dt_half = rel_l2(&half, &quarter, n);
    println!(
        "here: f32 precision {precision32:.3e}; against dt/2: f64 {dt64:.3e}, f32 {dt32:.3e}; \
         dt/2 against dt/4 {dt_half:.3e} (ratio {:.3})",
        dt64 / dt_half
    );
    println!(
        "check − here: f32 precision {:.1e}, dt/2 f64 {:.1e}, f32 {:.1e}",
        c32.precision_rel_l2 - precision32,
        c64.sigma_yy_rel_l2 - dt64,
        c32.sigma_yy_rel_l2 - dt32
    );
    // Same runs (one thread there, two here: bit-identical, as above) and the same sums:
    // measured equal to the last bit.
    let same = |a: f64, b: f64| a == b;
    assert!(
        same(c32.precision_rel_l2, precision32),
        "f32 precision share {} against {precision32}",
        c32.precision_rel_l2
    );
    assert!(
        same(c64.sigma_yy_rel_l2, dt64) && same(c32.sigma_yy_rel_l2, dt32),
        "dt/2 shares {} and {} against {dt64} and {dt32}",
        c64.sigma_yy_rel_l2,
        c32.sigma_yy_rel_l2
    );
    assert_eq!(c64.precision_rel_l2, 0.0);
    // measured 8.72e-8 on x86 CPU f32; ~10×
    assert!(
        c32.precision_rel_l2 > 0.0 && c32.precision_rel_l2 < 1e-6,
        "f32 precision share {}",
        c32.precision_rel_l2
    );
    // The time step's share is real and bounded: measured 7.75e-4 on x86 CPU f64; within 10×
    // either way.
    assert!(
        dt64 > 7.75e-5 && dt64 < 7.75e-3,
        "f64 time-step share {dt64}"
    );
    // And it shrinks with dt: halving dt again divides it by 2.32 (measured), between the
    // first-order 2 and velocity Verlet's second-order 4 (the walls move once per compressive
    // step, so the error is not purely Verlet's).
    let ratio = dt64 / dt_half;
    assert!(
        (2.0..=4.0).contains(&ratio),
        "halving dt divides the time-step share by {ratio}"
    );
    assert!(
        c64.sigma_yy_rel_l2 > 10.0 * c32.precision_rel_l2,
        "dt, not precision, dominates"
    );
}
