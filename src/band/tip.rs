//! The band tip, compaction by compaction: which bond triggered, how close its rival was, which
//! ends shrank, what the bond carried once the compaction had settled, and how large the
//! avalanche was. `cbdem tip RUN_DIR` prints the distributions; tip.csv holds the records.
//!
//! This is the evidence for the paper's story at the tip (shared in docs/model.md): after a
//! compaction the load moves to the neighbours, and the cap's shape decides whether the bond
//! along the band (horizontal, AC) or the inclined one (AB) reaches the cap first.

use std::fmt::Write as _;

use serde::Serialize;

use crate::model::records::{Event, EventKind};
use crate::model::setup::Setup;
use crate::model::state::WALL_EVENT;

/// The orientation of a contact in the lattice: σ1 is vertical, so a horizontal bond lies
/// along a straight band and an inclined one (±60°) steps across rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Orientation {
    Horizontal,
    Inclined,
    Wall,
    None,
}

impl Orientation {
    pub fn name(self) -> &'static str {
        match self {
            Orientation::Horizontal => "horizontal",
            Orientation::Inclined => "inclined",
            Orientation::Wall => "wall",
            Orientation::None => "",
        }
    }
}

/// One compaction of a regular element (not a seed, not at a wall, not through a wall).
#[derive(Debug, Clone, Serialize)]
pub struct TipRecord {
    pub step: u64,
    pub compressive_step: u64,
    pub element: usize,
    pub number: u32,
    pub trigger_bond: Option<usize>,
    pub orientation: Orientation,
    /// (Fn² + (|Fs|/k)²)/Ff² of the trigger, from the element's own k and Ff.
    pub r: f64,
    pub runner_orientation: Orientation,
    pub runner_r: f64,
    /// Both ends of the trigger bond compacted through it in the same time step.
    pub both_ends: bool,
    /// The trigger bond's other end had compacted before: the load came from the band.
    pub from_band: bool,
    /// Fn of the trigger bond at the end of its compressive step (N); NaN where not recorded.
    pub settled_fn: f64,
    /// Compactions (all elements) in the same compressive step.
    pub avalanche: usize,
    pub sigma_yy: f64,
}

fn orientation(setup: &Setup, code: u32) -> Orientation {
    if code == 0 {
        return Orientation::None;
    }
    if code & WALL_EVENT != 0 {
        return Orientation::Wall;
    }
    let [i, j] = setup.lattice.bonds[(code - 1) as usize];
    let (a, b) = (setup.lattice.pos[i as usize], setup.lattice.pos[j as usize]);
    if (b[1] - a[1]).abs() < 1e-3 * setup.lattice.d {
        Orientation::Horizontal
    } else {
        Orientation::Inclined
    }
}

/// The tip records of a run's events.
pub fn records(setup: &Setup, events: &[Event]) -> Vec<TipRecord> {
    let model = setup.model::<f64>();
    let gaps = setup.lattice.wall_gaps();
    let substeps = setup.scene.loading.substeps as u64;
    let compactions: Vec<&Event> = events
        .iter()
        .filter(|e| e.kind == EventKind::Compaction)
        .collect();
    let mut per_cs = std::collections::HashMap::<u64, usize>::new();
    for e in &compactions {
        *per_cs.entry(e.step.div_ceil(substeps)).or_default() += 1;
    }
    // (time step, element, trigger contact) of every compaction, to find a bond's other end.
    let through: std::collections::HashSet<(u64, usize, u32)> = compactions
        .iter()
        .map(|e| (e.step, e.index, e.trigger))
        .collect();
    let mut first = vec![u64::MAX; setup.lattice.len()];
    for e in &compactions {
        first[e.index] = first[e.index].min(e.step);
    }
    let mut out = Vec::new();
    for e in compactions {
        let i = e.index;
        if setup.seeds[i] || gaps[i].contains(&0.0) || e.wall.is_some() {
            continue;
        }
        let ff = model.elem_ff[i];
        let sw = &setup.switches;
        let inv_k = crate::cpu::yield_check::inv_k(&model, sw, i);
        let r = crate::cpu::yield_check::cap_q(e.fn_, e.fs, inv_k, sw) / (ff * ff);
        let trigger_bond = Event::bond_of(e.trigger);
        let other = trigger_bond.map(|b| {
            let [p, q] = setup.lattice.bonds[b];
            (if p as usize == i { q } else { p }) as usize
        });
        let both_ends = other.is_some_and(|j| through.contains(&(e.step, j, e.trigger)));
        let from_band = other.is_some_and(|j| first[j] < e.step);
        let cs = e.step.div_ceil(substeps);
        out.push(TipRecord {
            step: e.step,
            compressive_step: cs,
            element: i,
            number: e.number,
            trigger_bond,
            orientation: orientation(setup, e.trigger),
            r,
            runner_orientation: orientation(setup, e.runner),
            runner_r: e.runner_r,
            both_ends,
            from_band,
            settled_fn: e.settled_fn,
            avalanche: per_cs.get(&cs).copied().unwrap_or(0),
            sigma_yy: e.sigma_yy,
        });
    }
    out
}

/// tip.csv: one line per record.
pub fn csv(records: &[TipRecord]) -> String {
    let mut s = String::from(
        "time_step,compressive_step,element,compaction_number,trigger_bond,orientation,r,runner_orientation,runner_r,both_ends,from_band,settled_fn_n,avalanche,sigma_yy_pa\n",
    );
    for t in records {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{:.6},{},{:.6},{},{},{},{},{:.6e}",
            t.step,
            t.compressive_step,
            t.element,
            t.number,
            t.trigger_bond.map_or(String::new(), |b| b.to_string()),
            t.orientation.name(),
            t.r,
            t.runner_orientation.name(),
            t.runner_r,
            t.both_ends,
            t.from_band,
            if t.settled_fn.is_nan() {
                String::new()
            } else {
                format!("{:.6}", t.settled_fn)
            },
            t.avalanche,
            t.sigma_yy
        );
    }
    s
}

/// The distributions `cbdem tip` prints and the readings report quotes.
#[derive(Debug, Clone, Serialize, Default)]
pub struct TipSummary {
    pub compactions: usize,
    /// Share of regular compactions triggered by a horizontal bond (along a straight band).
    pub horizontal_share: f64,
    pub inclined_share: f64,
    /// Median r of the trigger and of the runner-up.
    pub median_r: f64,
    pub median_runner_r: f64,
    /// Median of (r − runner r)/r: how far ahead the winner was.
    pub median_margin: f64,
    /// Share where the runner-up was within 5 % of the trigger: a close race.
    pub close_share: f64,
    /// Share where the runner-up had the other orientation than the trigger.
    pub rival_other_orientation_share: f64,
    /// Share where both ends of the trigger bond shrank in the same time step.
    pub both_ends_share: f64,
    /// Share whose trigger bond leads to an element compacted before: load moved from the band.
    pub from_band_share: f64,
    /// Median settled Fn of the trigger bond (N) and the share at or below Ff − ε·R0·Kn.
    pub median_settled_fn: Option<f64>,
    pub settled_below_share: Option<f64>,
    /// Ff − ε·R0·Kn (N): what one shrinking end leaves of a bond at its cap (6.86 N here).
    pub settled_bound: f64,
    /// Median and largest avalanche (compactions in one compressive step).
    pub median_avalanche: usize,
    pub max_avalanche: usize,
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

pub fn summarize(setup: &Setup, records: &[TipRecord]) -> TipSummary {
    let n = records.len();
    let share = |f: &dyn Fn(&TipRecord) -> bool| {
        records.iter().filter(|t| f(t)).count() as f64 / n.max(1) as f64
    };
    let settled: Vec<f64> = records
        .iter()
        .map(|t| t.settled_fn)
        .filter(|x| !x.is_nan())
        .collect();
    let bound = setup.derived.ff - setup.derived.shrink * setup.derived.kn;
    let mut av: Vec<usize> = records.iter().map(|t| t.avalanche).collect();
    av.sort_unstable();
    TipSummary {
        compactions: n,
        horizontal_share: share(&|t| t.orientation == Orientation::Horizontal),
        inclined_share: share(&|t| t.orientation == Orientation::Inclined),
        median_r: median(records.iter().map(|t| t.r).collect()),
        median_runner_r: median(records.iter().map(|t| t.runner_r).collect()),
        median_margin: median(records.iter().map(|t| (t.r - t.runner_r) / t.r).collect()),
        close_share: share(&|t| (t.r - t.runner_r).abs() <= 0.05 * t.r),
        rival_other_orientation_share: share(&|t| {
            t.runner_orientation != Orientation::None && t.runner_orientation != t.orientation
        }),
        both_ends_share: share(&|t| t.both_ends),
        from_band_share: share(&|t| t.from_band),
        median_settled_fn: (!settled.is_empty()).then(|| median(settled.clone())),
        settled_below_share: (!settled.is_empty())
            .then(|| settled.iter().filter(|&&x| x <= bound).count() as f64 / settled.len() as f64),
        settled_bound: bound,
        median_avalanche: av.get(av.len() / 2).copied().unwrap_or(0),
        max_avalanche: av.last().copied().unwrap_or(0),
    }
}

/// The distributions as text, for `cbdem tip`.
pub fn describe(s: &TipSummary, records: &[TipRecord]) -> String {
    let mut t = String::new();
    let _ = writeln!(t, "regular-element compactions: {}", s.compactions);
    let _ = writeln!(
        t,
        "trigger bond: horizontal {:.0} %, inclined {:.0} %",
        100.0 * s.horizontal_share,
        100.0 * s.inclined_share
    );
    let _ = writeln!(
        t,
        "cap ratio r: trigger median {:.3}, runner-up median {:.3}; winner ahead by a median {:.1} %; runner-up within 5 % in {:.0} %, of the other orientation in {:.0} %",
        s.median_r,
        s.median_runner_r,
        100.0 * s.median_margin,
        100.0 * s.close_share,
        100.0 * s.rival_other_orientation_share
    );
    for (o, name) in [
        (Orientation::Horizontal, "horizontal"),
        (Orientation::Inclined, "inclined"),
    ] {
        let rs: Vec<&TipRecord> = records.iter().filter(|r| r.orientation == o).collect();
        if rs.is_empty() {
            continue;
        }
        let rivals = rs
            .iter()
            .filter(|r| r.runner_orientation != Orientation::None && r.runner_orientation != o)
            .count();
        let _ = writeln!(
            t,
            "  {name} triggers: {}, median r {:.3}, median runner-up r {:.3}, rival of the other orientation {:.0} %",
            rs.len(),
            median(rs.iter().map(|r| r.r).collect()),
            median(rs.iter().map(|r| r.runner_r).collect()),
            100.0 * rivals as f64 / rs.len() as f64
        );
    }
    let _ = writeln!(
        t,
        "both ends of the trigger bond shrank: {:.0} %; trigger bond leads to an element compacted before (load from the band): {:.0} %",
        100.0 * s.both_ends_share,
        100.0 * s.from_band_share
    );
    match (s.median_settled_fn, s.settled_below_share) {
        (Some(m), Some(b)) => {
            let _ = writeln!(
                t,
                "trigger bond's Fn once settled: median {m:.2} N; at or below Ff − ε·R0·Kn = {:.2} N in {:.0} %",
                s.settled_bound,
                100.0 * b
            );
        }
        _ => {
            let _ = writeln!(
                t,
                "trigger bond's Fn once settled: not recorded in this run's events.csv (the GPU backend works batches ahead and does not record it)"
            );
        }
    }
    let _ = writeln!(
        t,
        "avalanche (compactions per compressive step): median {}, largest {}",
        s.median_avalanche, s.max_avalanche
    );
    t
}
