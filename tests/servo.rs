//! Stress-controlled walls (src/model/servo.rs): the servo holds the side walls at σ3 on the intact
//! elastic lattice; under that constant σxx the σyy–εyy slope is the lattice's Young's
//! modulus from the lab (2D: εyy = (σyy − ν·σxx)/E, so dσyy/dεyy = E at constant σxx, against
//! E/(1 − ν²) with the sides fixed); the twin, the fast path and the GPU run it; a scene's bad
//! servo is refused by field. (Checkpoint and resume with a servo: tests/checkpoint.rs.)
//!
//! The GPU trial is reported ignored where no adapter opens (libtest-mimic, tests/common).

#[macro_use]
mod common;

use cbdem::cpu::engine::CpuEngine;
use cbdem::engine::drive::{drive, NoHooks, Plan};
use cbdem::engine::Engine;
use cbdem::fast::FastEngine;
use cbdem::model::measure::Row;
use cbdem::model::setup::Setup;
use cbdem::scene::Scene;
use cbdem::studies::lab::{self, Until};
use common::Outcome;

fn main() {
    common::run(trials![
        the_servo_holds_sigma_xx_within_1_percent_of_its_target,
        under_constant_sigma_xx_the_slope_is_the_lab_young_modulus,
        the_fast_path_runs_the_servo_bit_for_bit_as_the_twin,
        a_confined_ramp_is_hydrostatic_then_the_top_loads,
        the_gpu_servo_holds_sigma_xx_as_the_cpu_does,
        bad_servo_fields_are_refused_by_name,
    ]);
}

const TARGET: f64 = 5e6;

/// The small model's lattice, cap off (elastic, intact), side walls held at 5 MPa.
fn elastic(steps: u64) -> Setup {
    let text = format!(
        "[lattice]\nrows = 13\ncolumns = 48\n[cap]\nenabled = false\n\
         [walls]\nservo = {{ sides = {TARGET:e} }}\n[loading]\ncompressive_steps = {steps}\n"
    );
    Setup::new(Scene::parse(&text, "servo").unwrap(), false).unwrap()
}

fn rows_of(setup: &Setup, engine: &mut dyn Engine, steps: u64) -> Vec<Row> {
    drive(setup, engine, &Plan::new(steps), None, &mut NoHooks)
        .unwrap()
        .rows
}

/// The largest |σxx/target − 1| from compressive step `from` on.
fn worst(rows: &[Row], from: u64) -> f64 {
    rows.iter()
        .filter(|r| r.compressive_step >= from)
        .map(|r| (r.sigma_xx / TARGET - 1.0).abs())
        .fold(0.0, f64::max)
}

fn the_servo_holds_sigma_xx_within_1_percent_of_its_target() -> Outcome {
    let setup = elastic(1500);
    let rows = rows_of(&setup, &mut FastEngine::<f64>::new(&setup, 1), 1500);
    let (after_100, after_200) = (worst(&rows, 100), worst(&rows, 200));
    println!(
        "σxx from step 100: within {:.3} %; from step 200: {:.3} % (σyy at the end {:.2} MPa)",
        after_100 * 100.0,
        after_200 * 100.0,
        rows.last().unwrap().sigma_yy * 1e-6
    );
    // Measured 0.20 % from step 100 and 0.18 % from step 200 (the proportional servo's
    // steady lag behind the Poisson push of the rising σyy); the bound is 1 % once
    // settled, and the lag is bounded at about twice its measured value.
    assert!(after_100 < 0.01, "σxx off by {after_100} after step 100");
    assert!(after_200 < 0.004, "σxx off by {after_200} after step 200");
    // The loading went on past σ3, and the side walls moved in.
    let last = rows.last().unwrap();
    assert!(last.sigma_yy > TARGET && last.eps_xx > 0.0, "{last:?}");
    Ok(())
}

fn under_constant_sigma_xx_the_slope_is_the_lab_young_modulus() -> Outcome {
    let base = Scene::parse(
        "[lattice]\nrows = 13\ncolumns = 48\n[loading]\ncompressive_steps = 1\n",
        "slope",
    )
    .unwrap();
    let lab = lab::run(&base).unwrap();
    // Confined at 5 MPa, cap off, loaded until a bond breaks (measured: at σyy 28.2 MPa).
    let steps = lab::CONFINE_STEPS + 1600;
    let c = lab::load(
        lab::confined_scene(&base, TARGET, false),
        steps,
        Until::Peak,
    )
    .unwrap();
    let end = c.first_break.expect("a bond breaks within the loading");
    // The elastic axial phase: σyy from 1.5 σ3 up to the first break, σxx held.
    let axial: Vec<usize> = (0..end).filter(|&k| c.sigma_yy[k] > 1.5 * TARGET).collect();
    let pick = |v: &[f64]| -> Vec<f64> { axial.iter().map(|&k| v[k]).collect() };
    let (ey, sy, ex, sx) = (
        pick(&c.lattice_eps_yy),
        pick(&c.sigma_yy),
        pick(&c.eps_xx),
        pick(&c.sigma_xx),
    );
    let held = sx
        .iter()
        .map(|s| (s / TARGET - 1.0).abs())
        .fold(0.0, f64::max);
    let everywhere = (f64::NEG_INFINITY, f64::INFINITY);
    let slope = lab::slope(&ey, &sy, everywhere.0, everywhere.1);
    let nu = lab::slope(&ey, &ex, everywhere.0, everywhere.1);
    let fixed = lab.young / (1.0 - lab.nu * lab.nu);
    println!(
        "{} axial points, σxx within {:.2} %: dσyy/dεyy {:.4} GPa against the lab's E {:.4} GPa \
         ({:+.2} %; fixed sides would give E/(1 − ν²) = {:.4} GPa); dεxx/dεyy {:.4} against ν {:.4}",
        axial.len(),
        held * 100.0,
        slope * 1e-9,
        lab.young * 1e-9,
        (slope / lab.young - 1.0) * 100.0,
        fixed * 1e-9,
        nu,
        lab.nu
    );
    assert!(axial.len() > 500, "{} axial points", axial.len());
    // Measured: σxx within 0.89 % (the lag grows with the lab's 5× loading speed).
    assert!(held < 0.02, "σxx held within {held}");
    // Measured: the slope 0.13 % below E (9.7732 against 9.7857 GPa) and dεxx/dεyy 0.0010
    // above ν (0.2435 against 0.2425); bounds near 10× those, which still separate E from
    // E/(1 − ν²), 6.3 % above it.
    assert!(
        (slope / lab.young - 1.0).abs() < 0.015,
        "slope {slope} against E {}",
        lab.young
    );
    assert!(
        (nu - lab.nu).abs() < 0.01,
        "dεxx/dεyy {nu} against ν {}",
        lab.nu
    );
    Ok(())
}

fn bits(rows: &[Row]) -> Vec<u64> {
    rows.iter()
        .flat_map(|r| [r.eps_yy, r.eps_xx, r.sigma_yy, r.sigma_xx, r.kinetic].map(f64::to_bits))
        .collect()
}

fn the_fast_path_runs_the_servo_bit_for_bit_as_the_twin() -> Outcome {
    let setup = elastic(300);
    let twin = rows_of(&setup, &mut CpuEngine::<f64>::new(&setup, 1), 300);
    for threads in [1, 2] {
        let fast = rows_of(&setup, &mut FastEngine::<f64>::new(&setup, threads), 300);
        assert!(
            bits(&twin) == bits(&fast),
            "fast path on {threads} thread(s) against the twin"
        );
    }
    // The side walls moved by the servo, not by their steps.
    let last = twin.last().unwrap();
    assert!(last.eps_xx > 0.0 && (last.sigma_xx / TARGET - 1.0).abs() < 0.05);
    Ok(())
}

fn a_confined_ramp_is_hydrostatic_then_the_top_loads() -> Outcome {
    let base = Scene::parse(
        "[lattice]\nrows = 13\ncolumns = 48\n[loading]\ncompressive_steps = 1\n",
        "ramp",
    )
    .unwrap();
    let scene = lab::confined_scene(&base, 20e6, false);
    let setup = Setup::new(scene, false).unwrap();
    let steps = lab::CONFINE_STEPS + 400;
    let rows = rows_of(&setup, &mut FastEngine::<f64>::new(&setup, 1), steps);
    let from = setup
        .servo
        .as_ref()
        .unwrap()
        .loading_from()
        .expect("the ramp ended");
    // On the ramp σxx and σyy rise together; measured within 0.117 MPa of each other past its
    // first 50 steps (the servo's lag, the same on both pairs).
    let apart = rows
        .iter()
        .filter(|r| r.compressive_step > 50 && r.compressive_step < from)
        .map(|r| (r.sigma_xx - r.sigma_yy).abs())
        .fold(0.0, f64::max);
    println!(
        "confined to 20 MPa by step {from}; σxx and σyy within {:.3} MPa on the ramp",
        apart * 1e-6
    );
    assert!(
        from > lab::CONFINE_STEPS && from < lab::CONFINE_STEPS + 100,
        "ramp ended at {from}"
    );
    assert!(apart < 1.2e6, "σxx and σyy {apart} Pa apart on the ramp");
    // Then the top and bottom walls load by whole steps from where the servo left them.
    let w = setup.wall_disp(from + 10);
    let w0 = setup.wall_disp(from - 1);
    let step = setup.scene.walls.step_y;
    assert_eq!(w[3], w0[3] + 11.0 * step);
    let end = rows.last().unwrap();
    assert!(end.sigma_yy > 1.2 * 20e6 && (end.sigma_xx / 20e6 - 1.0).abs() < 0.01);
    Ok(())
}

fn the_gpu_servo_holds_sigma_xx_as_the_cpu_does() -> Outcome {
    let setup = elastic(400);
    let mut gpu = common::gpu(&setup)?;
    let on_gpu = rows_of(&setup, &mut gpu, 400);
    let on_cpu = rows_of(&setup, &mut CpuEngine::<f32>::new(&setup, 1), 400);
    let far = on_gpu
        .iter()
        .zip(&on_cpu)
        .map(|(g, c)| ((g.sigma_xx - c.sigma_xx) / TARGET).abs())
        .fold(0.0, f64::max);
    println!(
        "GPU σxx from step 200 within {:.3} % of the target; at most {:.2e} of it from the CPU f32 run",
        worst(&on_gpu, 200) * 100.0,
        far
    );
    assert!(worst(&on_gpu, 200) < 0.004);
    // f32 on two devices: the servo's walls follow rows that differ in their last bits;
    // measured 1.34e-6 of the target at most.
    assert!(
        far < 1.5e-5,
        "GPU and CPU f32 σxx {far} of the target apart"
    );
    Ok(())
}

fn bad_servo_fields_are_refused_by_name() -> Outcome {
    let base = "[lattice]\nrows = 13\ncolumns = 48\n[loading]\ncompressive_steps = 10\n";
    for (walls, field) in [
        ("servo = { sides = 1e6, top_bottom = 1e6 }", "walls.servo"),
        ("servo = { gain = 0.5 }", "walls.servo"),
        ("servo = { sides = -1e6 }", "walls.servo.sides"),
        ("servo = { sides = nan }", "walls.servo.sides"),
        ("servo = { sides = 1e6, gain = 1.5 }", "walls.servo.gain"),
        ("servo = { sides = 1e6, gain = 0 }", "walls.servo.gain"),
        (
            "servo = { sides = 1e6, max_move = 500 }",
            "walls.servo.max_move",
        ),
        (
            "servo = { sides = 1e6, confine_steps = -1 }",
            "walls.servo.confine_steps",
        ),
        ("servo = { sides = 1e6, speed = 1 }", "speed"),
        (
            "sides = false\nservo = { sides = 1e6 }",
            "walls.servo.sides",
        ),
        (
            "servo = { sides = 1e6 }\nmoving = [\"left\", \"top\"]",
            "walls.moving[0]",
        ),
        ("servo = { sides = 1e6 }\nstep_y = 0", "walls.step_y"),
    ] {
        let text = format!("{base}[walls]\n{walls}\n");
        let e = Scene::parse(&text, "bad").expect_err(walls).to_string();
        assert!(e.contains(field), "{walls}: {e}");
    }
    // Issue 32: the errors state the bounds that hold, (0, 1] and (0, 100], not a generic
    // upper limit of positive numbers.
    for (walls, bound) in [
        ("servo = { sides = 1e6, gain = 5000 }", "(0, 1]"),
        ("servo = { sides = 1e6, gain = 0 }", "(0, 1]"),
        ("servo = { sides = 1e6, max_move = 1e9 }", "(0, 100]"),
        ("servo = { sides = 1e6, max_move = -1 }", "(0, 100]"),
    ] {
        let text = format!("{base}[walls]\n{walls}\n");
        let e = Scene::parse(&text, "bad").expect_err(walls).to_string();
        assert!(e.contains(bound), "{walls}: {e}");
    }
    let layer = format!(
        "{base}[walls]\nservo = {{ sides = 1e6 }}\n[readings]\nwall_stiffness = \"boundary_layer\"\n"
    );
    let e = Scene::parse(&layer, "bad").unwrap_err().to_string();
    assert!(
        e.contains("walls.servo") && e.contains("boundary_layer"),
        "{e}"
    );
    Ok(())
}
