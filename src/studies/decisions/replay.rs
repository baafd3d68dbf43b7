//! The run replayed on the CPU reference in float64, one time step at a time, keeping what the
//! events cannot: every compressive contact of each compacting element as the cap check read
//! it, the front's next candidates and when they cross their caps, and the band's mirror
//! symmetry as it grows.
//!
//! The twin is the fast path bit for bit, so for a run made on the CPU in float64 the replay
//! is the run itself; [`Replay::diverged_at`] says where its events part from the run's own
//! (a GPU or float32 run: the decisions are then the replay's, a float64 twin of it).

use crate::base::error::{Error, Result};
use crate::cpu::engine::CpuEngine;
use crate::engine::{log_events, step_ctx};
use crate::model::records::{Event, EventKind, Row, StepCounts};
use crate::model::setup::Setup;
use crate::model::state::{status, Model, State, WALL_EVENT};

use super::contest::{Contact, ContactKind};

/// The contacts of one compaction, at the time step it happened.
#[derive(Debug, Clone)]
pub struct Capture {
    pub step: u64,
    pub compressive_step: u64,
    pub element: usize,
    /// Which compaction of the element (1, 2, …).
    pub number: u32,
    /// The trigger's and the runner-up's codes, as the kernel recorded them.
    pub trigger: u32,
    pub runner: u32,
    /// 1/k of the element (0: k = ∞).
    pub inv_k: f64,
    pub contacts: Vec<Contact>,
}

impl Capture {
    pub fn contact(&self, code: u32) -> Option<&Contact> {
        self.contacts.iter().find(|c| c.code == code)
    }
}

/// One of the three front candidates watched after a regular compaction.
#[derive(Debug, Clone)]
pub struct Candidate {
    /// The compaction that set the watch (an index into [`Replay::captures`]).
    pub after: usize,
    /// 1, 2, 3: its place by cap ratio at that time step.
    pub rank: usize,
    pub element: usize,
    /// Its largest r and that contact's Fn at the watch's time step.
    pub r: f64,
    pub fn_: f64,
    /// (Fn of rank 1 − this Fn)/Fn of rank 1.
    pub fn_gap: f64,
    /// Time steps from the watch to its largest r reaching 1 (None: the next regular
    /// compaction elsewhere came first).
    pub crossed_after: Option<u64>,
}

/// Mirror asymmetry of the compaction field: Σ|c_i − c_mirror(i)| / (2·Σ c_i), 0 for a
/// mirror-symmetric field, 1 where no compaction has a compacted mirror image.
#[derive(Debug, Clone, Copy)]
pub struct Symmetry {
    pub compressive_step: u64,
    pub compactions: u64,
    /// About the middle row (None where the rows cannot mirror: an even row count).
    pub up_down: Option<f64>,
    /// About the vertical centre line.
    pub left_right: f64,
}

pub struct Replay {
    pub captures: Vec<Capture>,
    pub candidates: Vec<Candidate>,
    pub symmetry: Vec<Symmetry>,
    /// The replay's own events.
    pub events: Vec<Event>,
    /// The first compaction (time step, element) where the replay's events differ from the
    /// run's, if they do.
    pub diverged_at: Option<(u64, usize)>,
}

/// Compressive steps between two symmetry samples.
const SYMMETRY_EVERY: u64 = 100;

/// The element across the middle row from `i`, where rows r and R − 1 − r have the same length.
pub fn up_down_mirror(setup: &Setup, i: usize) -> Option<usize> {
    let lat = &setup.lattice;
    let [row, col] = lat.row_col[i];
    let rows = lat.row_col.iter().map(|rc| rc[0]).max().unwrap_or(0) as usize + 1;
    let m = rows - 1 - row as usize;
    (lat.row_len(m) == lat.row_len(row as usize)).then(|| lat.index(m, col as usize))
}

/// Mirror asymmetry of a compaction field (see [`Symmetry`]); None for an empty one.
pub fn asymmetry(counts: &[u32], mirror: &dyn Fn(usize) -> Option<usize>) -> Option<f64> {
    let total: u64 = counts.iter().map(|&c| c as u64).sum();
    if total == 0 {
        return None;
    }
    let mut diff = 0u64;
    for (i, &c) in counts.iter().enumerate() {
        diff += (c as i64 - counts[mirror(i)?] as i64).unsigned_abs();
    }
    Some(diff as f64 / (2 * total) as f64)
}

/// Which readings the replay can read the cap's inputs of.
fn refuse(setup: &Setup) -> Result<()> {
    let sw = &setup.switches;
    let why = if sw.cap_quasi_static {
        Some("cap_check = \"quasi_static\" (its compactions come from host-side settling loops, not from a time step's cap check)")
    } else if sw.wall_elements && sw.cap_on_walls {
        Some("wall_stiffness = \"wall_elements\" with the cap on walls (the wall elements' forces the cap read are not kept in the state)")
    } else if sw.shrink_one_end || sw.shrink_front_end {
        Some("shrink = \"more_loaded_end\" or \"front_end\" (which end may shrink depends on both ends' states, which the counterfactual does not re-judge)")
    } else if !sw.cap {
        Some("a scene without the cap (nothing compacts)")
    } else {
        None
    };
    match why {
        Some(w) => Err(Error::Invalid {
            field: "tip --decisions".into(),
            value: setup.scene.name.clone(),
            allowed: format!("a run whose cap is checked in its time steps; not {w}"),
        }),
        None => Ok(()),
    }
}

/// The contacts of element `i` as its cap check read them in the time step just done.
fn contacts_of(
    setup: &Setup,
    model: &Model<f64>,
    st: &State<f64>,
    i: usize,
    compacted_before: &dyn Fn(usize) -> bool,
) -> Vec<Contact> {
    let sw = &setup.switches;
    let lat = &setup.lattice;
    let ff = model.elem_ff[i];
    let mut out = Vec::new();
    for &e in &model.adj[model.adj_start[i] as usize..model.adj_start[i + 1] as usize] {
        let b = (e >> 1) as usize;
        let f = st.bond[b];
        if f.fn_ <= 0.0 {
            continue;
        }
        let j = model.bond_ends[b][(1 - (e & 1)) as usize] as usize;
        let state = st.bond_status[b] & status::STATE_MASK;
        let intact = state == status::INTACT;
        let kind = if compacted_before(j) {
            ContactKind::CompactedPartner
        } else if intact {
            ContactKind::Intact
        } else {
            ContactKind::Broken
        };
        let ff_c = if sw.cap_weaker_end {
            ff.min(model.elem_ff[j])
        } else {
            ff
        };
        let (pi, pj) = (lat.pos[i], lat.pos[j]);
        out.push(Contact {
            code: 1 + b as u32,
            partner: Some(j),
            direction_deg: (pj[1] - pi[1])
                .atan2(pj[0] - pi[0])
                .to_degrees()
                .rem_euclid(360.0),
            kind,
            fn_: f.fn_,
            fs: if sw.cap_pre_slide { f.fs_elastic } else { f.fs }.abs(),
            ff: ff_c,
            eligible: !sw.intact_trigger || intact,
        });
    }
    if sw.cap_on_walls {
        const NORMAL: [f64; 4] = [180.0, 0.0, 270.0, 90.0];
        for (w, &fw) in st.contacts[i].wall.iter().enumerate() {
            if fw > 0.0 {
                out.push(Contact {
                    code: WALL_EVENT | w as u32,
                    partner: None,
                    direction_deg: NORMAL[w],
                    kind: ContactKind::Wall,
                    fn_: fw,
                    fs: 0.0,
                    ff,
                    eligible: true,
                });
            }
        }
    }
    out
}

/// 1/k of element i in float64.
fn inv_k_of(setup: &Setup, model: &Model<f64>, i: usize) -> f64 {
    crate::cpu::yield_check::inv_k(model, &setup.switches, i)
}

/// The largest eligible r of element i now, and that contact's Fn.
fn best_r(setup: &Setup, model: &Model<f64>, st: &State<f64>, i: usize) -> (f64, f64) {
    let inv_k = inv_k_of(setup, model, i);
    contacts_of(setup, model, st, i, &|_| false)
        .iter()
        .filter(|c| c.eligible)
        .map(|c| (c.r(inv_k), c.fn_))
        .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a })
}

/// Replays `setup` over the compressive steps of `rows`, comparing its compactions with
/// `events` (the run's own).
pub fn replay(setup: &Setup, rows: &[Row], events: &[Event]) -> Result<Replay> {
    refuse(setup)?;
    // A servo's walls follow the rows measured as the run goes; stress_strain.csv keeps only
    // every `output.every`-th row, so the path is recorded afresh from the replay's own
    // measurements, as the loading driver does.
    setup.replay_servo(&[]);
    let last = rows.last().map_or(0, |r| r.compressive_step);
    let mut eng = CpuEngine::<f64>::new(setup, 1);
    let sw = setup.switches;
    let substeps = setup.scene.loading.substeps;
    let gaps = setup.lattice.wall_gaps();
    let regular = |i: usize| !setup.seeds[i] && !gaps[i].contains(&0.0);
    // The front's candidates: regular elements away from the walls with a compacted
    // neighbour, one per mirror orbit (a symmetric run has four equal images of each).
    let lat = &setup.lattice;
    let away = |i: usize| !setup.near_wall(i, super::contest::WALL_ZONE);
    let orbit = |i: usize| {
        let lr = lat.mirror(i);
        let ud = up_down_mirror(setup, i);
        let lrud = ud.map(|m| lat.mirror(m));
        [Some(i), Some(lr), ud, lrud]
            .into_iter()
            .flatten()
            .min()
            .unwrap_or(i)
    };
    let (nstart, nlist) = lat.adjacency();
    let neighbours = |i: usize| {
        nlist[nstart[i] as usize..nstart[i + 1] as usize]
            .iter()
            .map(move |&e| {
                let [p, q] = lat.bonds[(e >> 1) as usize];
                (if p as usize == i { q } else { p }) as usize
            })
    };
    let mut out = Replay {
        captures: Vec::new(),
        candidates: Vec::new(),
        symmetry: Vec::new(),
        events: Vec::new(),
        diverged_at: None,
    };
    // Indices into out.candidates still watched.
    let mut watching: Vec<usize> = Vec::new();
    for cs in 1..=last {
        let disp = setup.wall_disp(cs);
        for s in 0..substeps {
            let step = eng.steps + 1;
            let before = out.events.len();
            let ctx = step_ctx::<f64>(setup, cs, s).1;
            {
                let ev = &mut out.events;
                let mut log = |_: u32, counts: StepCounts, st: &mut State<f64>| {
                    log_events(setup, st, step, disp, counts, ev)
                };
                eng.exec
                    .run_steps(&eng.model, &sw, &mut eng.state, 1, &|_| ctx, &mut log);
            }
            eng.steps += 1;
            let (model, st) = (&eng.model, &eng.state);
            let mut new_regular = false;
            for e in &out.events[before..] {
                if e.kind != EventKind::Compaction {
                    continue;
                }
                let i = e.index;
                let now = |j: usize| {
                    let f = st.flags[j];
                    f.compactions - u32::from(f.event != 0) > 0
                };
                out.captures.push(Capture {
                    step,
                    compressive_step: cs,
                    element: i,
                    number: e.number,
                    trigger: e.trigger,
                    runner: e.runner,
                    inv_k: inv_k_of(setup, model, i),
                    contacts: contacts_of(setup, model, st, i, &now),
                });
                new_regular |= regular(i) && e.wall.is_none();
            }
            // The watched candidates: crossed now, or overtaken by a compaction elsewhere.
            if ctx.check_cap {
                watching.retain(|&n| {
                    let c = &mut out.candidates[n];
                    let crossed = st.flags[c.element].event != 0
                        || best_r(setup, model, st, c.element).0 >= 1.0;
                    if crossed {
                        c.crossed_after = Some(step - out.captures[c.after].step);
                    }
                    !crossed && !new_regular
                });
            }
            if new_regular {
                watching.clear();
                let after = out.captures.len() - 1;
                let mut cands: Vec<(usize, f64, f64)> = (0..setup.lattice.len())
                    .filter(|&j| {
                        regular(j)
                            && away(j)
                            && orbit(j) == j
                            && st.flags[j].compactions == 0
                            && neighbours(j).any(|n| st.flags[n].compactions > 0)
                    })
                    .map(|j| {
                        let (r, f) = best_r(setup, model, st, j);
                        (j, r, f)
                    })
                    .collect();
                cands.sort_by(|a, b| b.1.total_cmp(&a.1));
                let fn1 = cands.first().map_or(f64::NAN, |c| c.2);
                for (rank, &(j, r, f)) in cands.iter().take(3).enumerate() {
                    watching.push(out.candidates.len());
                    out.candidates.push(Candidate {
                        after,
                        rank: rank + 1,
                        element: j,
                        r,
                        fn_: f,
                        fn_gap: (fn1 - f) / fn1,
                        crossed_after: None,
                    });
                }
            }
        }
        setup.record_servo(&crate::model::measure::measure(setup, &eng.state, cs));
        if cs % SYMMETRY_EVERY == 0 || cs == last {
            let counts: Vec<u32> = eng.state.flags.iter().map(|f| f.compactions).collect();
            out.symmetry.push(Symmetry {
                compressive_step: cs,
                compactions: counts.iter().map(|&c| c as u64).sum(),
                up_down: asymmetry(&counts, &|i| up_down_mirror(setup, i)),
                left_right: asymmetry(&counts, &|i| Some(setup.lattice.mirror(i))).unwrap_or(0.0),
            });
        }
    }
    let theirs = events.iter().filter(|e| e.kind == EventKind::Compaction);
    let mine = out
        .events
        .iter()
        .filter(|e| e.kind == EventKind::Compaction);
    out.diverged_at = theirs
        .zip(mine)
        .find(|(a, b)| (a.step, a.index, a.trigger) != (b.step, b.index, b.trigger))
        .map(|(a, _)| (a.step, a.index));
    if out.diverged_at.is_none() {
        // One list is a prefix of the other: the first compaction past the shorter one.
        let compactions = |v: &[Event]| -> Vec<(u64, usize)> {
            v.iter()
                .filter(|e| e.kind == EventKind::Compaction)
                .map(|e| (e.step, e.index))
                .collect()
        };
        let (a, b) = (compactions(events), compactions(&out.events));
        let (short, long) = if a.len() < b.len() { (a, b) } else { (b, a) };
        out.diverged_at = long.get(short.len()).copied();
    }
    Ok(out)
}
