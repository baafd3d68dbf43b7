//! The paper's Fig. 6 from cbdem's own runs: the force-state paths (|Fs| against Fn) of the
//! bonds that compete at the band tip, and the σyy field around it.
//!
//! The tip is the element of the central onset ([`crate::band::onset::central_onset`]): the first
//! element of the seed-connected band past the seeds, A, that the load reaches once the seeds
//! have compacted (not one of the boundary compactions that come first). Its bonds to uncompacted neighbours are the paper's competitors: AC along the
//! rows (horizontal) and AB across them (±60°). The run is replayed on the CPU (the fast path
//! where the scene allows it, the reference otherwise, f64: bit for bit the run itself when
//! that ran on the CPU in f64) up to A's compaction, and each of A's bonds is sampled at the
//! end of every compressive step, where the default reading checks the cap.

use serde::Serialize;

use crate::backend::{engine, Backend, Precision};
use crate::band::onset::central_onset;
use crate::band::tip::records;
use crate::base::error::{Error, Result};
use crate::base::observe::Silent;
use crate::model::measure::element_stress;
use crate::model::records::Event;
use crate::model::records::Row;
use crate::model::setup::Setup;
use crate::model::state::State;

/// One bond of the tip element and its force state, compressive step by compressive step.
#[derive(Debug, Clone, Serialize)]
pub struct BondPath {
    pub bond: usize,
    /// The neighbour at the bond's other end.
    pub other: usize,
    /// Direction from A to the neighbour, degrees from +x (0 = right, 60 = up-right, …).
    pub direction_deg: f64,
    /// Along the rows (0° or 180°): the paper's AC; else across them (AB).
    pub horizontal: bool,
    /// The neighbour had compacted before A did (the bond leads back into the band).
    pub into_band: bool,
    /// The bond that triggered A's compaction.
    pub trigger: bool,
    /// (Fn, |Fs|) at the end of each compressive step of the window (N).
    pub path: Vec<[f64; 2]>,
    /// Cap ratio (Fn² + (|Fs|/k)²)/Ff² with A's Ff and k at A's compaction.
    pub r_at_compaction: f64,
}

/// The tip's force-state paths and the σyy field at A's compaction.
#[derive(Debug, Clone, Serialize)]
pub struct TipPaths {
    pub element: usize,
    /// Compressive step of A's compaction, and the first one of the window.
    pub compressive_step: u64,
    pub from_compressive_step: u64,
    pub ff: f64,
    /// A's cap aspect ratio (infinite for a cap on Fn alone).
    pub k: f64,
    pub fs0: f64,
    pub mu_p: f64,
    pub bonds: Vec<BondPath>,
    /// Element positions (mm, initial sites plus displacement), σyy (Pa, compression
    /// positive) and compaction counts at A's compaction.
    pub pos_mm: Vec<[f64; 2]>,
    pub sigma_yy: Vec<f64>,
    pub compactions: Vec<u32>,
    /// The decision A's compaction was, where it was one (`cbdem tip --decisions`): the two
    /// competing bonds are drawn bold and the cap at k* beside the run's.
    pub decision: Option<DecisionMark>,
}

/// The two bonds of a decision point and the k at which their order flips.
#[derive(Debug, Clone, Serialize)]
pub struct DecisionMark {
    pub winner_bond: usize,
    pub loser_bond: usize,
    pub k_star: Option<f64>,
}

/// Replays the run of `setup` (its stress–strain rows and events) to the compaction of
/// `element` (default: the central onset's element) and samples A's bonds.
pub fn tip_paths(
    setup: &Setup,
    rows: &[Row],
    events: &[Event],
    element: Option<usize>,
) -> Result<TipPaths> {
    let recs = records(setup, events);
    let element = element.or_else(|| central_onset(setup, rows, events).element);
    let rec = match element {
        Some(i) => recs.iter().find(|r| r.element == i),
        None => None,
    }
    .ok_or_else(|| Error::Invalid {
        field: "tip --element".into(),
        value: element.map_or("(first)".into(), |i| i.to_string()),
        allowed: "an element whose compaction has a tip record (a regular element away from the walls that compacted in this run); without --element, the run's central onset, which this run does not have".into(),
    })?;
    let a = rec.element;
    let cs_a = rec.compressive_step;
    // The whole history, from the unloaded lattice: the paper's paths start at the origin.
    let from = 1;
    let backend = if setup.scene.readings.twin_only().is_some() {
        Backend::CpuReference {
            precision: Precision::F64,
            threads: 1,
        }
    } else {
        Backend::Cpu {
            precision: Precision::F64,
            threads: 1,
        }
    };
    let mut eng = engine(setup, &backend, &Silent)?;
    eng.set_horizon(cs_a);
    let (start, adj) = setup.lattice.adjacency();
    let mine: Vec<(usize, usize)> = adj[start[a] as usize..start[a + 1] as usize]
        .iter()
        .map(|&e| {
            let b = (e >> 1) as usize;
            let [p, q] = setup.lattice.bonds[b];
            (b, if p as usize == a { q } else { p } as usize)
        })
        .collect();
    let mut paths = vec![Vec::new(); mine.len()];
    let mut scratch = Vec::new();
    let mut last: Option<State<f64>> = None;
    for cs in 1..=cs_a {
        eng.compressive_step(setup, cs, &mut scratch)?;
        scratch.clear();
        if cs >= from {
            let st = eng.state_f64();
            for (k, &(b, _)) in mine.iter().enumerate() {
                paths[k].push([st.bond[b].fn_, st.bond[b].fs.abs()]);
            }
            if cs == cs_a {
                last = Some(st);
            }
        }
    }
    let st = last.expect("the window ends at A's compaction");
    let model = setup.model::<f64>();
    let ff = model.elem_ff[a];
    let inv_k = crate::cpu::yield_check::inv_k(&model, &setup.switches, a);
    let first_step = |i: usize| {
        events
            .iter()
            .filter(|e| e.kind == crate::model::records::EventKind::Compaction && e.index == i)
            .map(|e| e.step)
            .min()
    };
    let pa = setup.lattice.pos[a];
    let bonds = mine
        .iter()
        .zip(paths)
        .map(|(&(b, other), path)| {
            let po = setup.lattice.pos[other];
            let dir = (po[1] - pa[1])
                .atan2(po[0] - pa[0])
                .to_degrees()
                .rem_euclid(360.0);
            let [fn_, fs] = *path.last().expect("a window of at least one step");
            BondPath {
                bond: b,
                other,
                direction_deg: dir,
                horizontal: (po[1] - pa[1]).abs() < 1e-3 * setup.lattice.d,
                into_band: first_step(other).is_some_and(|s| s < rec.step),
                trigger: rec.trigger_bond == Some(b),
                r_at_compaction: crate::cpu::yield_check::cap_q(fn_, fs, inv_k, &setup.switches)
                    / (ff * ff),
                path,
            }
        })
        .collect();
    let sigma = element_stress(setup, &st);
    Ok(TipPaths {
        element: a,
        compressive_step: cs_a,
        from_compressive_step: from,
        ff,
        k: if inv_k == 0.0 {
            f64::INFINITY
        } else {
            1.0 / inv_k
        },
        fs0: setup.derived.fs0,
        mu_p: setup.derived.mu_p,
        bonds,
        pos_mm: (0..setup.lattice.len())
            .map(|i| {
                let p = setup.lattice.pos[i];
                [(p[0] + st.kin[i].u[0]) * 1e3, (p[1] + st.kin[i].u[1]) * 1e3]
            })
            .collect(),
        sigma_yy: sigma.iter().map(|s| s[1]).collect(),
        compactions: st.flags.iter().map(|f| f.compactions).collect(),
        decision: None,
    })
}

impl TipPaths {
    /// A few lines for the terminal: each bond's orientation, end state and cap ratio.
    pub fn describe(&self) -> String {
        let mut t = format!(
            "tip element {} compacts at compressive step {} (Ff {:.2} N, k {}); its bonds at that step:\n",
            self.element, self.compressive_step, self.ff, self.k
        );
        for b in &self.bonds {
            let [fn_, fs] = *b.path.last().expect("non-empty path");
            t += &format!(
                "  {:>5.0}° {:<10} to {:>4}{}: Fn {:7.2} N  |Fs| {:6.2} N  |Fs|/Fn {:5.2}  r {:.3}{}\n",
                b.direction_deg,
                if b.horizontal { "horizontal" } else { "inclined" },
                b.other,
                if b.into_band { " (compacted)" } else { "" },
                fn_,
                fs,
                if fn_ > 0.0 { fs / fn_ } else { f64::NAN },
                b.r_at_compaction,
                if b.trigger { "  ← trigger" } else { "" }
            );
        }
        t
    }
}
