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
/// Blocks run on the chosen team after a measurement (unless [`SLOWER`] ends them early): a
/// measurement's blocks on the slower team then cost about TRIALS·(r − 1)/(2·TRIALS + RUN) of
/// the run's time where that team is r× slower: 1.5 % at r = 2.
const RUN: u32 = 128;
/// Where the loser measured at least [`FAR`]× slower and the same team won the last
/// measurement too, the stretch doubles, up to this. Beside a busy process the two-thread team
/// of the small model measured 6.8× slower than one thread (2026-12-22), and re-measuring it
/// every RUN blocks cost 10 % of the run; at MAX_RUN that is about 1 %.
const MAX_RUN: u32 = 8 * RUN;
/// The loser's slowness, against the winner, from which re-measuring costs enough to space
/// the measurements out.
const FAR: f64 = 2.0;
/// Where the teams measured closer than [`FAR`], a block of the winner's this much slower
/// than its measured best starts a measurement at once. Idle on the VM the two-thread team
/// swings from 1.4× faster to 1.5× slower than one thread within a run; a winner measured
/// when it was fast is left as soon as it is not. Where they measured [`FAR`] apart or more,
/// the watch is [`FAR`]× the winner's best instead, so that a long stretch still ends as soon
/// as its winner loses its lead (a team that loses cores to a neighbour mid-stretch).
const SLOWER: f64 = 1.5;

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
    /// The last measurement's winner, the length of the stretch it earned, and the block time
    /// past which the stretch ends early.
    winner: Option<usize>,
    run: u32,
    watch: Option<Duration>,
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
            winner: None,
            run: RUN,
            watch: None,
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
        let took_block = self.block;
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
                let best = self.best.map(|b| b.unwrap_or(Duration::MAX));
                self.team = if best[0] < best[1] { 0 } else { 1 };
                let (won, lost) = (best[self.team], best[1 - self.team]);
                let far = lost.as_secs_f64() >= FAR * won.as_secs_f64();
                self.run = if far && self.winner == Some(self.team) {
                    (2 * self.run).min(MAX_RUN)
                } else {
                    RUN
                };
                // (A team with no block measured counts as Duration::MAX, which has no 1.5×.)
                let margin = if far { FAR } else { SLOWER };
                self.watch = Duration::try_from_secs_f64(won.as_secs_f64() * margin).ok();
                self.winner = Some(self.team);
                self.measuring = false;
                self.blocks = self.run;
            }
        } else if self.blocks == 0 || self.watch.is_some_and(|w| took_block > w) {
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
        // The machine changes: the team becomes twice as fast. At 1.5× the teams are not far
        // apart, so the stretch stayed at RUN blocks and the change is seen within it
        // (measured share: 0.985; a pick that never re-measures gives 0).
        pick.steps = [0; 2];
        let after = 3 * stretch;
        run(&mut pick, after, [1000, 500]);
        let share = pick.steps[1] as f64 / after as f64;
        assert!(
            share > 0.9,
            "the team ran {share} of the steps after the change"
        );
    }

    #[test]
    fn a_winner_that_slows_down_is_left_at_once() {
        let mut pick = ThreadPick::default();
        // The team 1.25× faster, then, in the middle of its stretch, 1.25× slower.
        run(&mut pick, (2 * TRIALS + 10) * BLOCK, [1000, 800]);
        assert_eq!((pick.next(), pick.measuring), (1, false));
        pick.steps = [0; 2];
        run(&mut pick, RUN * BLOCK, [1000, 1250]);
        let share = pick.steps[0] as f64 / (RUN * BLOCK) as f64;
        // Measured: 0.977 (one slow block, then a measurement); without the watch the team
        // runs the rest of its stretch, 118 of these 128 blocks, and this share is about 0.
        assert!(
            share > 0.9,
            "one thread ran {share} of the steps after the slow-down"
        );
    }

    #[test]
    fn a_far_ahead_winner_that_falls_behind_is_left_within_its_stretch() {
        let mut pick = ThreadPick::default();
        // The team 4× faster for long enough that its stretch has grown to MAX_RUN.
        run(&mut pick, 8 * MAX_RUN * BLOCK, [1000, 250]);
        assert_eq!((pick.next(), pick.run), (1, MAX_RUN));
        // Then 10× slower than it was: 2.5× slower than one thread.
        pick.steps = [0; 2];
        let after = MAX_RUN * BLOCK;
        run(&mut pick, after, [1000, 2500]);
        let share = pick.steps[0] as f64 / after as f64;
        // Measured: 0.991; with no watch on a far-ahead winner (the previous rule) it is
        // 0.080: the team runs out its stretch of MAX_RUN blocks.
        assert!(
            share > 0.9,
            "one thread ran {share} of the steps after the fall"
        );
    }

    #[test]
    fn a_lasting_winner_is_measured_less_and_less_often() {
        let mut pick = ThreadPick::default();
        // The team 6.8× slower, as beside a busy process (src/fast/pick.rs, MAX_RUN).
        let steps = 20 * MAX_RUN * BLOCK;
        run(&mut pick, steps, [1000, 6800]);
        assert_eq!(pick.run, MAX_RUN);
        let time = pick.steps[0] as f64 * 1000.0 + pick.steps[1] as f64 * 6800.0;
        let overhead = time / (steps as f64 * 1000.0) - 1.0;
        // Measured: 1.30 % (the first measurements, at shorter stretches, included). At a
        // fixed stretch of RUN blocks it is 8.8 %, which this bound must refuse.
        assert!(
            overhead < 0.02,
            "the measurements cost {overhead} of the run"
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
