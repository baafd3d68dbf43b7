//! The plumbing of a fixed team of threads, shared by the twin's stepper ([`crate::cpu::step`])
//! and the fast path's ([`crate::fast`]): how many threads, which items each takes, and the
//! barrier between the phases of a time step.

use std::sync::atomic::{AtomicUsize, Ordering};

use crate::records::StepCounts;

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

/// A sense-reversing barrier that spins briefly, then yields: the phases are
/// a few microseconds long, far below a futex wake-up, but a spinning thread
/// must not starve a descheduled team mate on a busy 2-core machine.
pub(crate) struct SpinBarrier {
    threads: usize,
    arrived: AtomicUsize,
    generation: AtomicUsize,
}

impl SpinBarrier {
    pub(crate) fn new(threads: usize) -> SpinBarrier {
        SpinBarrier {
            threads,
            arrived: AtomicUsize::new(0),
            generation: AtomicUsize::new(0),
        }
    }

    pub(crate) fn wait(&self) {
        let gen = self.generation.load(Ordering::Acquire);
        if self.arrived.fetch_add(1, Ordering::AcqRel) + 1 == self.threads {
            self.arrived.store(0, Ordering::Relaxed);
            self.generation
                .store(gen.wrapping_add(1), Ordering::Release);
            return;
        }
        let mut spins = 0u32;
        while self.generation.load(Ordering::Acquire) == gen {
            if spins < 2000 {
                std::hint::spin_loop();
                spins += 1;
            } else {
                std::thread::yield_now();
            }
        }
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
