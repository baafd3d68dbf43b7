//! The plumbing of a fixed team of threads, shared by the twin's stepper ([`crate::cpu::step`])
//! and the fast path's ([`crate::fast`]): how many threads, which items each takes, and the
//! barrier between the phases of a time step.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex};

use crate::model::records::StepCounts;

/// The thread count a team of `threads` gets (0: one per core) and the pool that runs it
/// (none for one thread); shared by the twin's team and the fast path's.
pub(crate) fn team_pool(threads: usize) -> (usize, Option<rayon::ThreadPool>) {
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
    (threads, pool)
}

/// Thread `k`'s share of `len` items split among `threads`: (first, count), contiguous chunks
/// of `len / threads` rounded up, the last one shorter.
pub(crate) fn share(len: usize, threads: usize, k: usize) -> (usize, usize) {
    let chunk = len.div_ceil(threads);
    let start = (k * chunk).min(len);
    (start, (start + chunk).min(len) - start)
}

/// How long a thread waits at the barrier spinning before it parks. A phase of the small
/// model is a few microseconds, so a team mate that is running arrives well within this; one
/// that lost its core (a hypervisor, a neighbour's job, lavapipe's render threads) does not,
/// and then the waiting thread gives its core up instead of spinning a time slice away.
pub(crate) const SPIN_FOR: std::time::Duration = std::time::Duration::from_micros(50);

/// Spins between two reads of the clock.
const SPINS_PER_CHECK: u32 = 64;

/// A barrier that spins for at most [`SPIN_FOR`], then parks on a condition variable until
/// the last thread arrives.
///
/// The last thread bumps `generation`, then wakes the parked ones if `parked` counts any. A
/// parking thread counts itself in `parked`, then reads `generation` again under the lock
/// before it sleeps. Both pairs are sequentially consistent, so either the last thread sees
/// the parked count or the parking thread sees the new generation. The wake-up is sent under
/// the lock, which the parking thread holds from its count until it sleeps, so none is lost.
pub(crate) struct SpinBarrier {
    threads: usize,
    arrived: AtomicUsize,
    generation: AtomicUsize,
    parked: AtomicUsize,
    lock: Mutex<()>,
    wake: Condvar,
}

impl SpinBarrier {
    pub(crate) fn new(threads: usize) -> SpinBarrier {
        SpinBarrier {
            threads,
            arrived: AtomicUsize::new(0),
            generation: AtomicUsize::new(0),
            parked: AtomicUsize::new(0),
            lock: Mutex::new(()),
            wake: Condvar::new(),
        }
    }

    pub(crate) fn wait(&self) {
        let gen = self.generation.load(Ordering::Acquire);
        if self.arrived.fetch_add(1, Ordering::AcqRel) + 1 == self.threads {
            self.arrived.store(0, Ordering::Relaxed);
            self.generation.store(gen.wrapping_add(1), Ordering::SeqCst);
            if self.parked.load(Ordering::SeqCst) > 0 {
                let _held = self.lock.lock().unwrap_or_else(|e| e.into_inner());
                self.wake.notify_all();
            }
            return;
        }
        let start = std::time::Instant::now();
        loop {
            for _ in 0..SPINS_PER_CHECK {
                if self.generation.load(Ordering::Acquire) != gen {
                    return;
                }
                std::hint::spin_loop();
            }
            if start.elapsed() >= SPIN_FOR {
                break;
            }
        }
        let mut held = self.lock.lock().unwrap_or_else(|e| e.into_inner());
        self.parked.fetch_add(1, Ordering::SeqCst);
        while self.generation.load(Ordering::SeqCst) == gen {
            held = self.wake.wait(held).unwrap_or_else(|e| e.into_inner());
        }
        self.parked.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Breaks and compactions of a team's last time steps, in three rotating slots: a step's slot
/// is cleared (by thread 0) two steps ahead, so no thread ever adds into a slot being read.
pub(crate) type StepSlots = [[AtomicUsize; 2]; 3];

/// Thread `k`'s part of `n` time steps of a team that meets at `barrier`: the one loop both
/// the twin's team ([`crate::cpu::step`]) and the fast path's ([`crate::fast::team`]) run.
///
/// `bond_phase(s)` and `element_phase(s)` run thread `k`'s share of time step `s`'s two phases
/// and return the breaks and the compactions they counted; `on_events(s, counts)` runs on
/// thread 0 alone after a step that broke or compacted anything.
///
/// The phase discipline that makes the callers' shared views of the state sound: in the bond
/// phase every thread views the element arrays shared (nobody writes them then) and its own
/// disjoint range of the bond arrays mutably; in the element phase the reverse. Every view of
/// a phase is dropped before the barrier that ends it (the closures return before it), and
/// `on_events` runs between two barriers while every other thread waits holding no view.
pub(crate) fn team_steps(
    k: usize,
    n: u32,
    barrier: &SpinBarrier,
    slots: &StepSlots,
    mut bond_phase: impl FnMut(u32) -> usize,
    mut element_phase: impl FnMut(u32) -> usize,
    mut on_events: impl FnMut(u32, StepCounts),
) {
    for s in 0..n {
        let slot = &slots[s as usize % 3];
        if k == 0 {
            for c in &slots[(s as usize + 1) % 3] {
                c.store(0, Ordering::Relaxed);
            }
        }
        slot[0].fetch_add(bond_phase(s), Ordering::Relaxed);
        barrier.wait();
        slot[1].fetch_add(element_phase(s), Ordering::Relaxed);
        barrier.wait();
        let counts = StepCounts {
            breaks: slot[0].load(Ordering::Relaxed),
            compactions: slot[1].load(Ordering::Relaxed),
        };
        if counts.breaks + counts.compactions > 0 {
            if k == 0 {
                on_events(s, counts);
            }
            barrier.wait();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three threads pass 2,000 phases; before each barrier each adds to the phase's counter,
    /// after it each checks the counter is complete. Every 100th phase one thread sleeps past
    /// SPIN_FOR first, so the others park and must be woken.
    #[test]
    fn the_barrier_orders_every_phase_spinning_or_parked() {
        let threads = 3;
        let barrier = SpinBarrier::new(threads);
        let counts: Vec<AtomicUsize> = (0..2000).map(|_| AtomicUsize::new(0)).collect();
        std::thread::scope(|s| {
            for k in 0..threads {
                let (barrier, counts) = (&barrier, &counts);
                s.spawn(move || {
                    for (phase, count) in counts.iter().enumerate() {
                        if phase % 100 == k {
                            std::thread::sleep(SPIN_FOR * 4);
                        }
                        count.fetch_add(1, Ordering::Relaxed);
                        barrier.wait();
                        assert_eq!(count.load(Ordering::Relaxed), threads, "phase {phase}");
                    }
                });
            }
        });
        assert_eq!(barrier.parked.load(Ordering::SeqCst), 0);
    }
}
