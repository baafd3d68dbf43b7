//! The plumbing of a fixed team of threads, shared by the twin's stepper ([`crate::cpu::step`])
//! and the fast path's ([`crate::fast`]): how many threads, which items each takes, and the
//! barrier between the phases of a time step.

use std::sync::atomic::{AtomicUsize, Ordering};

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
