//! [`FastEngine`]: the fast path as an [`Engine`], equal to [`crate::cpu::engine::CpuEngine`] bit for
//! bit in everything it reports (events, measure rows, checkpoints, settled Fn, guard).

use super::features::{Features, Matdem, NoShear, PaperFeatures, RuntimeFeatures, Variant};
use super::pick::ThreadPick;
use super::soa::{Bonds, Elems};
use super::state::FastModel;
use super::team::FastTeam;
use crate::base::error::Result;
use crate::base::real::Real;
use crate::engine::{check_state, log_events, restored, step_ctx, to_f64, Engine};
use crate::model::measure;
use crate::model::records::AnyState;
use crate::model::records::Event;
use crate::model::records::Row;
use crate::model::records::StepCounts;
use crate::model::setup::Setup;
use crate::model::state::{status, State};

/// The fast CPU backend in precision `T`.
pub struct FastEngine<T: Real> {
    pub model: FastModel<T>,
    pub elems: Elems<T>,
    pub bonds: Bonds<T>,
    pub exec: FastTeam,
    /// With the thread count left to the engine (0) on more than one core: the one-thread team
    /// and the choice between it and `exec`, made by measuring both ([`super::pick`]).
    pub auto: Option<(FastTeam, ThreadPick)>,
    pub variant: Variant,
    /// Time steps done.
    pub steps: u64,
}

impl<T: Real> FastEngine<T> {
    /// The engine of `setup` on `threads` threads (0: one or one per core, whichever measures
    /// faster as the run goes). The quasi-static cap reading is not served here:
    /// [`crate::backend::engine`] keeps the twin for it.
    pub fn new(setup: &Setup, threads: usize) -> FastEngine<T> {
        let model = FastModel::new(setup.model::<T>());
        let st = setup.initial_state(&model.model);
        let (elems, bonds) = model.from_state(&st);
        let exec = FastTeam::new(&model, threads);
        let auto = (threads == 0 && exec.threads() > 1)
            .then(|| (FastTeam::new(&model, 1), ThreadPick::default()));
        FastEngine {
            model,
            elems,
            bonds,
            exec,
            auto,
            variant: Variant::of(&setup.switches),
            steps: 0,
        }
    }

    /// Whether the fast path serves `setup` as the twin would: every scene but one under a
    /// reading that lives in the twin alone, or under the quasi-static cap check (for which
    /// [`crate::backend::engine`] keeps the twin's own engines).
    pub fn serves(setup: &Setup) -> bool {
        setup.scene.readings.twin_only().is_none() && !setup.switches.cap_quasi_static
    }

    /// The state as the twin holds it.
    pub fn state(&self) -> State<T> {
        self.model.to_state(&self.elems, &self.bonds)
    }

    /// Runs the substeps of compressive step `cs`, logging events.
    pub fn advance(&mut self, setup: &Setup, cs: u64, events: &mut Vec<Event>) {
        match self.variant {
            Variant::Default => self.advance_as(PaperFeatures::default(), setup, cs, events),
            Variant::Matdem => self.advance_as(Matdem::default(), setup, cs, events),
            Variant::NoShear => self.advance_as(NoShear::default(), setup, cs, events),
            Variant::Generic => {
                self.advance_as(RuntimeFeatures::of(&setup.switches), setup, cs, events)
            }
        }
    }

    fn advance_as<F: Features>(&mut self, f: F, setup: &Setup, cs: u64, events: &mut Vec<Event>) {
        let first = self.steps;
        let disp = setup.wall_disp(cs);
        let ctx = |s: u32| step_ctx::<T>(setup, cs, s).1;
        let substeps = setup.scene.loading.substeps;
        let model = &self.model;
        let mut log = |s: u32, counts: StepCounts, e: &Elems<T>, b: &Bonds<T>| {
            let st = model.to_state(e, b);
            log_events(setup, &st, first + s as u64 + 1, disp, counts, events)
        };
        let team = match &self.auto {
            Some((solo, pick)) if pick.next() == 0 => solo,
            _ => &self.exec,
        };
        let start = std::time::Instant::now();
        team.run_steps(
            model,
            &setup.switches,
            f,
            &mut self.elems,
            &mut self.bonds,
            substeps,
            &ctx,
            &mut log,
        );
        if let Some((_, pick)) = &mut self.auto {
            pick.ran(start.elapsed());
        }
        self.steps += substeps as u64;
    }
}

impl<T: Real> Engine for FastEngine<T> {
    fn describe(&self) -> String {
        let t = self.exec.threads();
        if self.auto.is_some() {
            return format!("cpu {} ×1 or {t} threads (auto)", T::NAME);
        }
        format!(
            "cpu {} ×{} thread{}",
            T::NAME,
            t,
            if t == 1 { "" } else { "s" }
        )
    }

    fn compressive_step(&mut self, setup: &Setup, cs: u64, events: &mut Vec<Event>) -> Result<()> {
        self.advance(setup, cs, events);
        Ok(())
    }

    /// [`measure::measure`] on the structure of arrays: the same sums in the same order.
    fn measure(&mut self, setup: &Setup, cs: u64) -> Row {
        let e = &self.elems;
        let disp = setup.wall_disp(cs);
        let mut f = [0.0f64; 4];
        for i in 0..e.len() {
            for (w, fw) in f.iter_mut().enumerate() {
                *fw += [e.w0[i], e.w1[i], e.w2[i], e.w3[i]][w].to_f64();
            }
        }
        let (sigma_yy, sigma_xx) = measure::stress_from_wall_forces(setup, f, disp);
        let (eps_yy, eps_xx) = measure::strains(setup, disp);
        let m = setup.derived.mass;
        let kinetic =
            e.vx.iter()
                .zip(&e.vy)
                .map(|(vx, vy)| 0.5 * m * (vx.to_f64().powi(2) + vy.to_f64().powi(2)))
                .sum();
        Row {
            compressive_step: cs,
            eps_yy,
            eps_xx,
            sigma_yy,
            sigma_xx,
            compacted: e.compactions.iter().filter(|&&c| c > 0).count(),
            compactions: e.compactions.iter().map(|&c| c as u64).sum(),
            broken_bonds: self
                .bonds
                .status
                .iter()
                .filter(|&&s| s & status::STATE_MASK != status::INTACT)
                .count(),
            kinetic,
        }
    }

    fn state_f64(&mut self) -> State<f64> {
        to_f64(&self.state())
    }

    fn thread_steps(&self) -> Option<[u64; 2]> {
        self.auto.as_ref().map(|(_, pick)| pick.steps)
    }

    fn bond_normal_forces(&mut self, bonds: &[usize]) -> Option<Vec<f64>> {
        let inv = &self.model.layout.inv;
        Some(
            bonds
                .iter()
                .map(|&b| self.bonds.fn_[inv[b] as usize].to_f64())
                .collect(),
        )
    }

    /// The twin's guard; the state is converted only when an element fails it, so that the
    /// error is the twin's own.
    fn guard(&mut self, setup: &Setup, cs: u64) -> Result<()> {
        let d = setup.lattice.d;
        let vmax = 0.01 * d / setup.scene.loading.dt;
        let e = &self.elems;
        let bad = (0..e.len()).any(|i| {
            let u = [e.ux[i].to_f64(), e.uy[i].to_f64()];
            let v = [e.vx[i].to_f64(), e.vy[i].to_f64()];
            !(u[0].is_finite() && u[1].is_finite() && v[0].is_finite() && v[1].is_finite())
                || (u[0] * u[0] + u[1] * u[1]).sqrt() > d
                || (v[0] * v[0] + v[1] * v[1]).sqrt() > vmax
        });
        if bad {
            check_state(setup, &self.state(), cs)
        } else {
            Ok(())
        }
    }

    fn saved_state(&mut self) -> Option<Result<(AnyState, u64)>> {
        Some(Ok((AnyState::of(&self.state()), self.steps)))
    }

    fn restore(
        &mut self,
        _setup: &Setup,
        cs: u64,
        time_steps: u64,
        state: &AnyState,
    ) -> Result<()> {
        let on = self.describe();
        let st = restored::<T>(state, self.model.elements(), self.model.bonds(), cs, &on)?;
        (self.elems, self.bonds) = self.model.from_state(&st);
        self.steps = time_steps;
        Ok(())
    }
}
