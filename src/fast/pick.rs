//! Which team runs the next compressive step when the thread count is left to the engine
//! (`--threads 0`, the default): one thread, or one per core the process may use.
//!
//! A second thread helps only if it keeps its core. On the 2-core development VM (AMD EPYC),
//! idle, the small model's two-thread team measured anywhere from 1.4× faster to 1.5× slower
//! than one thread, run after run. A neighbour's job or lavapipe's render threads slow it
//! further. No count fixed in advance is right, so the engine measures: it times short
//! blocks of compressive steps on each team in turn, runs the faster, and measures again
//! every so often. Results are bit-identical for any thread count (tests/fast_cpu.rs), so
//! switching between compressive steps changes nothing but the time.

use std::time::Duration;

/// Compressive steps in one timed block.
pub const BLOCK: u32 = 4;
/// Blocks each team runs per measurement, alternating (the quicker of each team's counts).
const TRIALS: u32 = 2;
/// Blocks run on the chosen team between measurements: a measurement's blocks on the slower
/// team cost at most 2·TRIALS/(2·TRIALS + RUN) of the run's time, 3 % at a 2× difference.
const RUN: u32 = 128;

/// The choice between team 0 (one thread) and team 1 (all of them).
#[derive(Debug, Clone)]
pub struct ThreadPick {
    /// Compressive steps left in the current block, and its team.
    left: u32,
    team: usize,
    /// Blocks left in the current stretch: a measurement's (alternating) or a run's.
    blocks: u32,
    measuring: bool,
    /// The quickest block of each team in the current measurement.
    best: [Option<Duration>; 2],
    /// The current block's time so far.
    block: Duration,
    /// Compressive steps run on each team.
    pub steps: [u64; 2],
}

impl Default for ThreadPick {
    fn default() -> Self {
        ThreadPick {
            left: BLOCK,
            team: 1,
            blocks: 2 * TRIALS,
            measuring: true,
            best: [None; 2],
            block: Duration::ZERO,
            steps: [0; 2],
        }
    }
}

impl ThreadPick {
    /// The team to run the next compressive step on.
    pub fn next(&self) -> usize {
        self.team
    }

    /// The compressive step just run took `took` on the team [`ThreadPick::next`] named.
    pub fn ran(&mut self, took: Duration) {
        self.steps[self.team] += 1;
        self.block += took;
        self.left -= 1;
        if self.left > 0 {
            return;
        }
        // A block is done.
        if self.measuring {
            let best = &mut self.best[self.team];
            *best = Some(best.map_or(self.block, |b| b.min(self.block)));
        }
        self.block = Duration::ZERO;
        self.left = BLOCK;
        self.blocks -= 1;
        if self.measuring {
            if self.blocks > 0 {
                self.team = 1 - self.team;
            } else {
                self.team = match self.best {
                    [Some(solo), Some(team)] if solo < team => 0,
                    _ => 1,
                };
                self.measuring = false;
                self.blocks = RUN;
            }
        } else if self.blocks == 0 {
            self.measuring = true;
            self.best = [None; 2];
            self.blocks = 2 * TRIALS;
            self.team = 1 - self.team;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feeds `pick` a run where team 0 takes `cost[0]` per step and team 1 `cost[1]`.
    fn run(pick: &mut ThreadPick, steps: u32, cost: [u64; 2]) {
        for _ in 0..steps {
            let t = Duration::from_micros(cost[pick.next()]);
            pick.ran(t);
        }
    }

    #[test]
    fn the_faster_team_runs_most_steps_and_a_change_is_followed() {
        let mut pick = ThreadPick::default();
        let stretch = (2 * TRIALS + RUN) * BLOCK;
        run(&mut pick, 3 * stretch, [1000, 1500]);
        let share = pick.steps[0] as f64 / (3 * stretch) as f64;
        assert!(share > 0.95, "one thread ran {share} of the steps");
        // The machine changes: the team becomes twice as fast.
        pick.steps = [0; 2];
        run(&mut pick, 3 * stretch, [1000, 500]);
        let share = pick.steps[1] as f64 / (3 * stretch) as f64;
        assert!(
            share > 0.9,
            "the team ran {share} of the steps after the change"
        );
    }

    #[test]
    fn a_measurement_alternates_the_teams_block_by_block() {
        let mut pick = ThreadPick::default();
        let mut teams = Vec::new();
        for _ in 0..2 * TRIALS * BLOCK {
            teams.push(pick.next());
            pick.ran(Duration::from_micros(100));
        }
        let blocks: Vec<usize> = teams.chunks(BLOCK as usize).map(|b| b[0]).collect();
        assert_eq!(blocks, [1, 0, 1, 0]);
        // A tie keeps the team of all threads.
        assert_eq!(pick.next(), 1);
    }
}
