//! One time step as its list of kernel calls, in the same order on every implementation.
//!
//! A time step is two phases with a barrier between them, written down once as data in
//! [`crate::engine::passes::PASSES`], which the twin, the fast path, the GPU host code and the
//! probe all read:
//! 1. per bond: `bond_forces`, `break_check`, then `front_end`;
//! 2. per element: `wall_contacts`, `yield_check`, `integrate`, `shrink`.
//!
//! The twin iterates the table; the fast path states its fusions and its one reordering against
//! it (`fast::order`); `tests/shaders.rs` checks that the WGSL's `bond_item` and `element_item`
//! call the kernels in the table's order.
//!
//! Phase 1 writes only bond arrays and reads element arrays; phase 2 the
//! reverse. Every invocation writes only its own item, so splitting a phase
//! over threads cannot change a single bit of the result.

use crate::base::real::Real;
use crate::cpu;
use crate::engine::passes::{Kernel, BOND_PASSES, ELEMENT_PASSES};
use crate::engine::team::{share, team_pool, team_steps, SpinBarrier, StepSlots};
use crate::model::records::StepCounts;
use crate::model::state::{BondForce, ElemFlags, Kin, Model, State, StepContacts, StepCtx};
use crate::model::switches::Switches;

/// The callback that logs a time step's events, given the state to itself.
pub type EventFn<'a, T> = dyn FnMut(u32, StepCounts, &mut State<T>) + Send + 'a;

/// Phase 1 over bonds `first..first + bond.len()`; returns the breaks.
pub fn bond_phase<T: Real>(
    model: &Model<T>,
    sw: &Switches,
    kin: &[Kin<T>],
    flags: &[ElemFlags],
    first: usize,
    bond: &mut [BondForce<T>],
    status: &mut [u32],
) -> usize {
    let mut broke = 0;
    for (k, (force, st)) in bond.iter_mut().zip(status.iter_mut()).enumerate() {
        for pass in BOND_PASSES {
            match pass {
                Kernel::BondForces => {
                    cpu::bond_forces(first + k, model, sw, kin, flags, *st, force)
                }
                Kernel::BreakCheck => broke += cpu::break_check(model, sw, force, st) as usize,
                Kernel::FrontEnd => cpu::front_end(first + k, model, sw, flags, st),
                other => unreachable!("{other:?} is an element pass"),
            }
        }
    }
    broke
}

/// Phase 2 over elements `first..first + kin.len()`; returns the compactions.
#[expect(
    clippy::too_many_arguments,
    reason = "one argument per array the phase binds"
)]
pub fn element_phase<T: Real>(
    model: &Model<T>,
    sw: &Switches,
    ctx: &StepCtx<T>,
    bond: &[BondForce<T>],
    bond_status: &[u32],
    first: usize,
    kin: &mut [Kin<T>],
    contacts: &mut [StepContacts<T>],
    flags: &mut [ElemFlags],
) -> usize {
    let mut compacted = 0;
    for (k, ((kin, contacts), flags)) in kin
        .iter_mut()
        .zip(contacts.iter_mut())
        .zip(flags.iter_mut())
        .enumerate()
    {
        let i = first + k;
        for pass in ELEMENT_PASSES {
            match pass {
                Kernel::WallContacts => cpu::wall_contacts(i, model, sw, ctx, kin, flags, contacts),
                Kernel::YieldCheck => {
                    compacted +=
                        cpu::yield_check(i, model, sw, ctx, bond, bond_status, kin, flags, contacts)
                            as usize
                }
                Kernel::Integrate => cpu::integrate(i, model, sw, ctx, bond, flags, kin, contacts),
                Kernel::Shrink => cpu::shrink(flags),
                other => unreachable!("{other:?} is a bond pass"),
            }
        }
    }
    compacted
}

/// Runs time steps on one thread or on a fixed team of threads.
///
/// With several threads the team stays together for a whole batch of time
/// steps (one compressive step) and meets at a barrier between phases: a
/// rayon fork–join per phase costs as much as the phase itself at 618 elements.
pub struct TwinTeam {
    pool: Option<rayon::ThreadPool>,
    threads: usize,
}

impl TwinTeam {
    /// `threads` = 0 means one per core.
    pub fn new(threads: usize) -> TwinTeam {
        let (threads, pool) = team_pool(threads);
        TwinTeam { pool, threads }
    }

    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Runs `n` time steps; `ctx(s)` gives step s's context, and `on_events`
    /// is called (with the state to itself) after each step that broke a bond
    /// or compacted an element.
    pub fn run_steps<T: Real>(
        &self,
        model: &Model<T>,
        sw: &Switches,
        st: &mut State<T>,
        n: u32,
        ctx: &(dyn Fn(u32) -> StepCtx<T> + Sync),
        on_events: &mut EventFn<'_, T>,
    ) {
        let Some(pool) = &self.pool else {
            for s in 0..n {
                let c = ctx(s);
                let State {
                    kin,
                    contacts,
                    flags,
                    bond,
                    bond_status,
                } = &mut *st;
                let breaks = bond_phase(model, sw, kin, flags, 0, bond, bond_status);
                let compactions =
                    element_phase(model, sw, &c, bond, bond_status, 0, kin, contacts, flags);
                if breaks + compactions > 0 {
                    on_events(
                        s,
                        StepCounts {
                            breaks,
                            compactions,
                        },
                        st,
                    );
                }
            }
            return;
        };
        let team = Team::new(self.threads, st);
        let on_events = std::sync::Mutex::new(on_events);
        pool.broadcast(|b| team.work(b.index(), model, sw, n, ctx, &on_events));
    }
}

/// A raw view of the state shared by a team of threads; see [`Team::work`] for why it is sound.
struct Team<T> {
    threads: usize,
    state: *mut State<T>,
    kin: *mut Kin<T>,
    contacts: *mut StepContacts<T>,
    flags: *mut ElemFlags,
    bond: *mut BondForce<T>,
    status: *mut u32,
    elements: usize,
    bonds: usize,
    barrier: SpinBarrier,
    counts: StepSlots,
}

// SAFETY: the pointers are only dereferenced under the phase discipline of `work`.
unsafe impl<T: Send> Sync for Team<T> {}
unsafe impl<T: Send> Send for Team<T> {}

impl<T: Real> Team<T> {
    fn new(threads: usize, st: &mut State<T>) -> Team<T> {
        Team {
            threads,
            kin: st.kin.as_mut_ptr(),
            contacts: st.contacts.as_mut_ptr(),
            flags: st.flags.as_mut_ptr(),
            bond: st.bond.as_mut_ptr(),
            status: st.bond_status.as_mut_ptr(),
            elements: st.kin.len(),
            bonds: st.bond.len(),
            state: st,
            barrier: SpinBarrier::new(threads),
            counts: Default::default(),
        }
    }

    /// Thread `k`'s share of `n` time steps: [`team_steps`], whose phase discipline makes the
    /// views of the state sound.
    fn work(
        &self,
        k: usize,
        model: &Model<T>,
        sw: &Switches,
        n: u32,
        ctx: &(dyn Fn(u32) -> StepCtx<T> + Sync),
        on_events: &std::sync::Mutex<&mut EventFn<'_, T>>,
    ) {
        let (b0, bn) = share(self.bonds, self.threads, k);
        let (e0, en) = share(self.elements, self.threads, k);
        team_steps(
            k,
            n,
            &self.barrier,
            &self.counts,
            // SAFETY: the bond phase of `team_steps`'s discipline.
            |_| unsafe {
                let kin = std::slice::from_raw_parts(self.kin, self.elements);
                let flags = std::slice::from_raw_parts(self.flags, self.elements);
                let bond = std::slice::from_raw_parts_mut(self.bond.add(b0), bn);
                let status = std::slice::from_raw_parts_mut(self.status.add(b0), bn);
                bond_phase(model, sw, kin, flags, b0, bond, status)
            },
            // SAFETY: the element phase of `team_steps`'s discipline.
            |s| unsafe {
                let c = ctx(s);
                let bond = std::slice::from_raw_parts(self.bond, self.bonds);
                let status = std::slice::from_raw_parts(self.status, self.bonds);
                let kin = std::slice::from_raw_parts_mut(self.kin.add(e0), en);
                let contacts = std::slice::from_raw_parts_mut(self.contacts.add(e0), en);
                let flags = std::slice::from_raw_parts_mut(self.flags.add(e0), en);
                element_phase(model, sw, &c, bond, status, e0, kin, contacts, flags)
            },
            |s, counts| {
                // SAFETY: every other thread waits at a barrier, holding no view.
                let st = unsafe { &mut *self.state };
                (on_events.lock().expect("event callback panicked"))(s, counts, st);
            },
        );
    }
}

/// Advances the state by one time step on one thread (tests and checks).
pub fn time_step<T: Real>(
    model: &Model<T>,
    sw: &Switches,
    ctx: &StepCtx<T>,
    st: &mut State<T>,
) -> StepCounts {
    let mut counts = StepCounts::default();
    TwinTeam {
        pool: None,
        threads: 1,
    }
    .run_steps(model, sw, st, 1, &|_| *ctx, &mut |_, c, _| counts = c);
    counts
}
