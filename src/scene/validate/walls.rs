//! The walls and the servo that may hold them, checked field by field.

use super::*;

pub(super) fn resolve_walls(w: &WallsFile, readings: &Readings) -> Result<Walls> {
    let sides = w.sides.unwrap_or(true);
    let servo = w
        .servo
        .as_ref()
        .map(|s| resolve_servo(s, sides, readings))
        .transpose()?;
    let held = |name: &str| {
        servo.is_some_and(|s| s.holds(WALL_NAMES.iter().position(|n| *n == name).unwrap_or(4)))
    };
    // By default every wall moves but those the servo holds.
    let moving = w.moving.clone().unwrap_or_else(|| {
        WALL_NAMES
            .iter()
            .filter(|n| !held(n))
            .map(|s| s.to_string())
            .collect()
    });
    for (n, name) in moving.iter().enumerate() {
        check(
            WALL_NAMES.contains(&name.as_str()),
            &format!("walls.moving[{n}]"),
            format!("{name:?}"),
            "must be one of \"left\", \"right\", \"bottom\", \"top\"",
        )?;
        check(
            !held(name),
            &format!("walls.moving[{n}]"),
            format!("{name:?}"),
            "is held at a stress by walls.servo, so it cannot also move by a fixed step; remove it from walls.moving",
        )?;
    }
    check(
        !(w.kw.is_some() && w.kw_factor.is_some()),
        "walls.kw_factor",
        w.kw_factor.unwrap_or(0.0),
        "cannot be given with walls.Kw (one or the other)",
    )?;
    // Under the boundary layer the walls have no springs: a stiffness given would be
    // silently ignored.
    for (field, v) in [("walls.Kw", w.kw), ("walls.kw_factor", w.kw_factor)] {
        check(
            !(v.is_some()
                && readings.wall_stiffness == crate::scene::readings::WallStiffness::BoundaryLayer),
            field,
            v.unwrap_or(0.0),
            "has no effect under readings.wall_stiffness = \"boundary_layer\" (the walls move the boundary elements, with no wall springs); remove it or choose another wall_stiffness",
        )?;
    }
    let step_y = non_negative(w.step_y, 2.04e-9, "walls.step_y")?;
    let step_x = non_negative(w.step_x, 6.13e-10, "walls.step_x")?;
    if let Some(s) = servo {
        let (field, step) = if s.sides.is_some() {
            ("walls.step_y", step_y)
        } else {
            ("walls.step_x", step_x)
        };
        check(
            step > 0.0,
            field,
            step,
            "must be > 0 with walls.servo: the servo's moves are counted in this step (walls.servo.max_move)",
        )?;
    }
    Ok(Walls {
        kw: optional_positive(w.kw, "walls.Kw")?,
        kw_factor: optional_positive(w.kw_factor, "walls.kw_factor")?,
        step_y,
        step_x,
        moving,
        sides,
        servo,
    })
}

/// The most a servo wall may move in one compressive step, in steps of the strain-controlled
/// pair. The small model is 4.2 times as wide as it is high, so its side walls need 4.2 times
/// the top's move for the same strain; at 100 they reach 5 MPa in about 90 compressive steps
/// (measured), and a move is still 7 % of a typical bond overlap (2.04e-7 m against 3e-6 m).
pub const MAX_SERVO_MOVE: f64 = 100.0;

/// `[walls] servo`: one pair, a target stress, and a gain and step limit within their
/// stability bounds (docs/model.md, "Stress-controlled walls").
fn resolve_servo(s: &ServoFile, sides: bool, readings: &Readings) -> Result<Servo> {
    let target = |v: Option<f64>, field: &str| -> Result<Option<f64>> {
        v.map(|x| non_negative(Some(x), x, field)).transpose()
    };
    let servo = Servo {
        sides: target(s.sides, "walls.servo.sides")?,
        top_bottom: target(s.top_bottom, "walls.servo.top_bottom")?,
        gain: s.gain.unwrap_or(1.0),
        max_move: s.max_move.unwrap_or(MAX_SERVO_MOVE),
        confine_steps: count(
            s.confine_steps,
            Some(0),
            0,
            "walls.servo.confine_steps",
            "an integer ≥ 0 (compressive steps of the confining ramp; 0: none)",
        )? as u64,
    };
    check(
        servo.sides.is_some() != servo.top_bottom.is_some(),
        "walls.servo",
        "{ … }",
        "must hold one pair of walls: give one of sides = σ (Pa) or top_bottom = σ (Pa)",
    )?;
    // The walls' immediate stiffness is at most that of their contact springs, so each step
    // multiplies the stress error by 1 − gain·(stiffness seen / contact stiffness), within
    // [1 − gain, 1): a gain above 1 can overshoot and above 2 diverges.
    check(
        servo.gain.is_finite() && servo.gain > 0.0 && servo.gain <= 1.0,
        "walls.servo.gain",
        servo.gain,
        "must be in (0, 1]: above 1 a step can overshoot the target (the servo's stability bound)",
    )?;
    check(
        servo.max_move.is_finite() && servo.max_move > 0.0 && servo.max_move <= MAX_SERVO_MOVE,
        "walls.servo.max_move",
        servo.max_move,
        &format!("must be in (0, {MAX_SERVO_MOVE}] (the most a held wall moves in one compressive step, in steps of the strain-controlled pair)"),
    )?;
    check(
        sides || servo.sides.is_none(),
        "walls.servo.sides",
        servo.sides.unwrap_or(0.0),
        "needs the side walls (walls.sides = false removes them)",
    )?;
    check(
        readings.wall_stiffness != crate::scene::readings::WallStiffness::BoundaryLayer,
        "walls.servo",
        "{ … }",
        "cannot be combined with readings.wall_stiffness = \"boundary_layer\" (its walls have no springs to measure a stiffness by, and its boundary layer is placed a step ahead)",
    )?;
    Ok(servo)
}
