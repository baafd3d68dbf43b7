//! The energy guard of a run: the walls' work, and the kinetic energy no correct run exceeds.
//! (The per-state guard — non-finite values, runaway displacements and speeds — is
//! [`crate::engine::check_state`].)

use crate::engine::Engine;
use crate::model::records::Row;
use crate::model::setup::Setup;

/// Work done by the walls in one compressive step (J): each wall's force times its move.
pub fn wall_work(setup: &Setup, row: &Row) -> f64 {
    let d = setup.lattice.d;
    let cs = row.compressive_step;
    let disp = setup.wall_disp(cs);
    let before = setup.wall_disp(cs.saturating_sub(1));
    let width = setup.lattice.width - disp[0] - disp[1];
    let height = setup.lattice.height - disp[2] - disp[3];
    let force = [
        row.sigma_xx * height * d,
        row.sigma_xx * height * d,
        row.sigma_yy * width * d,
        row.sigma_yy * width * d,
    ];
    (0..4).map(|k| force[k] * (disp[k] - before[k])).sum()
}

/// Energy one wall step can put into the elements touching the moving walls (J): ½·Kw·step²
/// for each of them.
fn wall_kick(setup: &Setup) -> f64 {
    let touching = setup.lattice.touching_walls();
    (0..4)
        .map(|k| {
            let step = setup.wall_step(k);
            0.5 * setup.derived.kw * step * step * touching[k] as f64
        })
        .sum()
}

/// The energy guard: no correct run holds more kinetic energy than ten times what was put in —
/// the walls' work, the energy of every element moving at the wall speed, and for each
/// compaction at most the energy of its six bonds stretched by the radius lost (a shrink can
/// put intact bonds into tension). Names the fastest element.
pub fn energy_runaway(
    setup: &Setup,
    engine: &mut dyn Engine,
    row: &Row,
    work: f64,
    cs: u64,
) -> Option<String> {
    let l = &setup.scene.loading;
    let v_wall =
        setup.scene.walls.step_y.max(setup.scene.walls.step_x) / (l.substeps as f64 * l.dt);
    let floor = 0.5 * setup.derived.mass * setup.lattice.len() as f64 * v_wall * v_wall;
    // A wall step is a sudden overlap: against a stiff wall it puts up to ½·Kw·step² into each
    // touching element at once, before the wall's force (and so its measured work) has risen.
    let kick = wall_kick(setup) * cs as f64;
    let per_compaction = 3.0 * setup.derived.kn * setup.derived.shrink * setup.derived.shrink;
    // Sources the walls do not account for, so that a scene with no wall moving is not a
    // run-away at its first step (its limit was 10 × 0): gravity can release at
    // most m·g·d per element before the displacement guard stops the run, and a replica's
    // perturbation stores at most ½·Kn·(2·amplitude·d)² per bond.
    let n = setup.lattice.len() as f64;
    let gravity = setup.derived.mass * l.gravity.abs() * setup.lattice.d * n;
    let perturbation = setup.scene.perturbation.map_or(0.0, |p| {
        let x = 2.0 * p.amplitude * setup.lattice.d;
        0.5 * setup.derived.kn * x * x * setup.lattice.bonds.len() as f64
    });
    // And the lattice's own rounding: a bond's stored geometry is exact to f32's relative
    // error of a diameter at worst, so a scene whose walls stand still still moves by that
    // much (measured 1.5e-28 J in f64, 4e-31 J in f32, on the 9 × 12 test); ½·Kn·(ε·d)² a
    // bond bounds it: 9.6e-14 J for the small model, far under its loading's 5e-10 J.
    let rounding = 0.5
        * setup.derived.kn
        * (f32::EPSILON as f64 * setup.lattice.d).powi(2)
        * setup.lattice.bonds.len() as f64;
    let limit = 10.0
        * (work.abs()
            + floor
            + kick
            + row.compactions as f64 * per_compaction
            + gravity
            + perturbation
            + rounding);
    if row.kinetic.is_finite() && row.kinetic <= limit {
        return None;
    }
    let st = engine.state_f64();
    let (element, speed) = st
        .kin
        .iter()
        .enumerate()
        .map(|(i, k)| (i, (k.v[0] * k.v[0] + k.v[1] * k.v[1]).sqrt()))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((0, f64::NAN));
    Some(
        crate::base::error::Error::Diverged {
            step: setup.time_steps(cs),
            compressive_step: cs,
            element,
            quantity: "speed".into(),
            value: format!(
                "{speed:.3e} m/s, with a kinetic energy of {:.3e} J, more than 10× the {:.3e} J the walls have put in: run-away",
                row.kinetic, work
            ),
        }
        .to_string(),
    )
}
