//! What the replay's captures say: the decision points and their k\*, which contact would have
//! won at other ks from the same force state, the trigger mix, the front's races, the band's
//! symmetry and its avalanche and restart phases.

use serde::Serialize;

use crate::band::arms::{arm_set, arms, first_compactions, seed_centre};
use crate::band::onset::central_onset;
use crate::model::records::{Event, EventKind, Row};
use crate::model::setup::Setup;

use super::contest::{inv, is_decision, k_star, winner, Contact, ContactKind, K_SET};
use super::replay::{Replay, Symmetry};

/// Where in the band a compaction happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Region {
    /// Up to the central onset's compressive step (the seeds apart).
    Onset,
    /// Later, more than [`WALL_ZONE`] element diameters from every wall.
    MidBand,
    /// Within [`WALL_ZONE`] diameters of a wall, or through a wall.
    Wall,
}

impl Region {
    pub fn name(self) -> &'static str {
        match self {
            Region::Onset => "onset",
            Region::MidBand => "mid_band",
            Region::Wall => "wall",
        }
    }
}

pub use super::contest::WALL_ZONE;

/// A pause longer than this (compressive steps without a first compaction of a regular
/// element) ends the avalanche; what comes after is the restart.
pub const PAUSE: u64 = 200;

/// One decision point.
#[derive(Debug, Clone, Serialize)]
pub struct Decision {
    pub step: u64,
    pub compressive_step: u64,
    pub element: usize,
    /// The least of the element and its mirror images (left–right, up–down, both): a run
    /// that keeps the lattice's symmetry takes each decision four times, once per image.
    pub orbit: usize,
    pub row: u32,
    pub column: u32,
    pub number: u32,
    pub region: Region,
    pub winner: Contact,
    pub loser: Contact,
    /// Cap ratios at the run's own k.
    pub r_winner: f64,
    pub r_loser: f64,
    pub k_star: Option<f64>,
}

/// One compaction's winners at each k of [`K_SET`] from its own force state.
#[derive(Debug, Clone, Serialize)]
pub struct Counterfactual {
    pub step: u64,
    pub element: usize,
    pub region: Region,
    /// The contact that triggered it in the run.
    pub trigger: String,
    /// The winning contact's label at each k (empty: no eligible contact).
    pub winners: Vec<String>,
    pub decided_by_k: bool,
}

#[derive(Debug, Clone, Serialize, Default)]
pub struct Shares {
    pub compactions: usize,
    pub decided_by_k: usize,
}

/// Triggers or runners-up of one kind, with their |Fs|/Fn histogram.
#[derive(Debug, Clone, Serialize)]
pub struct Mix {
    pub kind: ContactKind,
    pub triggers: usize,
    pub runners: usize,
    /// Counts of |Fs|/Fn in [`SHEAR_BINS`] (the last bin open), triggers then runners-up.
    pub trigger_hist: Vec<usize>,
    pub runner_hist: Vec<usize>,
}

/// Bin edges of |Fs|/Fn; μp = 0.396 is the friction line.
pub const SHEAR_BINS: [f64; 8] = [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4];

/// k\* histogram edges.
pub const K_BINS: [f64; 8] = [0.0, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0];

#[derive(Debug, Clone, Serialize)]
pub struct RaceRank {
    pub rank: usize,
    pub watched: usize,
    pub crossed: usize,
    pub median_steps_to_cross: Option<f64>,
    pub median_fn_gap: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Phase {
    pub name: &'static str,
    pub compactions: usize,
    pub from_compressive_step: Option<u64>,
    pub to_compressive_step: Option<u64>,
    pub gamma_deg: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct SymmetryPoint {
    pub compressive_step: u64,
    pub compactions: u64,
    pub up_down: Option<f64>,
    pub left_right: f64,
}

impl From<&Symmetry> for SymmetryPoint {
    fn from(s: &Symmetry) -> SymmetryPoint {
        SymmetryPoint {
            compressive_step: s.compressive_step,
            compactions: s.compactions,
            up_down: s.up_down,
            left_right: s.left_right,
        }
    }
}

/// Everything `cbdem tip --decisions` reports (decisions.json).
#[derive(Debug, Clone, Serialize)]
pub struct Study {
    pub scene: String,
    pub k_label: String,
    pub compactions: usize,
    pub decisions: Vec<Decision>,
    pub counterfactual: Vec<Counterfactual>,
    /// Per region (onset, mid-band, wall): compactions and those decided by k.
    pub onset: Shares,
    pub mid_band: Shares,
    pub wall: Shares,
    /// k\* of the decision points in [`K_BINS`] (last bin open), and those with no flip.
    pub k_star_hist: Vec<usize>,
    pub no_flip: usize,
    pub mix: Vec<Mix>,
    pub race: Vec<RaceRank>,
    /// Share of watches where rank 1 crossed before ranks 2 and 3.
    pub rank1_first_share: Option<f64>,
    pub phases: Vec<Phase>,
    /// Quadrants with three or more of the first 24 regular compactions.
    pub arms_at_onset: usize,
    pub symmetry: Vec<SymmetryPoint>,
    pub central_onset_compressive_step: Option<u64>,
    pub diverged_at: Option<(u64, usize)>,
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    v.sort_by(f64::total_cmp);
    (!v.is_empty()).then(|| v[v.len() / 2])
}

fn bin(edges: &[f64], x: f64) -> usize {
    edges.iter().rposition(|&e| x >= e).unwrap_or(0)
}

/// The region of element i's compaction at compressive step `cs`.
fn region(setup: &Setup, i: usize, cs: u64, through_wall: bool, onset: Option<u64>) -> Region {
    if through_wall || setup.near_wall(i, WALL_ZONE) {
        Region::Wall
    } else if onset.is_some_and(|o| cs <= o) {
        Region::Onset
    } else {
        Region::MidBand
    }
}

pub fn study(setup: &Setup, rows: &[Row], events: &[Event], replay: &Replay) -> Study {
    let onset = central_onset(setup, rows, events).compressive_step;
    let mut decisions = Vec::new();
    let mut counterfactual = Vec::new();
    let (mut on, mut mid, mut wall) = (Shares::default(), Shares::default(), Shares::default());
    let kinds = [
        ContactKind::Intact,
        ContactKind::Broken,
        ContactKind::CompactedPartner,
        ContactKind::Wall,
    ];
    let mut mix: Vec<Mix> = kinds
        .iter()
        .map(|&kind| Mix {
            kind,
            triggers: 0,
            runners: 0,
            trigger_hist: vec![0; SHEAR_BINS.len()],
            runner_hist: vec![0; SHEAR_BINS.len()],
        })
        .collect();
    let mut k_star_hist = vec![0; K_BINS.len()];
    let mut no_flip = 0;
    let mut compactions = 0;
    for c in &replay.captures {
        let i = c.element;
        if setup.seeds[i] {
            continue;
        }
        compactions += 1;
        let trigger = c.contact(c.trigger);
        let reg = region(
            setup,
            i,
            c.compressive_step,
            trigger.is_some_and(|t| t.partner.is_none()),
            onset,
        );
        let wins: Vec<Option<&Contact>> = K_SET
            .iter()
            .map(|&k| winner(&c.contacts, inv(k)).map(|n| &c.contacts[n]))
            .collect();
        let decided = wins
            .iter()
            .any(|w| w.map(|c| c.code) != wins[0].map(|c| c.code));
        let sh = match reg {
            Region::Onset => &mut on,
            Region::MidBand => &mut mid,
            Region::Wall => &mut wall,
        };
        sh.compactions += 1;
        sh.decided_by_k += usize::from(decided);
        counterfactual.push(Counterfactual {
            step: c.step,
            element: i,
            region: reg,
            trigger: trigger.map_or(String::new(), |t| t.label()),
            winners: wins
                .iter()
                .map(|w| w.map_or(String::new(), |c| c.label()))
                .collect(),
            decided_by_k: decided,
        });
        let runner = c.contact(c.runner);
        for (contact, is_trigger) in [(trigger, true), (runner, false)] {
            if let Some(t) = contact {
                let m = mix
                    .iter_mut()
                    .find(|m| m.kind == t.kind)
                    .expect("every kind");
                let b = bin(&SHEAR_BINS, t.shear_ratio());
                if is_trigger {
                    m.triggers += 1;
                    m.trigger_hist[b] += 1;
                } else {
                    m.runners += 1;
                    m.runner_hist[b] += 1;
                }
            }
        }
        if let (Some(t), Some(r)) = (trigger, runner) {
            if is_decision(t, r, c.inv_k) {
                let ks = k_star(t, r);
                match ks {
                    Some(k) => k_star_hist[bin(&K_BINS, k)] += 1,
                    None => no_flip += 1,
                }
                let [row, column] = setup.lattice.row_col[i];
                decisions.push(Decision {
                    step: c.step,
                    compressive_step: c.compressive_step,
                    element: i,
                    orbit: orbit(setup, i),
                    row,
                    column,
                    number: c.number,
                    region: reg,
                    winner: *t,
                    loser: *r,
                    r_winner: t.r(c.inv_k),
                    r_loser: r.r(c.inv_k),
                    k_star: ks,
                });
            }
        }
    }
    let race = (1..=3)
        .map(|rank| {
            let w: Vec<_> = replay
                .candidates
                .iter()
                .filter(|c| c.rank == rank)
                .collect();
            RaceRank {
                rank,
                watched: w.len(),
                crossed: w.iter().filter(|c| c.crossed_after.is_some()).count(),
                median_steps_to_cross: median(
                    w.iter()
                        .filter_map(|c| c.crossed_after.map(|s| s as f64))
                        .collect(),
                ),
                median_fn_gap: median(
                    w.iter()
                        .map(|c| c.fn_gap)
                        .filter(|g| g.is_finite())
                        .collect(),
                ),
            }
        })
        .collect();
    let mut first_wins = 0;
    let mut watches = 0;
    for ch in replay.candidates.chunk_by(|a, b| a.after == b.after) {
        let best = ch
            .iter()
            .filter_map(|c| c.crossed_after.map(|s| (s, c.rank)))
            .min();
        if let Some((_, rank)) = best {
            watches += 1;
            first_wins += usize::from(rank == 1);
        }
    }
    Study {
        scene: setup.scene.name.clone(),
        k_label: setup.scene.cap.k_label(),
        compactions,
        decisions,
        counterfactual,
        onset: on,
        mid_band: mid,
        wall,
        k_star_hist,
        no_flip,
        mix,
        race,
        rank1_first_share: (watches > 0).then(|| first_wins as f64 / watches as f64),
        phases: phases(setup, events, onset),
        arms_at_onset: {
            let a = arms(setup, events).first_24;
            [a.upper_left, a.upper_right, a.lower_left, a.lower_right]
                .iter()
                .filter(|q| q.count >= 3)
                .count()
        },
        symmetry: replay.symmetry.iter().map(SymmetryPoint::from).collect(),
        central_onset_compressive_step: onset,
        diverged_at: replay.diverged_at,
    }
}

/// The least of element i and its mirror images.
pub fn orbit(setup: &Setup, i: usize) -> usize {
    let lat = &setup.lattice;
    let ud = super::replay::up_down_mirror(setup, i);
    [Some(i), Some(lat.mirror(i)), ud, ud.map(|m| lat.mirror(m))]
        .into_iter()
        .flatten()
        .min()
        .unwrap_or(i)
}

/// The avalanche (from the central onset to the first pause of more than [`PAUSE`] compressive
/// steps between first compactions of regular elements) and the restart (the rest), with γ
/// of each from its points about the seeds.
fn phases(setup: &Setup, events: &[Event], onset: Option<u64>) -> Vec<Phase> {
    let substeps = setup.scene.loading.substeps as u64;
    let mut first_cs = vec![u64::MAX; setup.lattice.len()];
    for e in events {
        if e.kind == EventKind::Compaction && e.index < first_cs.len() {
            first_cs[e.index] = first_cs[e.index].min(e.step.div_ceil(substeps));
        }
    }
    let order: Vec<(usize, u64)> = first_compactions(setup, events)
        .into_iter()
        .map(|i| (i, first_cs[i]))
        .filter(|&(_, cs)| onset.is_none_or(|o| cs >= o))
        .collect();
    let split = order
        .windows(2)
        .position(|w| w[1].1 - w[0].1 > PAUSE)
        .map_or(order.len(), |p| p + 1);
    let centre = seed_centre(setup);
    let d = setup.lattice.d * 1e3;
    let phase = |name, part: &[(usize, u64)]| {
        let pts: Vec<[f64; 2]> = part
            .iter()
            .map(|&(i, _)| setup.lattice.pos[i].map(|v| v * 1e3))
            .collect();
        Phase {
            name,
            compactions: part.len(),
            from_compressive_step: part.first().map(|p| p.1),
            to_compressive_step: part.last().map(|p| p.1),
            gamma_deg: arm_set(&pts, centre, d).arm_gamma_deg,
        }
    };
    vec![
        phase("avalanche", &order[..split]),
        phase("restart", &order[split..]),
    ]
}
