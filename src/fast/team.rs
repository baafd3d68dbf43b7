//! The thread team of the fast path: the twin's team ([`crate::cpu::step::TwinTeam`]) and spin barrier
//! over the structure-of-arrays state, with each thread's share of the runs worked out once.
//!
//! The loop over time steps is the twin's own (`crate::engine::team::team_steps`), whose phase
//! discipline makes the views of the structure-of-arrays state sound.

use super::features::{Features, Matdem, NoShear, PaperFeatures, RuntimeFeatures, Variant};
use super::numbering::{BondRun, ElemRun};
use super::order;
use super::rare;
use super::soa::{Bonds, BondsMut, BondsRaw, BondsRef, Elems, ElemsMut, ElemsRaw, ElemsRef};
use super::state::FastModel;
use super::{bonds, elements};
use crate::base::real::Real;
use crate::engine::passes::Kernel;
use crate::engine::team::{share, team_pool, team_steps, SpinBarrier, StepSlots};
use crate::model::records::StepCounts;
use crate::model::state::StepCtx;
use crate::model::switches::Switches;

/// The callback that logs a time step's events, given the state.
pub type FastEventFn<'a, T> = dyn FnMut(u32, StepCounts, &Elems<T>, &Bonds<T>) + Send + 'a;

/// One thread's share: fast bonds `b0..b0 + bn` and elements `e0..e0 + en`, as runs.
#[derive(Debug, Clone)]
pub struct Share {
    pub b0: usize,
    pub bn: usize,
    pub e0: usize,
    pub en: usize,
    pub bond_runs: Vec<BondRun>,
    pub elem_runs: Vec<ElemRun>,
}

impl Share {
    /// Thread `k`'s share of `m` in a team of `threads`.
    fn of<T: Real>(m: &FastModel<T>, threads: usize, k: usize) -> Share {
        let (b0, bn) = share(m.bonds(), threads, k);
        let (e0, en) = share(m.elements(), threads, k);
        Share {
            b0,
            bn,
            e0,
            en,
            bond_runs: m.layout.bond_runs_in(b0, bn),
            elem_runs: m.layout.elem_runs_in(e0, en),
        }
    }
}

/// The thread team and the shares of one model.
pub struct FastTeam {
    pool: Option<rayon::ThreadPool>,
    threads: usize,
    shares: Vec<Share>,
    /// Whether the passes run as their AVX2 builds (chosen once, from the CPU).
    avx2: bool,
}

/// Whether the AVX2 builds of the passes may run: the CPU has AVX2, and `CBDEM_FAST_SIMD` is
/// not `baseline` (which keeps the target's baseline, SSE2 on x86-64, for comparison).
pub fn avx2_available() -> bool {
    if std::env::var("CBDEM_FAST_SIMD").is_ok_and(|v| v == "baseline") {
        return false;
    }
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

impl FastTeam {
    /// `threads` = 0 means one per core.
    pub fn new<T: Real>(m: &FastModel<T>, threads: usize) -> FastTeam {
        let (threads, pool) = team_pool(threads);
        let shares = (0..threads).map(|k| Share::of(m, threads, k)).collect();
        FastTeam {
            pool,
            threads,
            shares,
            avx2: avx2_available(),
        }
    }

    pub fn threads(&self) -> usize {
        self.threads
    }

    pub fn avx2(&self) -> bool {
        self.avx2
    }

    /// Runs `n` time steps as [`crate::cpu::step::TwinTeam::run_steps`] does.
    #[expect(
        clippy::too_many_arguments,
        reason = "the twin's arguments, the state in two parts"
    )]
    pub fn run_steps<T: Real, F: Features>(
        &self,
        m: &FastModel<T>,
        sw: &Switches,
        f: F,
        elems: &mut Elems<T>,
        bonds: &mut Bonds<T>,
        n: u32,
        ctx: &(dyn Fn(u32) -> StepCtx<T> + Sync),
        on_events: &mut FastEventFn<'_, T>,
    ) {
        let team = Team {
            e: elems.raw(),
            b: bonds.raw(),
            elems,
            bonds,
            barrier: SpinBarrier::new(self.threads),
            counts: Default::default(),
        };
        let on_events = std::sync::Mutex::new(on_events);
        let work =
            |k: usize| team.work(k, &self.shares[k], self.avx2, m, sw, f, n, ctx, &on_events);
        match &self.pool {
            None => work(0),
            Some(pool) => {
                pool.broadcast(|b| work(b.index()));
            }
        }
    }
}

struct Team<T> {
    e: ElemsRaw<T>,
    b: BondsRaw<T>,
    elems: *mut Elems<T>,
    bonds: *mut Bonds<T>,
    barrier: SpinBarrier,
    counts: StepSlots,
}

// SAFETY: the pointers are only dereferenced under the phase discipline of the module doc.
unsafe impl<T: Send> Sync for Team<T> {}
unsafe impl<T: Send> Send for Team<T> {}

impl<T: Real> Team<T> {
    #[expect(clippy::too_many_arguments, reason = "the team's inputs")]
    fn work<F: Features>(
        &self,
        k: usize,
        share: &Share,
        avx2: bool,
        m: &FastModel<T>,
        sw: &Switches,
        f: F,
        n: u32,
        ctx: &(dyn Fn(u32) -> StepCtx<T> + Sync),
        on_events: &std::sync::Mutex<&mut FastEventFn<'_, T>>,
    ) {
        team_steps(
            k,
            n,
            &self.barrier,
            &self.counts,
            // SAFETY: the bond phase of `team_steps`'s discipline.
            |_| unsafe {
                let e = self.e.shared();
                let b = self.b.part(share.b0, share.bn);
                bond_phase(avx2, m, sw, f, &e, share, b)
            },
            // SAFETY: the element phase of `team_steps`'s discipline.
            |s| unsafe {
                let c = ctx(s);
                let b = self.b.shared();
                let e = self.e.part(share.e0, share.en);
                element_phase(avx2, m, sw, f, &c, &b, share, e)
            },
            |s, counts| {
                // SAFETY: every other thread waits at a barrier, holding no view.
                let (e, b) = unsafe { (&*self.elems, &*self.bonds) };
                (on_events.lock().expect("event callback panicked"))(s, counts, e, b);
            },
        );
    }
}

/// The bond phase of one share: its loops ([`order::BOND_LOOPS`]) in turn.
fn bond_phase<T: Real, F: Features>(
    avx2: bool,
    m: &FastModel<T>,
    sw: &Switches,
    f: F,
    e: &ElemsRef<'_, T>,
    share: &Share,
    mut b: BondsMut<'_, T>,
) -> usize {
    let broke = bond_forces_and_break_check(avx2, m, f, e, share, &mut b);
    front_end(m, sw, e, share, &mut b);
    broke
}

/// [`order::BOND_LOOPS`]\[0\]: the vectorised runs of bonds; returns the breaks.
fn bond_forces_and_break_check<T: Real, F: Features>(
    avx2: bool,
    m: &FastModel<T>,
    f: F,
    e: &ElemsRef<'_, T>,
    share: &Share,
    b: &mut BondsMut<'_, T>,
) -> usize {
    let mut broke = 0u32;
    for r in &share.bond_runs {
        broke += bonds::bond_run(m, f, e, *r, b.sub(r.start - share.b0, r.len), avx2);
    }
    broke as usize
}

/// [`order::BOND_LOOPS`]\[1\]: the front-end marks, where the reading asks for them.
fn front_end<T: Real>(
    m: &FastModel<T>,
    sw: &Switches,
    e: &ElemsRef<'_, T>,
    share: &Share,
    b: &mut BondsMut<'_, T>,
) {
    if sw.shrink_front_end {
        rare::front_end(m, e, share.b0, b);
    }
}

/// The element phase of one share: its loops ([`order::ELEMENT_LOOPS`]) in turn.
#[expect(clippy::too_many_arguments, reason = "the phase's inputs")]
fn element_phase<T: Real, F: Features>(
    avx2: bool,
    m: &FastModel<T>,
    sw: &Switches,
    f: F,
    ctx: &StepCtx<T>,
    b: &BondsRef<'_, T>,
    share: &Share,
    mut e: ElemsMut<'_, T>,
) -> usize {
    walls_and_integrate(avx2, m, f, ctx, b, share, &mut e);
    // The yield check and the shrink run after integrate: the one reordering against the
    // twin's pass table, sound under the invariant `order::check_moved_yield` holds.
    order::check_moved_yield(sw);
    yield_check_and_shrink(m, sw, ctx, b, share, &mut e)
}

/// [`order::ELEMENT_LOOPS`]\[0\]: force sums, walls and Verlet vectorised; the boundary
/// layer's reactions as the twin's integrate writes them.
fn walls_and_integrate<T: Real, F: Features>(
    avx2: bool,
    m: &FastModel<T>,
    f: F,
    ctx: &StepCtx<T>,
    b: &BondsRef<'_, T>,
    share: &Share,
    e: &mut ElemsMut<'_, T>,
) {
    let e0 = share.e0;
    for r in &share.elem_runs {
        elements::force_sums(b, r, e0, e, avx2);
    }
    elements::integrate(m, f, ctx, e0, e.sub(0, share.en), avx2);
    if !f.wall_springs() {
        rare::boundary_layer(m, ctx, e0, e);
    }
}

/// [`order::ELEMENT_LOOPS`]\[1\]: the cap and the shrink as the twin; returns the compactions.
fn yield_check_and_shrink<T: Real>(
    m: &FastModel<T>,
    sw: &Switches,
    ctx: &StepCtx<T>,
    b: &BondsRef<'_, T>,
    share: &Share,
    e: &mut ElemsMut<'_, T>,
) -> usize {
    let e0 = share.e0;
    let mut compacted = 0;
    if sw.cap && (ctx.check_cap || sw.repeat_after_relief) {
        for k in 0..share.en {
            compacted += rare::yield_and_shrink(e0 + k, k, m, sw, ctx, b, e) as usize;
        }
    } else if sw.cap {
        // The twin's yield_check clears the event and finds nothing it may act on.
        e.event.fill(0);
    } else {
        for k in 0..share.en {
            rare::shrink(k, m, e);
        }
    }
    compacted
}

/// One loop of the fast path's time step alone ([`order::BOND_LOOPS`] or
/// [`order::ELEMENT_LOOPS`], the one that starts with `first`), on one thread over the whole
/// state, as the time step runs it: the fast side of the per-kernel tests (tests/kernels.rs).
/// Returns the breaks or compactions it counted.
pub fn run_loop_alone<T: Real>(
    first: Kernel,
    m: &FastModel<T>,
    sw: &Switches,
    ctx: &StepCtx<T>,
    elems: &mut Elems<T>,
    bonds: &mut Bonds<T>,
) -> usize {
    fn with<T: Real, F: Features>(
        f: F,
        first: Kernel,
        m: &FastModel<T>,
        sw: &Switches,
        ctx: &StepCtx<T>,
        elems: &mut Elems<T>,
        bonds: &mut Bonds<T>,
    ) -> usize {
        let share = Share::of(m, 1, 0);
        let avx2 = avx2_available();
        match first {
            Kernel::BondForces => {
                bond_forces_and_break_check(avx2, m, f, &elems.shared(), &share, &mut bonds.part())
            }
            Kernel::FrontEnd => {
                front_end(m, sw, &elems.shared(), &share, &mut bonds.part());
                0
            }
            Kernel::WallContacts => {
                walls_and_integrate(avx2, m, f, ctx, &bonds.shared(), &share, &mut elems.part());
                0
            }
            Kernel::YieldCheck => {
                yield_check_and_shrink(m, sw, ctx, &bonds.shared(), &share, &mut elems.part())
            }
            other => panic!("no loop of the fast path starts with {other:?}"),
        }
    }
    match Variant::of(sw) {
        Variant::Default => with(PaperFeatures::default(), first, m, sw, ctx, elems, bonds),
        Variant::Matdem => with(Matdem::default(), first, m, sw, ctx, elems, bonds),
        Variant::NoShear => with(NoShear::default(), first, m, sw, ctx, elems, bonds),
        Variant::Generic => with(RuntimeFeatures::of(sw), first, m, sw, ctx, elems, bonds),
    }
}
