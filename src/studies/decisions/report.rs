//! decisions.csv, counterfactual_k.csv and the lines `cbdem tip --decisions` prints.

use std::fmt::Write as _;

use super::contest::{Contact, K_SET, R_GAP, SHEAR_GAP};
use super::study::{Study, K_BINS, PAUSE, SHEAR_BINS, WALL_ZONE};

fn contact_cols(c: &Contact, r: f64) -> String {
    format!(
        "{},{:.1},{},{:.4},{:.4},{:.4},{:.5}",
        c.partner.map_or("wall".to_string(), |p| p.to_string()),
        c.direction_deg,
        c.kind.name(),
        c.fn_,
        c.fs,
        c.shear_ratio(),
        r
    )
}

/// decisions.csv: one line per decision point.
pub fn decisions_csv(s: &Study) -> String {
    let side = |w: &str| {
        format!("{w}_partner,{w}_direction_deg,{w}_kind,{w}_fn_n,{w}_fs_n,{w}_fs_over_fn,{w}_r")
    };
    let mut t = format!(
        "time_step,compressive_step,element,row,column,compaction_number,region,{},{},k_star\n",
        side("winner"),
        side("loser")
    );
    for d in &s.decisions {
        let _ = writeln!(
            t,
            "{},{},{},{},{},{},{},{},{},{}",
            d.step,
            d.compressive_step,
            d.element,
            d.row,
            d.column,
            d.number,
            d.region.name(),
            contact_cols(&d.winner, d.r_winner),
            contact_cols(&d.loser, d.r_loser),
            d.k_star.map_or(String::new(), |k| format!("{k:.4}"))
        );
    }
    t
}

fn k_name(k: f64) -> String {
    if k.is_finite() {
        k.to_string()
    } else {
        "inf".into()
    }
}

/// counterfactual_k.csv: each compaction's winner at each k of the set.
pub fn counterfactual_csv(s: &Study) -> String {
    let mut t = String::from("time_step,element,region,trigger,");
    for k in K_SET {
        let _ = write!(t, "winner_k{},", k_name(k));
    }
    t += "decided_by_k\n";
    for c in &s.counterfactual {
        let _ = write!(
            t,
            "{},{},{},{},",
            c.step,
            c.element,
            c.region.name(),
            c.trigger
        );
        for w in &c.winners {
            let _ = write!(t, "{w},");
        }
        let _ = writeln!(t, "{}", c.decided_by_k);
    }
    t
}

fn pct(a: usize, b: usize) -> String {
    if b == 0 {
        "—".into()
    } else {
        format!("{:.0} %", 100.0 * a as f64 / b as f64)
    }
}

fn bins(edges: &[f64]) -> Vec<String> {
    edges
        .iter()
        .enumerate()
        .map(|(n, e)| match edges.get(n + 1) {
            Some(h) => format!("{e}–{h}"),
            None => format!("≥{e}"),
        })
        .collect()
}

/// What `cbdem tip --decisions` prints.
pub fn describe(s: &Study) -> String {
    let mut t = String::new();
    if let Some((step, i)) = s.diverged_at {
        let _ = writeln!(
            t,
            "note: the CPU f64 replay parts from the run's events at time step {step} (element {i}): the run was not a CPU f64 run; the decisions below are the replay's"
        );
    }
    let _ = writeln!(
        t,
        "decision points (trigger and runner-up to different partners, within {:.0} % in cap ratio, |Fs|/Fn apart by more than {SHEAR_GAP}): {} of {} non-seed compactions",
        100.0 * R_GAP,
        s.decisions.len(),
        s.compactions
    );
    for d in s.decisions.iter().take(12) {
        let _ = writeln!(
            t,
            "  step {:>7} (cs {:>5}) element {:>4} (row {}, col {}) {:<8}: won {} Fn {:.2} |Fs| {:.2} (|Fs|/Fn {:.3}, r {:.3}) over {} Fn {:.2} |Fs| {:.2} (|Fs|/Fn {:.3}, r {:.3}); k* {}",
            d.step,
            d.compressive_step,
            d.element,
            d.row,
            d.column,
            d.region.name(),
            d.winner.label(),
            d.winner.fn_,
            d.winner.fs,
            d.winner.shear_ratio(),
            d.r_winner,
            d.loser.label(),
            d.loser.fn_,
            d.loser.fs,
            d.loser.shear_ratio(),
            d.r_loser,
            d.k_star.map_or("none (one leads at every k)".into(), |k| format!("{k:.3}"))
        );
    }
    if s.decisions.len() > 12 {
        let _ = writeln!(t, "  … {} more in decisions.csv", s.decisions.len() - 12);
    }
    let _ = write!(t, "k* of the decision points:");
    for (b, n) in bins(&K_BINS).iter().zip(&s.k_star_hist) {
        let _ = write!(t, " {b}: {n};");
    }
    let _ = writeln!(t, " no flip: {}", s.no_flip);
    let _ = writeln!(
        t,
        "decided by k (the winner from the same force state differs somewhere in k = 0.5, 0.75, 1, 1.5, 2, ∞): onset {} of {} ({}), mid-band {} of {} ({}), within {WALL_ZONE} d of a wall {} of {} ({})",
        s.onset.decided_by_k,
        s.onset.compactions,
        pct(s.onset.decided_by_k, s.onset.compactions),
        s.mid_band.decided_by_k,
        s.mid_band.compactions,
        pct(s.mid_band.decided_by_k, s.mid_band.compactions),
        s.wall.decided_by_k,
        s.wall.compactions,
        pct(s.wall.decided_by_k, s.wall.compactions),
    );
    let _ = writeln!(
        t,
        "trigger mix (|Fs|/Fn bins {}):",
        bins(&SHEAR_BINS).join(", ")
    );
    for m in &s.mix {
        if m.triggers + m.runners == 0 {
            continue;
        }
        let h = |v: &[usize]| {
            v.iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join("/")
        };
        let _ = writeln!(
            t,
            "  {:<17} triggers {:>4} [{}], runners-up {:>4} [{}]",
            m.kind.name(),
            m.triggers,
            h(&m.trigger_hist),
            m.runners,
            h(&m.runner_hist)
        );
    }
    let _ = write!(
        t,
        "race (the three front elements nearest their caps after each compaction):"
    );
    for r in &s.race {
        let _ = write!(
            t,
            " #{} crossed {} of {} (median {} time steps, Fn gap to #1 {});",
            r.rank,
            r.crossed,
            r.watched,
            r.median_steps_to_cross
                .map_or("—".into(), |m| format!("{m:.0}")),
            r.median_fn_gap
                .map_or("—".into(), |g| format!("{:.1} %", 100.0 * g))
        );
    }
    let _ = writeln!(
        t,
        " #1 crossed first in {}",
        s.rank1_first_share
            .map_or("—".into(), |x| format!("{:.0} %", 100.0 * x))
    );
    for p in &s.phases {
        let _ = writeln!(
            t,
            "{} (split at the first pause over {PAUSE} compressive steps): {} first compactions, compressive steps {}–{}, γ {}",
            p.name,
            p.compactions,
            p.from_compressive_step.map_or("—".into(), |c| c.to_string()),
            p.to_compressive_step.map_or("—".into(), |c| c.to_string()),
            p.gamma_deg.map_or("—".into(), |g| format!("{g:.0}°"))
        );
    }
    let _ = writeln!(
        t,
        "arms at onset (quadrants with ≥ 3 of the first 24): {}",
        s.arms_at_onset
    );
    let pick: Vec<_> = {
        let n = s.symmetry.len();
        [0, n / 4, n / 2, 3 * n / 4, n.saturating_sub(1)]
            .iter()
            .filter_map(|&k| s.symmetry.get(k))
            .filter(|p| p.compactions > 0)
            .collect()
    };
    let _ = write!(
        t,
        "asymmetry (0 mirror-symmetric, 1 none), up–down / left–right:"
    );
    for p in pick {
        let _ = write!(
            t,
            " cs {}: {} / {:.3};",
            p.compressive_step,
            p.up_down.map_or("—".into(), |u| format!("{u:.3}")),
            p.left_right
        );
    }
    t.push('\n');
    t
}
