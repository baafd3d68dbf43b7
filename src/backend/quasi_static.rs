//! Reading `cap_check = "quasi_static"` (docs/model.md §9): one failure at a time on a settled
//! state. After a compressive step's settling time steps (the cap not checked), the contact with
//! the largest cap ratio r = (Fn² + (|Fs|/k)²)/Ff² over the whole model is found; if r ≥ 1 its
//! end compacts (both ends where both are at their caps through it and the shrink reading allows
//! both; the mirror-image contact too where it is tied within 1e-5, so the symmetric scene stays
//! symmetric), the model settles again for `substeps` time steps with the walls held, and this
//! repeats until no contact is at a cap. Then the walls move on.
//!
//! Both backends: on the CPU ([`QuasiStatic`]) the host step works on the state in place; on
//! the GPU ([`GpuQuasiStatic`]) each compressive step is its own submission and the state is
//! read back and uploaded around the host step, which is [`compact_round`] on both. The host
//! step reads the bond forces of the last time step, as `yield_check` does. A settling is the
//! compressive step's time steps run again: wall positions are absolute, so the walls hold.

use crate::base::error::Result;
use crate::base::real::Real;
use crate::cpu::engine::CpuEngine;
use crate::engine::{log_events, step_ctx, Engine};
use crate::gpu::GpuEngine;
use crate::model::records::AnyState;
use crate::model::records::Event;
use crate::model::records::Row;
use crate::model::records::StepCounts;
use crate::model::setup::Setup;
use crate::model::state::{status, Model, State, WALL_EVENT};
use crate::scene::readings::Shrink;

/// Settling rounds allowed per compressive step: far more than the compactions the model can
/// hold (every element × max_compactions), so the bound only ever stops a logic error.
fn max_rounds(setup: &Setup) -> usize {
    setup.lattice.len() * setup.scene.cap.max_compactions as usize + 16
}

/// A backend with the quasi-static cap check.
pub struct QuasiCheck<B: SettleAndCompact> {
    pub inner: B,
}

/// The CPU engine with the quasi-static cap check.
pub type QuasiStatic<T> = QuasiCheck<CpuEngine<T>>;

/// The GPU engine with the quasi-static cap check.
pub type GpuQuasiStatic = QuasiCheck<GpuHost>;

/// What the quasi-static check needs of a backend besides being an [`Engine`]: one settling
/// of a compressive step's time steps, the cap not checked and bond breaks logged, and one
/// host round of [`compact_round`] on its state.
pub trait SettleAndCompact {
    fn engine(&mut self) -> &mut dyn Engine;
    fn engine_ref(&self) -> &dyn Engine;
    fn settle(&mut self, setup: &Setup, cs: u64, events: &mut Vec<Event>) -> Result<()>;
    /// Compacts the elements chosen this round; returns how many.
    fn compact_round(&mut self, setup: &Setup, cs: u64, events: &mut Vec<Event>) -> Result<usize>;
}

/// The best contact of element `i`: (r, contact code, Fn, |Fs|), contacts as in `yield_check`.
fn best_contact<T: Real>(
    setup: &Setup,
    st: &State<T>,
    model: &crate::model::state::Model<T>,
    i: usize,
) -> Option<(f64, u32, f64, f64)> {
    ranked_contacts(setup, st, model, i).first().copied()
}

/// Every compressive contact of element `i` that may trigger, largest r first.
fn ranked_contacts<T: Real>(
    setup: &Setup,
    st: &State<T>,
    model: &crate::model::state::Model<T>,
    i: usize,
) -> Vec<(f64, u32, f64, f64)> {
    let mut all = Vec::new();
    let sw = &setup.switches;
    let ff = model.elem_ff[i].to_f64();
    let inv_k = crate::cpu::yield_check::inv_k(model, sw, i).to_f64();
    let (start, end) = (model.adj_start[i] as usize, model.adj_start[i + 1] as usize);
    for &e in &model.adj[start..end] {
        let b = (e >> 1) as usize;
        let f = st.bond[b];
        let intact = st.bond_status[b] & status::STATE_MASK == status::INTACT;
        let fn_ = f.fn_.to_f64();
        if fn_ > 0.0 && (!sw.intact_trigger || intact) {
            let q = crate::cpu::yield_check::cap_q(fn_, f.fs.to_f64(), inv_k, sw);
            let r = q / (ff * ff);
            all.push((r, 1 + b as u32, fn_, f.fs.to_f64().abs()));
        }
    }
    if sw.cap_on_walls {
        for w in 0..4 {
            let fw = st.contacts[i].wall[w].to_f64();
            let r = fw * fw / (ff * ff);
            if fw > 0.0 {
                all.push((r, WALL_EVENT | w as u32, fw, 0.0));
            }
        }
    }
    // Stable: on a tie the first in bond order leads, as in `yield_check`.
    all.sort_by(|a, b| b.0.total_cmp(&a.0));
    all
}

impl<T: Real> QuasiStatic<T> {
    pub fn new(setup: &Setup, threads: usize) -> QuasiStatic<T> {
        QuasiCheck {
            inner: CpuEngine::new(setup, threads),
        }
    }
}

/// On the CPU the host step works on the state in place.
impl<T: Real> SettleAndCompact for CpuEngine<T> {
    fn engine(&mut self) -> &mut dyn Engine {
        self
    }

    fn engine_ref(&self) -> &dyn Engine {
        self
    }

    fn settle(&mut self, setup: &Setup, cs: u64, events: &mut Vec<Event>) -> Result<()> {
        self.advance(setup, cs, events);
        Ok(())
    }

    fn compact_round(&mut self, setup: &Setup, cs: u64, events: &mut Vec<Event>) -> Result<usize> {
        Ok(compact_round(
            setup,
            &self.model,
            &mut self.state,
            self.steps,
            cs,
            events,
        ))
    }
}

/// One round of the host step on any backend's state: finds the contact with the largest cap
/// ratio, compacts its chosen elements (logging them at time step `steps`) and returns how many
/// compacted (0: none at its cap, the compressive step is done).
pub fn compact_round<T: Real>(
    setup: &Setup,
    model: &Model<T>,
    st: &mut State<T>,
    steps: u64,
    cs: u64,
    events: &mut Vec<Event>,
) -> usize {
    let max = setup.scene.cap.max_compactions;
    let open = |st: &State<T>, i: usize| st.flags[i].compactions < max;
    // The largest r over every element still able to compact.
    let mut top: Option<(f64, usize, u32, f64, f64)> = None;
    for i in 0..model.elements() {
        if !open(st, i) {
            continue;
        }
        if let Some((r, code, fn_, fs)) = best_contact(setup, st, model, i) {
            if top.is_none_or(|t| r > t.0) {
                top = Some((r, i, code, fn_, fs));
            }
        }
    }
    let Some((r, i, code, _, _)) = top else {
        return 0;
    };
    if r < 1.0 {
        return 0;
    }
    let mut chosen = vec![i];
    // The other end of the bond, where it is at its own cap through the same bond too.
    if let Some(b) = Event::bond_of(code) {
        let [p, q] = model.bond_ends[b];
        let j = if p as usize == i { q } else { p } as usize;
        let both = setup.scene.readings.shrink == Shrink::EveryElement;
        if both && open(st, j) {
            if let Some((rj, cj, _, _)) = best_contact(setup, st, model, j) {
                if cj == code && rj >= 1.0 {
                    chosen.push(j);
                }
            }
        }
    }
    // Mirror twins, tied within the tolerance float rounding needs.
    for k in chosen.clone() {
        let m = setup.lattice.mirror(k);
        if m != k && !chosen.contains(&m) && open(st, m) {
            if let Some((rm, _, _, _)) = best_contact(setup, st, model, m) {
                if (rm - r).abs() <= 1e-5 * r {
                    chosen.push(m);
                }
            }
        }
    }
    chosen.sort_unstable();
    for f in st.flags.iter_mut() {
        f.event = 0;
    }
    for &k in &chosen {
        let ranked = ranked_contacts(setup, st, model, k);
        let (_, c, fn_, fs) = ranked[0];
        st.flags[k].event = c;
        st.contacts[k].ev_fn = T::of(fn_);
        st.contacts[k].ev_fs = T::of(fs);
        let runner = ranked.get(1).copied().unwrap_or((0.0, 0, 0.0, 0.0));
        st.flags[k].runner = runner.1;
        st.contacts[k].runner_r = T::of(runner.0);
    }
    let (disp, _) = step_ctx::<T>(setup, cs, 0);
    log_events(
        setup,
        st,
        steps,
        disp,
        StepCounts {
            breaks: 0,
            compactions: chosen.len(),
        },
        events,
    );
    for &k in &chosen {
        crate::cpu::shrink(&mut st.flags[k]);
        st.flags[k].event = 0;
    }
    chosen.len()
}

impl<B: SettleAndCompact> Engine for QuasiCheck<B> {
    fn describe(&self) -> String {
        format!("{} (quasi-static cap)", self.inner.engine_ref().describe())
    }

    fn compressive_step(&mut self, setup: &Setup, cs: u64, events: &mut Vec<Event>) -> Result<()> {
        // The loading step itself: bond breaks are logged, the cap is not checked.
        self.inner.settle(setup, cs, events)?;
        for _ in 0..max_rounds(setup) {
            if self.inner.compact_round(setup, cs, events)? == 0 {
                break;
            }
            // Settle with the walls where they are: the compressive step's time steps again
            // (wall positions are absolute, so they do not move), bond breaks logged.
            self.inner.settle(setup, cs, events)?;
        }
        Ok(())
    }

    fn measure(&mut self, setup: &Setup, cs: u64) -> Row {
        self.inner.engine().measure(setup, cs)
    }

    fn state_f64(&mut self) -> State<f64> {
        self.inner.engine().state_f64()
    }

    fn bond_normal_forces(&mut self, bonds: &[usize]) -> Option<Vec<f64>> {
        self.inner.engine().bond_normal_forces(bonds)
    }

    fn guard(&mut self, setup: &Setup, cs: u64) -> Result<()> {
        self.inner.engine().guard(setup, cs)
    }

    fn saved_state(&mut self) -> Option<Result<(AnyState, u64)>> {
        self.inner.engine().saved_state()
    }

    fn can_save(&mut self) -> bool {
        self.inner.engine().can_save()
    }

    fn restore(&mut self, setup: &Setup, cs: u64, time_steps: u64, state: &AnyState) -> Result<()> {
        self.inner.engine().restore(setup, cs, time_steps, state)
    }

    fn gpu_context(&self) -> Option<std::sync::Arc<crate::base::device::GpuContext>> {
        self.inner.engine_ref().gpu_context()
    }
}

/// The GPU engine and the float32 model the host step reads: each compressive step is its
/// own submission, and between settlings the host reads the state back, runs
/// [`compact_round`] on it — the same arithmetic on the same float32 state as the CPU f32
/// twin — and uploads it.
pub struct GpuHost {
    pub gpu: GpuEngine,
    model: Model<f32>,
}

impl GpuQuasiStatic {
    pub fn new(gpu: GpuEngine, setup: &Setup) -> GpuQuasiStatic {
        QuasiCheck {
            inner: GpuHost {
                gpu,
                model: setup.model::<f32>(),
            },
        }
    }
}

impl SettleAndCompact for GpuHost {
    fn engine(&mut self) -> &mut dyn Engine {
        &mut self.gpu
    }

    fn engine_ref(&self) -> &dyn Engine {
        &self.gpu
    }

    fn settle(&mut self, setup: &Setup, cs: u64, events: &mut Vec<Event>) -> Result<()> {
        // One compressive step per batch: the host acts between settlings.
        self.gpu.set_horizon(cs);
        self.gpu.compressive_step(setup, cs, events)
    }

    fn compact_round(&mut self, setup: &Setup, cs: u64, events: &mut Vec<Event>) -> Result<usize> {
        let mut st = self.gpu.state_f32()?;
        let steps = self.gpu.time_steps_done();
        let n = compact_round(setup, &self.model, &mut st, steps, cs, events);
        if n > 0 {
            self.gpu.upload_state(&st, steps);
        }
        Ok(n)
    }
}
