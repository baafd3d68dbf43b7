//! What a backend must do for the loading protocol (the [`Engine`] trait), and what every engine
//! shares: event logging, the step context, the state guard, checkpoint sizes. The CPU
//! reference engine is [`crate::cpu::engine::CpuEngine`]. Beside the trait, from the bottom up
//! (each uses only those before it and the trait; `tests/module_map.rs` checks):
//!
//! - [`checkpoint`]: a run's state saved mid-run, and resumed from.
//! - [`guard`]: the energy guard that stops a run-away loading.
//! - [`passes`]: the pass table: a time step's kernels, in the order every implementation runs them.
//! - [`team`]: a fixed team of threads: shares of the items, the barrier between phases.
//! - [`drive`]: the one loading driver: move the walls, run the substeps, measure, guard.

pub mod checkpoint;
pub mod drive;
pub mod guard;
pub mod passes;
pub mod team;

use crate::base::error::{Error, Result};
use crate::base::real::Real;
use crate::model::measure;

use crate::model::records::StepCounts;
pub use crate::model::records::{AnyState, Event, EventKind, Row};
use crate::model::setup::Setup;
use crate::model::state::{status, State, StepCtx, WALL_EVENT};

/// A backend that advances a scene one compressive step at a time.
pub trait Engine {
    /// "cpu f64 ×2 threads", "gpu f32 (llvmpipe)", …
    fn describe(&self) -> String;
    /// Runs the `substeps` time steps of compressive step `cs` (from 1), appending events.
    fn compressive_step(&mut self, setup: &Setup, cs: u64, events: &mut Vec<Event>) -> Result<()>;
    /// The run will end at compressive step `last` (a backend may work ahead up to there).
    fn set_horizon(&mut self, _last: u64) {}
    /// Measures the state at the end of compressive step `cs`.
    fn measure(&mut self, setup: &Setup, cs: u64) -> Row;
    /// The state in float64, for checks and pictures.
    fn state_f64(&mut self) -> State<f64>;
    /// Fn of these bonds at the end of the compressive step just run, where the backend holds
    /// that state (the CPU does; the GPU works batches ahead and returns None).
    fn bond_normal_forces(&mut self, _bonds: &[usize]) -> Option<Vec<f64>> {
        None
    }
    /// The state at the end of the compressive step just run, in the backend's own precision,
    /// and the time steps done by then, for a checkpoint; `None` where the backend does not hold
    /// that state now (the GPU holds it only after the last compressive step of a batch).
    fn saved_state(&mut self) -> Option<Result<(AnyState, u64)>> {
        None
    }
    /// Whether [`Engine::saved_state`] would give the state now (cheap: no state is read).
    fn can_save(&mut self) -> bool {
        true
    }
    /// Continues from a checkpoint: `state` is the state at the end of compressive step `cs`,
    /// after `time_steps` time steps; the next call is `compressive_step(cs + 1)`.
    fn restore(
        &mut self,
        _setup: &Setup,
        cs: u64,
        _time_steps: u64,
        _state: &AnyState,
    ) -> Result<()> {
        Err(Error::Checkpoint(format!(
            "{} cannot resume a run (compressive step {cs})",
            self.describe()
        )))
    }
    /// Stops the run if the state has left physics (non-finite or runaway values).
    fn guard(&mut self, setup: &Setup, cs: u64) -> Result<()> {
        check_state(setup, &self.state_f64(), cs)
    }
    /// The loading is over: no compressive step follows, though the state may still be read
    /// (an ensemble member leaves the lockstep here, so the others run on while it writes).
    fn finish(&mut self) {}
    /// Compressive steps run on one thread and on the whole team, where the backend picks
    /// between them as it goes (the fast path under `--threads 0`).
    fn thread_steps(&self) -> Option<[u64; 2]> {
        None
    }
    /// The GPU device the backend runs on, for the frame renderer to share (None: the CPU).
    fn gpu_context(&self) -> Option<std::sync::Arc<crate::base::device::GpuContext>> {
        None
    }
}

/// Appends the breaks and compactions of the time step just done (number `step`).
pub fn log_events<T: Real>(
    setup: &Setup,
    st: &State<T>,
    step: u64,
    disp: [f64; 4],
    counts: StepCounts,
    events: &mut Vec<Event>,
) {
    if counts.breaks > 0 {
        for (b, s) in st.bond_status.iter().enumerate() {
            if s & status::BROKE_NOW != 0 {
                let f = st.bond[b];
                events.push(Event {
                    step,
                    kind: if s & status::STATE_MASK == status::BROKEN_TENSION {
                        EventKind::BreakTension
                    } else {
                        EventKind::BreakShear
                    },
                    index: b,
                    number: 0,
                    fn_: f.fn_.to_f64(),
                    fs: f.fs.abs().to_f64(),
                    wall: None,
                    sigma_yy: f64::NAN,
                    trigger: 0,
                    runner: 0,
                    runner_r: 0.0,
                    settled_fn: f64::NAN,
                });
            }
        }
    }
    if counts.compactions > 0 {
        let sigma_yy = measure::wall_stress(setup, st, disp).0;
        for (i, f) in st.flags.iter().enumerate() {
            if f.event != 0 {
                let a = st.contacts[i];
                events.push(Event {
                    step,
                    kind: EventKind::Compaction,
                    index: i,
                    number: f.compactions,
                    fn_: a.ev_fn.to_f64(),
                    fs: a.ev_fs.to_f64(),
                    wall: (f.event & WALL_EVENT != 0).then_some((f.event & 3) as u8),
                    sigma_yy,
                    trigger: f.event,
                    runner: f.runner,
                    runner_r: a.runner_r.to_f64(),
                    settled_fn: f64::NAN,
                });
            }
        }
    }
}

/// The step context of substep `s` of compressive step `cs`.
pub fn step_ctx<T: Real>(setup: &Setup, cs: u64, s: u32) -> ([f64; 4], StepCtx<T>) {
    let substeps = setup.scene.loading.substeps;
    let disp = setup.wall_disp(cs);
    let next = if s + 1 < substeps {
        disp
    } else {
        setup.wall_disp(cs + 1)
    };
    let ctx = StepCtx {
        wall_disp: disp.map(T::of),
        wall_disp_next: next.map(T::of),
        check_cap: !setup.switches.cap_quasi_static
            && (!setup.switches.cap_once_per_compressive_step || s + 1 == substeps),
    };
    (disp, ctx)
}

/// A checkpoint's state in precision `T` for the engine described as `on` (every engine's
/// `restore` starts here), refused where it is in another precision or of another lattice
/// than the scene's `elements` and `bonds`.
pub fn restored<T: Real>(
    state: &AnyState,
    elements: usize,
    bonds: usize,
    cs: u64,
    on: &str,
) -> Result<State<T>> {
    let Some(st) = state.to::<T>() else {
        return Err(Error::Checkpoint(format!(
            "an {} checkpoint does not resume on {on} (f64 resumes on the CPU in f64, f32 on the CPU in f32 or the GPU)",
            state.precision(),
        )));
    };
    check_sizes(elements, bonds, state, cs)?;
    Ok(st)
}

/// Refuses a checkpointed state of another lattice than the scene's `elements` and `bonds`.
pub fn check_sizes(elements: usize, bonds: usize, state: &AnyState, cs: u64) -> Result<()> {
    let [n, contacts, flags, nb, status] = state.lengths();
    if [n, contacts, flags, nb, status] != [elements, elements, elements, bonds, bonds] {
        return Err(Error::Checkpoint(format!(
            "the state of compressive step {cs} has {n} elements and {nb} bonds, the scene {elements} and {bonds}"
        )));
    }
    Ok(())
}

/// Converts a state to float64.
pub fn to_f64<T: Real>(s: &State<T>) -> State<f64> {
    let c2 = |v: [T; 2]| v.map(|x| x.to_f64());
    State {
        kin: s
            .kin
            .iter()
            .map(|k| crate::model::state::Kin {
                u: c2(k.u),
                u_comp: c2(k.u_comp),
                v: c2(k.v),
                a: c2(k.a),
            })
            .collect(),
        contacts: s
            .contacts
            .iter()
            .map(|a| crate::model::state::StepContacts {
                wall: a.wall.map(|x| x.to_f64()),
                ev_fn: a.ev_fn.to_f64(),
                ev_fs: a.ev_fs.to_f64(),
                runner_r: a.runner_r.to_f64(),
                _pad: 0.0,
            })
            .collect(),
        flags: s.flags.clone(),
        bond: s
            .bond
            .iter()
            .map(|b| crate::model::state::BondForce {
                fn_: b.fn_.to_f64(),
                fs: b.fs.to_f64(),
                n: c2(b.n),
                xn: b.xn.to_f64(),
                ut: b.ut.to_f64(),
                slip: b.slip.to_f64(),
                fs_elastic: b.fs_elastic.to_f64(),
            })
            .collect(),
        bond_status: s.bond_status.clone(),
    }
}

/// The run guard: every displacement and velocity finite, no element more
/// than one diameter from its site, none moving more than 1 % of a diameter
/// in one time step (a run-away long before NaN).
pub fn check_state<T: Real>(setup: &Setup, st: &State<T>, cs: u64) -> Result<()> {
    check_kinematics(setup, st, cs, true)
}

/// [`check_state`], with the one-diameter displacement bound only where `bound_displacement`:
/// the lab's loading goes past the peak, where fragments of a failed lattice legitimately
/// travel more than a diameter (the UCS test of the small model reached 1 mm at compressive
/// step 11,473), while a divergence still shows as a non-finite value or a run-away speed.
pub fn check_kinematics<T: Real>(
    setup: &Setup,
    st: &State<T>,
    cs: u64,
    bound_displacement: bool,
) -> Result<()> {
    let d = setup.lattice.d;
    let vmax = 0.01 * d / setup.scene.loading.dt;
    let steps = cs * setup.scene.loading.substeps as u64;
    for (i, k) in st.kin.iter().enumerate() {
        let u = [k.u[0].to_f64(), k.u[1].to_f64()];
        let v = [k.v[0].to_f64(), k.v[1].to_f64()];
        let bad = |quantity: &str, value: String| {
            Err(Error::Diverged {
                step: steps,
                compressive_step: cs,
                element: i,
                quantity: quantity.into(),
                value,
            })
        };
        if !(u[0].is_finite() && u[1].is_finite()) {
            return bad("displacement", format!("{u:?} (not finite)"));
        }
        if !(v[0].is_finite() && v[1].is_finite()) {
            return bad("velocity", format!("{v:?} (not finite)"));
        }
        let un = (u[0] * u[0] + u[1] * u[1]).sqrt();
        if bound_displacement && un > d {
            return bad(
                "displacement",
                format!("{un:.3e} m, more than one diameter ({d:.3e} m): run-away"),
            );
        }
        let vn = (v[0] * v[0] + v[1] * v[1]).sqrt();
        if vn > vmax {
            return bad(
                "speed",
                format!("{vn:.3e} m/s, more than 1 % of a diameter per time step ({vmax:.3e} m/s): run-away kinetic energy"),
            );
        }
    }
    Ok(())
}
