//! docs/results/paper/readings.md: combinations of readings (docs/model.md §9) ranked by how many
//! observations of the paper's reference set each reproduces on the small model, with the arm
//! and limb angles, the tip evidence, the replicas' spread and the final frames.
//!
//! Run folders are named `<combination>_k<k>` (k = 0.5, 1, 2), replicas `<…>_k<k>_r<seed>`; a
//! combination counts when all three k ran.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::sweep_report::{facts, RunFacts};
use crate::band::tip::{records, summarize, TipSummary};
use crate::base::error::{Error, Result};
use crate::output::snapshots::last as last_snapshot;
use crate::render::{FrameStyle, Frames};

pub const KS: [&str; 3] = ["0.5", "1", "2"];

/// What one run measured, as the ranking reads it.
#[derive(Debug, Clone)]
pub struct RunMeasure {
    pub dir: PathBuf,
    /// γ of the first 48 non-seed compactions' arms (count-weighted over quadrants).
    pub arm_gamma: Option<f64>,
    /// Length-weighted mean γ of the band's limbs.
    pub limb_gamma: Option<f64>,
    pub limbs: usize,
    pub wall_turns: usize,
    /// Share of the front's single steps taken along a horizontal bond.
    pub front_horizontal: Option<f64>,
    pub onset_mpa: Option<f64>,
    pub boundary_first: bool,
    pub tip: TipSummary,
    pub compactions: u64,
}

pub fn measure(f: &RunFacts, dir: &Path) -> Result<RunMeasure> {
    let tips = records(&f.setup, &f.events);
    let b = &f.band;
    Ok(RunMeasure {
        dir: dir.to_path_buf(),
        arm_gamma: b.arms.first_48.arm_gamma_deg,
        limb_gamma: b.limbs.mean_gamma_deg,
        limbs: b.limbs.limbs.len(),
        wall_turns: b.limbs.turns.iter().filter(|t| t.at_wall).count(),
        front_horizontal: b.front_steps.share_horizontal,
        onset_mpa: b.central_onset.sigma_yy.map(|s| s * 1e-6),
        boundary_first: b.central_onset.boundary_first,
        tip: summarize(&f.setup, &tips),
        compactions: f
            .summary
            .get("compactions")
            .and_then(|v| v.as_u64())
            .unwrap_or(0),
    })
}

/// Mean and spread (half the range) of the values present.
pub fn mean_spread(v: &[Option<f64>]) -> Option<(f64, f64)> {
    let x: Vec<f64> = v.iter().flatten().copied().collect();
    if x.is_empty() {
        return None;
    }
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &y| {
            (a.min(y), b.max(y))
        });
    Some((mean, 0.5 * (hi - lo)))
}

fn fmt_ms(m: Option<(f64, f64)>, replicas: usize) -> String {
    match m {
        None => "—".into(),
        Some((a, s)) if replicas > 1 => format!("{a:.0}° ± {s:.0}"),
        Some((a, _)) => format!("{a:.0}°"),
    }
}

/// One observation of the reference set and whether a combination reproduces it.
#[derive(Debug, Clone)]
pub struct Verdict {
    pub name: &'static str,
    pub ok: bool,
    pub value: String,
}

/// The band angle a combination shows at one k: limbs where the band has them, else arms.
fn gamma(runs: &[RunMeasure]) -> Option<(f64, f64)> {
    mean_spread(
        &runs
            .iter()
            .map(|r| r.limb_gamma.or(r.arm_gamma))
            .collect::<Vec<_>>(),
    )
}

/// How many of [`judge`]'s verdicts are the band geometry, the paper's central result; the
/// rest are the secondary observations. The ranking is lexicographic: geometry first.
pub const GEOMETRY: usize = 3;

/// The six observations of the reference set (README table), judged on the runs of one
/// combination at k = 0.5, 1, 2 (replicas pooled): first the band geometry (straight at 0.5,
/// 45° arms and limbs at 2, k = 1 between), then the secondary observations.
pub fn judge(by_k: &[Vec<RunMeasure>; 3], bound: f64) -> Vec<Verdict> {
    let g: Vec<Option<(f64, f64)>> = by_k.iter().map(|r| gamma(r)).collect();
    let arm: Vec<Option<(f64, f64)>> = by_k
        .iter()
        .map(|r| mean_spread(&r.iter().map(|m| m.arm_gamma).collect::<Vec<_>>()))
        .collect();
    let mut v = Vec::new();
    // 1. Straight and perpendicular to σ1 at k = 0.5.
    let straight = g[0].is_some_and(|(m, _)| m >= 80.0) && arm[0].is_none_or(|(m, _)| m >= 70.0);
    v.push(Verdict {
        name: "straight at k = 0.5",
        ok: straight,
        value: format!(
            "limbs {}, arms {}",
            fmt_ms(g[0], by_k[0].len()),
            fmt_ms(arm[0], by_k[0].len())
        ),
    });
    // 2. 45° arms and limbs at k = 2 (replica means within 45 ± 10°).
    let turns: usize = by_k[2].iter().map(|r| r.wall_turns).sum();
    let limb2 = mean_spread(&by_k[2].iter().map(|m| m.limb_gamma).collect::<Vec<_>>());
    let in45 = |x: Option<(f64, f64)>| x.is_some_and(|(m, _)| (35.0..=55.0).contains(&m));
    let chevron = in45(limb2) && in45(arm[2]);
    v.push(Verdict {
        name: "45° arms and limbs at k = 2",
        ok: chevron,
        value: format!(
            "limbs {}, arms {}, turns at a wall {:.1} per run",
            fmt_ms(g[2], by_k[2].len()),
            fmt_ms(arm[2], by_k[2].len()),
            turns as f64 / by_k[2].len().max(1) as f64
        ),
    });
    // 3. k = 1 between them, apart from each by more than the replicas' spread (and 3°).
    let between = match (g[0], g[1], g[2]) {
        (Some((a, sa)), Some((b, sb)), Some((c, sc))) => {
            a - b > (sa + sb).max(3.0) && b - c > (sb + sc).max(3.0)
        }
        _ => false,
    };
    v.push(Verdict {
        name: "k = 1 between them",
        ok: between,
        value: format!("γ at k = 1: {}", fmt_ms(g[1], by_k[1].len())),
    });
    // 4. Boundary compactions before the central onset, at every k.
    let all: Vec<&RunMeasure> = by_k.iter().flatten().collect();
    let first = all.iter().filter(|r| r.boundary_first).count();
    v.push(Verdict {
        name: "boundary drops before the central onset",
        ok: first == all.len() && !all.is_empty(),
        value: format!("{first} of {} runs", all.len()),
    });
    // 5. Central onset near 28 MPa, nearly independent of k.
    let onset: Vec<Option<(f64, f64)>> = by_k
        .iter()
        .map(|r| mean_spread(&r.iter().map(|m| m.onset_mpa).collect::<Vec<_>>()))
        .collect();
    let means: Vec<f64> = onset.iter().flatten().map(|o| o.0).collect();
    let near = means.len() == 3 && means.iter().all(|m| (24.0..=32.0).contains(m)) && {
        let (lo, hi) = means
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        hi - lo <= 0.1 * hi
    };
    v.push(Verdict {
        name: "central onset ≈ 28 MPa, nearly independent of k",
        ok: near,
        value: means
            .iter()
            .map(|m| format!("{m:.1}"))
            .collect::<Vec<_>>()
            .join(" / ")
            + " MPa",
    });
    // 6. The trigger bond settles at or below Ff − ε·R0·Kn.
    let med: Vec<f64> = all.iter().filter_map(|r| r.tip.median_settled_fn).collect();
    let below = !med.is_empty() && med.iter().all(|&m| m <= bound);
    v.push(Verdict {
        name: "trigger bond after compaction ≤ 6.86 N",
        ok: below,
        value: if med.is_empty() {
            "not recorded".into()
        } else {
            format!(
                "median {:.2} N (bound {bound:.2} N)",
                med.iter().sum::<f64>() / med.len() as f64
            )
        },
    });
    v
}

/// Whether a combination's k = 2 angle holds when the settling time changes.
#[derive(Debug, Clone, PartialEq)]
pub enum Robustness {
    /// Within the replicas' spread plus 5° at 25 and at 100 substeps.
    Holds,
    /// Outside it at one of them: the substeps named.
    Fragile(Vec<u32>),
    /// Not run at 25 and 100 substeps.
    Untested,
}

impl Robustness {
    fn rank(&self) -> u8 {
        match self {
            Robustness::Holds => 2,
            Robustness::Untested => 1,
            Robustness::Fragile(_) => 0,
        }
    }

    fn describe(&self) -> String {
        match self {
            Robustness::Holds => "holds at 25 and 100 substeps".into(),
            Robustness::Fragile(n) => format!(
                "fragile: moves at {} substeps",
                n.iter()
                    .map(|x| x.to_string())
                    .collect::<Vec<_>>()
                    .join(" and ")
            ),
            Robustness::Untested => "not run at 25 and 100 substeps".into(),
        }
    }
}

/// The k = 2 angle of `base` at 25 and 100 substeps (runs `<base>_s25_k2`, `<base>_s100_k2`)
/// against its own at 50.
fn robustness(
    at50: &[RunMeasure],
    settling: &BTreeMap<String, Vec<(u32, Vec<RunMeasure>)>>,
    base: &str,
) -> Robustness {
    let Some((g50, s50)) = gamma(at50) else {
        return Robustness::Untested;
    };
    let Some(scan) = settling.get(base) else {
        return Robustness::Untested;
    };
    let mut fragile = Vec::new();
    for n in [25, 100] {
        let Some((_, rs)) = scan.iter().find(|(m, _)| *m == n) else {
            return Robustness::Untested;
        };
        match gamma(rs) {
            Some((g, s)) if (g - g50).abs() <= s.max(s50) + 5.0 => {}
            _ => fragile.push(n),
        }
    }
    if fragile.is_empty() {
        Robustness::Holds
    } else {
        Robustness::Fragile(fragile)
    }
}

/// Runs of each combination at k = 0.5, 1, 2 (replicas pooled).
pub type ByK = BTreeMap<String, [Vec<RunMeasure>; 3]>;

/// Combinations with their verdicts, best first.
pub type Ranked = Vec<(String, Vec<Verdict>)>;

/// The combinations judged and ranked, best first, with each one's settling robustness.
///
/// Lexicographic: band geometry first, then the secondary observations; within a tier a k = 2
/// angle that holds at 25 and 100 substeps (`settling`, by combination: its k = 2 runs at each
/// substep count) before an untested one, and that before a fragile one; ties by the size of
/// the k effect (γ at 0.5 minus γ at 2).
pub fn rank(
    runs: &ByK,
    settling: &BTreeMap<String, Vec<(u32, Vec<RunMeasure>)>>,
    bound: f64,
) -> (Ranked, BTreeMap<String, Robustness>) {
    let mut ranked: Ranked = runs
        .iter()
        .map(|(c, by_k)| (c.clone(), judge(by_k, bound)))
        .collect();
    let effect = |c: &str| {
        let by_k = &runs[c];
        match (gamma(&by_k[0]), gamma(&by_k[2])) {
            (Some(a), Some(b)) => a.0 - b.0,
            _ => f64::NEG_INFINITY,
        }
    };
    let robust: BTreeMap<String, Robustness> = runs
        .keys()
        .map(|c| (c.clone(), robustness(&runs[c][2], settling, c)))
        .collect();
    ranked.sort_by(|a, b| {
        geometry(&b.1)
            .cmp(&geometry(&a.1))
            .then(secondary(&b.1).cmp(&secondary(&a.1)))
            .then(robust[&b.0].rank().cmp(&robust[&a.0].rank()))
            .then(effect(&b.0).total_cmp(&effect(&a.0)))
    });
    (ranked, robust)
}

/// The run folders (those with a summary.json) of sweep folder `d`, sorted by name.
pub fn run_folders(d: &Path) -> Result<Vec<PathBuf>> {
    let mut runs: Vec<PathBuf> = std::fs::read_dir(d)
        .map_err(|source| Error::Read {
            what: "sweep folder",
            path: d.to_path_buf(),
            source,
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join(crate::output::summary::FILE).exists())
        .collect();
    runs.sort();
    Ok(runs)
}

/// Splits `<combination>_k<k>[_r<seed>]` into its parts.
pub fn parse_name(name: &str) -> Option<(String, usize, Option<u32>)> {
    // The replica suffix as the sweep names it.
    let rest = crate::output::folder::replica_base(name);
    let seed = name.get(rest.len() + 2..).and_then(|s| s.parse().ok());
    let (combo, k) = rest.rsplit_once("_k")?;
    let k = KS.iter().position(|x| *x == k)?;
    Some((combo.to_string(), k, seed))
}

/// Writes the report to `doc` (and final frames beside it in `readings/`) from the run folders
/// found in `dirs`.
pub fn write(dirs: &[PathBuf], doc: &Path, sweep_seconds: Option<f64>) -> Result<PathBuf> {
    let Found {
        mut runs,
        unperturbed,
        bound,
    } = find_runs(dirs)?;
    // Before the incomplete combinations go: a settling scan runs at k = 2 alone.
    let settling = settling_scan(&runs);
    runs.retain(|_, by_k| by_k.iter().all(|r| !r.is_empty()));
    if runs.is_empty() {
        return Err(Error::Flag {
            flag: "cbdem readings DIRS".into(),
            value: format!("{dirs:?}"),
            allowed: "sweep folders holding finished runs named <combination>_k0.5, _k1 and _k2 (a sweep of scenarios/search); none found, so no report was written".into(),
        });
    }
    let (ranked, robust) = rank(&runs, &settling, bound);

    let img_dir = doc.parent().unwrap_or(Path::new(".")).join("readings");
    std::fs::create_dir_all(&img_dir).map_err(|source| Error::Output {
        path: img_dir.clone(),
        source,
    })?;
    let mut md = introduction(ranked.len(), sweep_seconds);
    ranking_table(&mut md, &ranked, &robust);
    per_run_table(&mut md, &ranked, &runs);
    final_frames(&mut md, &ranked, &unperturbed, &img_dir)?;
    std::fs::write(doc, md).map_err(|source| Error::Output {
        path: doc.to_path_buf(),
        source,
    })?;
    Ok(doc.to_path_buf())
}

/// How many of a combination's geometry verdicts hold.
fn geometry(v: &[Verdict]) -> usize {
    v[..GEOMETRY].iter().filter(|x| x.ok).count()
}

/// How many of a combination's secondary verdicts hold.
fn secondary(v: &[Verdict]) -> usize {
    v[GEOMETRY..].iter().filter(|x| x.ok).count()
}

/// The finished runs of the sweep folders.
struct Found {
    runs: ByK,
    /// The run each combination and k shows its final frame from: the unperturbed one, else
    /// the first replica.
    unperturbed: BTreeMap<(String, usize), PathBuf>,
    /// Ff − ε·R0·Kn, the bound on the trigger bond's settled Fn, of the last run read.
    bound: f64,
}

fn find_runs(dirs: &[PathBuf]) -> Result<Found> {
    let mut runs: ByK = BTreeMap::new();
    let mut unperturbed: BTreeMap<(String, usize), PathBuf> = BTreeMap::new();
    let mut bound = f64::NAN;
    for d in dirs {
        for dir in run_folders(d)? {
            let name = dir.file_name().and_then(|n| n.to_str()).unwrap_or("");
            let Some((combo, k, seed)) = parse_name(name) else {
                continue;
            };
            // A run still going (or killed) has no final state to judge.
            if crate::output::summary::status(&dir).as_deref() == Some("running") {
                continue;
            }
            let f = facts(&dir)?;
            bound = f.setup.derived.ff - f.setup.derived.shrink * f.setup.derived.kn;
            if seed.is_none() || !unperturbed.contains_key(&(combo.clone(), k)) {
                unperturbed.insert((combo.clone(), k), dir.clone());
            }
            runs.entry(combo).or_default()[k].push(measure(&f, &dir)?);
        }
    }
    Ok(Found {
        runs,
        unperturbed,
        bound,
    })
}

/// `<combination>_s<N>` at k = 2 is the combination at N substeps (the settling scan).
fn settling_scan(runs: &ByK) -> BTreeMap<String, Vec<(u32, Vec<RunMeasure>)>> {
    let mut settling: BTreeMap<String, Vec<(u32, Vec<RunMeasure>)>> = BTreeMap::new();
    for (c, by_k) in runs {
        if let Some((base, n)) = c.rsplit_once("_s") {
            if let (Ok(n), false) = (n.parse::<u32>(), by_k[2].is_empty()) {
                settling
                    .entry(base.to_string())
                    .or_default()
                    .push((n, by_k[2].clone()));
            }
        }
    }
    settling
}

/// The title and what the report measured and how it ranks.
fn introduction(combinations: usize, sweep_seconds: Option<f64>) -> String {
    let mut md =
        String::from("# Which reading reproduces the paper? A search over combinations\n\n");
    let _ = write!(
        md,
        "{} combinations of readings (docs/model.md §9) × k = 0.5, 1, 2 on the small model (618 elements, four seeds in a \
         diamond, 18,000 compressive steps of 50 time steps, CPU f64), written by `cbdem readings`. The ranking is \
         lexicographic: first the band geometry, the paper's central result (judged on replica means: straight = limb \
         γ ≥ 80° and arm γ ≥ 70° at k = 0.5; chevron = arm γ and limb γ both within 45 ± 10° at k = 2; between = γ(1) \
         apart from γ(0.5) and from γ(2) by more than the replicas' spreads and 3°), then the secondary observations \
         (boundary first at every k; central onset within 24–32 MPa at every k and within 10 % across k; the trigger \
         bond's settled Fn at or below Ff − ε·R0·Kn), then, within a tier, whether the k = 2 angle holds within the \
         spread plus 5° at 25 and 100 substeps (runs `<combination>_s25_k2`, `_s100_k2`), then the size of the k \
         effect (criteria in `src/reports/readings_report.rs`). A combination that gets the angle but loses a \
         secondary observation ranks above one that keeps every secondary observation at 66°. Where a combination ran replicas (perturbations of \
         1e-6·d, `cbdem sweep --replicas`), angles are mean ± half the range.",
        combinations
    );
    if let Some(s) = sweep_seconds {
        let _ = write!(
            md,
            " Wall time of the sweeps: {s:.0} s on the 2-core development machine."
        );
    }
    md += "\n\nγ is the angle to σ1: 90° is a band perpendicular to σ1. *Limbs*: length-weighted mean γ of the band skeleton's straight limbs. \
           *Arms*: γ of the first 48 non-seed compactions about the seeds. *Front*: share of the front's single steps along a horizontal bond.\n\n";
    md
}

/// The ranking, one row per combination with its verdicts, and the first tier named.
fn ranking_table(md: &mut String, ranked: &Ranked, robust: &BTreeMap<String, Robustness>) {
    *md += "## Ranking\n\n| rank | combination | geometry | secondary | settling | ";
    for v in &ranked.first().map(|r| r.1.clone()).unwrap_or_default() {
        let _ = write!(md, "{} | ", v.name);
    }
    *md += "\n|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (n, (c, v)) in ranked.iter().enumerate() {
        let _ = write!(
            md,
            "| {} | `{c}` | {}/{GEOMETRY} | {}/{} | {} | ",
            n + 1,
            geometry(v),
            secondary(v),
            v.len() - GEOMETRY,
            robust[c].describe()
        );
        for x in v {
            let _ = write!(md, "{} {} | ", if x.ok { "✔" } else { "✘" }, x.value);
        }
        *md += "\n";
    }
    let first_tier: Vec<&str> = ranked
        .iter()
        .filter(|(_, v)| geometry(v) == GEOMETRY)
        .map(|(c, _)| c.as_str())
        .collect();
    if first_tier.is_empty() {
        *md += "\nNo combination reaches the first tier (all three geometry observations).\n";
    } else {
        let _ = writeln!(
            md,
            "\nFirst tier (all three geometry observations): {}.",
            first_tier.join(", ")
        );
    }
}

/// One row per combination and k, in ranking order, its replicas pooled.
fn per_run_table(md: &mut String, ranked: &Ranked, runs: &ByK) {
    *md += "\n## Angles, onset and tip per run\n\n| combination | k | runs | limbs γ | arms γ | limbs | turns at wall | front horizontal | central onset (MPa) | boundary first | trigger horizontal | runner-up within 5 % | both ends shrank | settled Fn (N) | compactions |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (c, _) in ranked {
        for (k, rs) in runs[c].iter().enumerate() {
            let n = rs.len();
            let avg =
                |f: &dyn Fn(&RunMeasure) -> f64| rs.iter().map(f).sum::<f64>() / n.max(1) as f64;
            let onset = mean_spread(&rs.iter().map(|r| r.onset_mpa).collect::<Vec<_>>());
            let _ = writeln!(
                md,
                "| `{c}` | {} | {n} | {} | {} | {:.1} | {:.1} | {} | {} | {}/{n} | {:.0} % | {:.0} % | {:.0} % | {} | {:.0} |",
                KS[k],
                fmt_ms(mean_spread(&rs.iter().map(|r| r.limb_gamma).collect::<Vec<_>>()), n),
                fmt_ms(mean_spread(&rs.iter().map(|r| r.arm_gamma).collect::<Vec<_>>()), n),
                avg(&|r| r.limbs as f64),
                avg(&|r| r.wall_turns as f64),
                mean_spread(&rs.iter().map(|r| r.front_horizontal).collect::<Vec<_>>())
                    .map_or("—".into(), |(m, _)| format!("{:.0} %", 100.0 * m)),
                onset.map_or("—".into(), |(m, s)| if n > 1 { format!("{m:.1} ± {s:.1}") } else { format!("{m:.1}") }),
                rs.iter().filter(|r| r.boundary_first).count(),
                100.0 * avg(&|r| r.tip.horizontal_share),
                100.0 * avg(&|r| r.tip.close_share),
                100.0 * avg(&|r| r.tip.both_ends_share),
                mean_spread(&rs.iter().map(|r| r.tip.median_settled_fn).collect::<Vec<_>>())
                    .map_or("—".into(), |(m, _)| format!("{m:.2}")),
                avg(&|r| r.compactions as f64),
            );
        }
    }
}

/// Each combination's final frames at k = 0.5, 1, 2, written to `img_dir` and linked. The
/// renderer opens at the first frame; where none opens, the report goes without pictures.
fn final_frames(
    md: &mut String,
    ranked: &Ranked,
    unperturbed: &BTreeMap<(String, usize), PathBuf>,
    img_dir: &Path,
) -> Result<()> {
    *md += "\n## Final frames (unperturbed run of each combination, k = 0.5 · 1 · 2)\n\n";
    let mut renderer: Option<Frames> = None;
    for (c, _) in ranked {
        let _ = writeln!(md, "`{c}`\n");
        for (k, k_name) in KS.iter().enumerate() {
            let Some(dir) = unperturbed.get(&(c.clone(), k)) else {
                continue;
            };
            let (_, snap) = last_snapshot(dir)?;
            if renderer.is_none() {
                let style = FrameStyle {
                    width: 600,
                    ..Default::default()
                };
                renderer = Frames::new(
                    &std::env::temp_dir().join("cbdem-readings-frames"),
                    snap.extent_mm,
                    style,
                    false,
                )
                .ok();
            }
            if let Some(fr) = &renderer {
                let rgb = fr.image(&snap)?;
                let l = crate::render::frame::Layout::new(600, snap.extent_mm);
                let name = format!("{c}_k{k_name}.png");
                crate::render::frame::write_png(
                    &img_dir.join(&name),
                    l.width,
                    l.height,
                    &rgb,
                    png::Compression::Best,
                )?;
                let _ = write!(md, "![{c} k = {k_name}](readings/{name}) ");
            }
        }
        *md += "\n\n";
    }
    Ok(())
}
