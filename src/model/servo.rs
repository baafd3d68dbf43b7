//! Stress-controlled walls (beyond the paper; docs/model.md, "Stress-controlled walls"): one
//! pair of walls held at a mean stress, as a triaxial cell holds its confining pressure.
//!
//! The control law is YADE's TriaxialStressController and LIGGGHTS' `fix servo` in one step:
//! after each compressive step, each wall of the pair moves by
//!
//! ```text
//! Δ = gain · (σ_target − σ) · L · d / (n · Kw),   clamped to ± max_move · step
//! ```
//!
//! where σ is the pair's mean stress just measured, L·d the wall's current area, n the
//! elements touching the wall at the start and Kw their contact stiffness (n·Kw is the
//! wall's stiffness while the elements behind it stand still, the stiffest it can be, so a
//! gain ≤ 1 never overshoots), and `step` the other pair's strain-controlled step. Both walls
//! of the pair move by the same Δ, so the scene stays mirror-symmetric.
//!
//! With `confine_steps`, both pairs first follow a target ramped from 0 to σ over that many
//! compressive steps by the same law (the hydrostatic loading of a triaxial cell); once the
//! ramp is done and both are within [`CONFINED`] of σ, from the next compressive step the
//! other pair moves by its strain-controlled step from where the servo left it, an integer
//! count of steps as ever.
//!
//! The walls hold still within a compressive step, as the strain-controlled ones do, so no
//! kernel changes: every engine reads the walls' displacement from
//! [`crate::model::setup::Setup::wall_disp`], which reads the path recorded here. The path is a
//! function of the rows alone (each move from the row just measured and the position
//! before), so a run resumed from a checkpoint, or a notebook's engine advanced in chunks,
//! replays it from its rows bit for bit. One path belongs to one run at a time.

use std::sync::RwLock;

use crate::model::records::Row;
use crate::scene::Servo;

/// Relative stress error within which a confining phase has reached its target.
pub const CONFINED: f64 = 0.01;

/// One pair of walls as the servo drives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair {
    /// The pair's walls ([`crate::scene::WALL_NAMES`] order).
    pub walls: [usize; 2],
    /// n·Kw/d of one wall (N/m²): the stress change per metre of wall move per metre of
    /// wall length, at the stiffest.
    stiffness: f64,
    /// The most it moves in one compressive step (m).
    pub max_step: f64,
}

impl Pair {
    /// The pair's move from its mean stress `sigma` towards `target`, its walls `length` long.
    fn towards(&self, target: f64, sigma: f64, gain: f64, length: f64) -> f64 {
        let wanted = gain * (target - sigma) * length / self.stiffness;
        // A NaN stress (a run the guards stop) leaves the walls where they are.
        if wanted.is_nan() {
            0.0
        } else {
            wanted.clamp(-self.max_step, self.max_step)
        }
    }
}

/// Where each pair is during one compressive step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Position {
    /// The held pair's inward displacement (each wall).
    held: f64,
    /// The other pair's while it is confined, then where the servo left it.
    other: f64,
}

#[derive(Debug, Default)]
struct Recorded {
    /// `at[cs]`: the pairs' positions during compressive step `cs` (`at[0]`: the start).
    at: Vec<Position>,
    /// The first compressive step in which the other pair loads by its steps (`Some(1)`
    /// without confinement; `None` while it is confined).
    loading_from: Option<u64>,
}

/// The recorded displacements of the servo's walls.
#[derive(Debug)]
pub struct ServoPath {
    pub servo: Servo,
    pub target: f64,
    pub held: Pair,
    pub other: Pair,
    recorded: RwLock<Recorded>,
}

impl Clone for ServoPath {
    /// A copy with its own path (a reference run of the same scene records its own).
    fn clone(&self) -> Self {
        let r = self.read();
        ServoPath {
            recorded: RwLock::new(Recorded {
                at: r.at.clone(),
                loading_from: r.loading_from,
            }),
            ..*self
        }
    }
}

impl ServoPath {
    /// The path of a scene's servo before its first compressive step: `touching[w]` elements
    /// touch wall `w` at the start, `kw` is the walls' contact stiffness (N/m), `d` the
    /// element diameter, `step` the other pair's strain-controlled step (m).
    pub fn new(servo: Servo, touching: [usize; 4], kw: f64, d: f64, step: f64) -> ServoPath {
        let (walls, target) = servo.pair();
        let pair = |walls: [usize; 2]| Pair {
            walls,
            stiffness: walls
                .map(|w| touching[w])
                .into_iter()
                .min()
                .unwrap_or(0)
                .max(1) as f64
                * kw
                / d,
            max_step: servo.max_move * step,
        };
        let other = if walls[0] == 0 { [2, 3] } else { [0, 1] };
        let path = ServoPath {
            servo,
            target,
            held: pair(walls),
            other: pair(other),
            recorded: RwLock::new(Recorded::default()),
        };
        path.reset();
        path
    }

    fn read(&self) -> std::sync::RwLockReadGuard<'_, Recorded> {
        self.recorded.read().unwrap_or_else(|e| e.into_inner())
    }

    /// Each held wall's inward displacement during compressive step `cs`, and the other
    /// pair's where the servo drives it then (`None`: it loads by its steps from `.1`'s
    /// position, counted from the returned first step). A step not reached yet finds the
    /// walls where they are now.
    pub fn disp(&self, cs: u64) -> (f64, OtherPair) {
        let r = self.read();
        let k = (cs as usize).min(r.at.len() - 1);
        let at = r.at[k];
        let other = match r.loading_from {
            Some(first) if cs >= first => OtherPair::Loading {
                from: r.at[(first - 1) as usize].other,
                steps: cs - first + 1,
            },
            _ => OtherPair::Held(at.other),
        };
        (at.held, other)
    }

    /// The moves after compressive step `row.compressive_step`, from its measured stresses and
    /// the walls' lengths then (`lengths`: of the held pair's walls and of the other's): the
    /// positions of the next step. A row recorded again (a resume replaying the rows it kept)
    /// truncates the path there first.
    pub fn record(&self, row: &Row, lengths: [f64; 2]) {
        let cs = row.compressive_step;
        let mut r = self.recorded.write().unwrap_or_else(|e| e.into_inner());
        r.at.truncate(cs as usize + 1);
        let now = r.at.last().copied().unwrap_or_default();
        r.at.resize(cs as usize + 1, now);
        if r.loading_from.is_some_and(|first| first > cs) {
            r.loading_from = None;
        }
        let sigma = |p: &Pair| {
            if p.walls[0] == 0 {
                row.sigma_xx
            } else {
                row.sigma_yy
            }
        };
        let gain = self.servo.gain;
        let ramp = self.servo.confine_steps;
        let near = |p: &Pair| (sigma(p) - self.target).abs() <= CONFINED * self.target;
        if r.loading_from.is_none() && cs >= ramp && near(&self.held) && near(&self.other) {
            r.loading_from = Some(cs + 1);
        }
        // The target of the next step: on the ramp while confining.
        let target = match r.loading_from {
            Some(_) => self.target,
            None => self.target * ((cs + 1) as f64 / ramp as f64).min(1.0),
        };
        let mut next = Position {
            held: now.held
                + self
                    .held
                    .towards(target, sigma(&self.held), gain, lengths[0]),
            other: now.other,
        };
        if r.loading_from.is_none() {
            next.other += self
                .other
                .towards(target, sigma(&self.other), gain, lengths[1]);
        }
        r.at.push(next);
    }

    /// Back to the start, before a run replays its rows.
    pub fn reset(&self) {
        let mut r = self.recorded.write().unwrap_or_else(|e| e.into_inner());
        r.at.clear();
        r.at.push(Position::default());
        // Nothing to confine to at a target of 0.
        r.loading_from = (self.servo.confine_steps == 0 || self.target == 0.0).then_some(1);
    }

    /// The first compressive step in which the other pair loads by its steps, where it does.
    pub fn loading_from(&self) -> Option<u64> {
        self.read().loading_from
    }
}

/// Where the pair the servo does not hold is during a compressive step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OtherPair {
    /// Held by the servo at this displacement (confining).
    Held(f64),
    /// Loading: `steps` strain-controlled steps from `from`, where the servo left it.
    Loading { from: f64, steps: u64 },
}
