//! The records every layer passes around, at the bottom of the module graph: what happened
//! (an [`Event`]), what was measured at a compressive step (a [`Row`]) and a backend's state
//! in its own precision ([`AnyState`]). They depend on the state's structs alone, so the scene
//! set-up, the measurements, the checkpoints and the engines all read them without reaching
//! up into one another.

use serde::Serialize;

use crate::base::real::Real;
use crate::model::state::{State, WALL_EVENT};

/// What one time step changed, for the event log.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StepCounts {
    pub breaks: usize,
    pub compactions: usize,
}

/// A compaction or a bond break.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Event {
    /// Time step (from 1) in which it happened.
    pub step: u64,
    pub kind: EventKind,
    /// Element (compaction) or bond (break).
    pub index: usize,
    /// Which compaction of that element (1, 2, …); 0 for breaks.
    pub number: u32,
    /// Fn and |Fs| of the contact: the triggering one for a compaction, the bond's own for a break (N).
    pub fn_: f64,
    pub fs: f64,
    /// For a compaction through a wall, that wall (0 left … 3 top).
    pub wall: Option<u8>,
    /// σyy from the walls at that time step (Pa).
    pub sigma_yy: f64,
    /// For a compaction, the contact that triggered it, coded as [`crate::model::state::ElemFlags::event`]
    /// (`1 + bond` or `WALL_EVENT | wall`); 0 for breaks.
    pub trigger: u32,
    /// The runner-up contact at the same element, coded the same way (0: none).
    pub runner: u32,
    /// Its cap ratio r = (Fn² + (|Fs|/k)²)/Ff² (0 for breaks).
    pub runner_r: f64,
    /// Fn of the trigger bond at the end of the compressive step, once the compaction has
    /// settled (N); NaN where the backend cannot tell (the GPU works batches ahead) or for walls.
    pub settled_fn: f64,
}

impl Event {
    /// The bond of a contact code, if it is one (not a wall, not none).
    pub fn bond_of(code: u32) -> Option<usize> {
        (code != 0 && code & WALL_EVENT == 0).then(|| (code - 1) as usize)
    }
}

#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    Compaction,
    BreakTension,
    BreakShear,
}

impl EventKind {
    pub fn name(self) -> &'static str {
        match self {
            EventKind::Compaction => "compaction",
            EventKind::BreakTension => "break_tension",
            EventKind::BreakShear => "break_shear",
        }
    }
}

/// One row of stress_strain.csv.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Row {
    pub compressive_step: u64,
    pub eps_yy: f64,
    pub eps_xx: f64,
    /// Mean force on top and bottom walls / (current width × d), compression positive (Pa).
    pub sigma_yy: f64,
    /// Mean force on left and right walls / (current height × d) (Pa).
    pub sigma_xx: f64,
    /// Elements compacted at least once.
    pub compacted: usize,
    /// Compactions in all.
    pub compactions: u64,
    pub broken_bonds: usize,
    /// Kinetic energy ½·Σm|v|² (J).
    pub kinetic: f64,
}

/// A backend's state in its own precision.
#[derive(Clone, Debug, PartialEq)]
pub enum AnyState {
    F64(State<f64>),
    F32(State<f32>),
}

impl AnyState {
    /// Tags `s` with its precision.
    pub fn of<T: Real>(s: &State<T>) -> AnyState {
        match T::NAME {
            "f64" => AnyState::F64(recast(s)),
            _ => AnyState::F32(recast(s)),
        }
    }

    /// "f64" or "f32".
    pub fn precision(&self) -> &'static str {
        match self {
            AnyState::F64(_) => "f64",
            AnyState::F32(_) => "f32",
        }
    }

    /// The state in precision `T`: `None` if it is in the other one.
    pub fn to<T: Real>(&self) -> Option<State<T>> {
        match self {
            AnyState::F64(s) if T::NAME == "f64" => Some(recast(s)),
            AnyState::F32(s) if T::NAME == "f32" => Some(recast(s)),
            _ => None,
        }
    }

    /// Lengths of `kin`, `contacts`, `flags`, `bond` and `bond_status`.
    pub fn lengths(&self) -> [usize; 5] {
        fn of<T>(s: &State<T>) -> [usize; 5] {
            [
                s.kin.len(),
                s.contacts.len(),
                s.flags.len(),
                s.bond.len(),
                s.bond_status.len(),
            ]
        }
        match self {
            AnyState::F64(s) => of(s),
            AnyState::F32(s) => of(s),
        }
    }
}

/// A state from `T` to `U`, which must be the same type (`T::NAME == U::NAME`).
fn recast<T: Real, U: Real>(s: &State<T>) -> State<U> {
    assert_eq!(
        T::NAME,
        U::NAME,
        "a state is recast to its own precision only"
    );
    State {
        kin: bytemuck::cast_slice(&s.kin).to_vec(),
        contacts: bytemuck::cast_slice(&s.contacts).to_vec(),
        flags: s.flags.clone(),
        bond: bytemuck::cast_slice(&s.bond).to_vec(),
        bond_status: s.bond_status.clone(),
    }
}

/// A run's own error estimate (its study is [`crate::studies::error_check`]), as its summary
/// records it.
#[derive(Debug, Clone, Serialize)]
pub struct ErrorCheck {
    /// Compressive steps compared (from the first).
    pub compressive_steps: u64,
    /// Relative L2 distance of the run's σyy curve from CPU f64 at the same dt (precision).
    pub precision_rel_l2: f64,
    /// The same from CPU f64 at dt/2 (time step and precision together).
    pub sigma_yy_rel_l2: f64,
    /// The two references' cost (s).
    pub seconds: f64,
}
