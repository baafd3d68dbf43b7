//! Every run's own error estimate, at a few per cent of its cost: its first compressive steps
//! (the start-up transient, where dt matters most) against CPU float64 at the run's dt — the
//! precision's share — and at half the dt with twice the substeps — the time step's share.

use std::time::Instant;

use crate::base::error::Result;
use crate::cpu::engine::CpuEngine;
use crate::engine::drive::{drive, NoHooks, Plan};
use crate::engine::Engine;
use crate::fast::engine::FastEngine;
pub use crate::model::records::ErrorCheck;
use crate::model::records::Row;
use crate::model::setup::Setup;

/// σyy of the first `steps` compressive steps of `setup` with dt scaled by `factor`, on CPU f64.
fn reference(setup: &Setup, factor: u32, steps: u64) -> Result<Vec<f64>> {
    let mut scene = setup.scene.clone();
    scene.loading.dt /= factor as f64;
    scene.loading.substeps *= factor;
    scene.loading.compressive_steps = steps;
    // Set up within the run, whose memory the check must not count against it.
    let reference = Setup::within_run(scene, true)?;
    // One thread: a run in a sweep already has a core to itself, and a team of two on top of
    // another job's team slows both down. The fast path is the twin bit for bit in every row it
    // reports (tests/fast_cpu.rs) at about three times its speed, so it serves as CPU f64
    // wherever it serves the scene; elsewhere the twin's dynamic steps stand in, as before.
    let mut engine: Box<dyn Engine> = if FastEngine::<f64>::serves(&reference) {
        Box::new(FastEngine::<f64>::new(&reference, 1))
    } else {
        Box::new(CpuEngine::<f64>::new(&reference, 1))
    };
    let plan = Plan {
        guards: false,
        interruptible: false,
        ..Plan::new(steps)
    };
    let run = drive(&reference, engine.as_mut(), &plan, None, &mut NoHooks)?;
    Ok(run.rows.iter().map(|r| r.sigma_yy).collect())
}

fn rel_l2(rows: &[Row], reference: &[f64]) -> f64 {
    let num: f64 = rows
        .iter()
        .zip(reference)
        .map(|(r, s)| (r.sigma_yy - s).powi(2))
        .sum();
    let den: f64 = reference.iter().map(|s| s * s).sum();
    (num / den.max(1e-300)).sqrt()
}

/// Compares `rows` (the run's, from compressive step 1) with the two references over as many
/// compressive steps as cost at most `budget` of the run (and at most 100).
pub fn check(setup: &Setup, rows: &[Row], budget: f64) -> Result<Option<ErrorCheck>> {
    let total = rows.len() as u64;
    // The two references cost 1 + 2 = 3 run-steps per compressive step.
    let steps = ((total as f64 * budget / 3.0) as u64)
        .clamp(1, 100)
        .min(total);
    if total == 0 {
        return Ok(None);
    }
    let start = Instant::now();
    let same = reference(setup, 1, steps)?;
    let half = reference(setup, 2, steps)?;
    Ok(Some(ErrorCheck {
        compressive_steps: steps,
        precision_rel_l2: rel_l2(rows, &same),
        sigma_yy_rel_l2: rel_l2(rows, &half),
        seconds: start.elapsed().as_secs_f64(),
    }))
}
