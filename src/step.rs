//! One time step as its list of kernel calls, in the same order on both backends.
//!
//! A time step is two phases with a barrier between them:
//! 1. per bond: `bond_forces`, then `break_check`;
//! 2. per element: `wall_contacts`, `yield_check`, `integrate`, `shrink`.
//!
//! Phase 1 writes only bond arrays and reads element arrays; phase 2 the
//! reverse. Every invocation writes only its own item, so splitting a phase
//! over threads cannot change a single bit of the result.

use rayon::prelude::*;

use crate::cpu;
use crate::real::Real;
use crate::state::{Model, State, StepCtx};
use crate::switches::Switches;

/// Runs phases on one thread or on a fixed-size rayon pool.
pub struct Exec {
    pool: Option<rayon::ThreadPool>,
    threads: usize,
}

impl Exec {
    /// `threads` = 0 means one per core.
    pub fn new(threads: usize) -> Exec {
        let threads = if threads == 0 {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        } else {
            threads
        };
        let pool = (threads > 1).then(|| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a rayon pool of a few threads can be built")
        });
        Exec { pool, threads }
    }

    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Calls `f(first_index, chunk_a, chunk_b, chunk_c)` over equal chunks of
    /// three parallel arrays (one chunk per thread) and sums what it returns.
    fn run3<A: Send, B: Send, C: Send>(
        &self,
        a: &mut [A],
        b: &mut [B],
        c: &mut [C],
        f: impl Fn(usize, &mut [A], &mut [B], &mut [C]) -> usize + Sync,
    ) -> usize {
        match &self.pool {
            None => f(0, a, b, c),
            Some(pool) => {
                let chunk = a.len().div_ceil(self.threads).max(1);
                pool.install(|| {
                    a.par_chunks_mut(chunk)
                        .zip(b.par_chunks_mut(chunk))
                        .zip(c.par_chunks_mut(chunk))
                        .enumerate()
                        .map(|(k, ((a, b), c))| f(k * chunk, a, b, c))
                        .sum()
                })
            }
        }
    }
}

/// What one time step changed, for the event log.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StepCounts {
    pub breaks: usize,
    pub compactions: usize,
}

/// Advances the state by one time step.
pub fn time_step<T: Real>(
    exec: &Exec,
    model: &Model<T>,
    sw: &Switches,
    ctx: &StepCtx<T>,
    st: &mut State<T>,
) -> StepCounts {
    let State {
        kin,
        aux,
        flags,
        bond,
        bond_status,
    } = st;
    let breaks = {
        let (kin, flags) = (&*kin, &*flags);
        let mut unused: Vec<()> = vec![(); bond.len()];
        exec.run3(bond, bond_status, &mut unused, |first, bond, status, _| {
            let mut broke = 0;
            for (k, (force, st)) in bond.iter_mut().zip(status.iter_mut()).enumerate() {
                cpu::bond_forces(first + k, model, sw, kin, flags, *st, force);
                broke += cpu::break_check(model, sw, force, st) as usize;
            }
            broke
        })
    };
    let compactions = {
        let bond = &*bond;
        exec.run3(kin, aux, flags, |first, kin, aux, flags| {
            let mut compacted = 0;
            for (k, ((kin, aux), flags)) in kin.iter_mut().zip(aux.iter_mut()).zip(flags.iter_mut()).enumerate() {
                let i = first + k;
                cpu::wall_contacts(i, model, sw, ctx, kin, flags, aux);
                compacted += cpu::yield_check(i, model, sw, ctx, bond, flags, aux) as usize;
                cpu::integrate(i, model, sw, ctx, bond, kin, aux);
                cpu::shrink(flags);
            }
            compacted
        })
    };
    StepCounts { breaks, compactions }
}
