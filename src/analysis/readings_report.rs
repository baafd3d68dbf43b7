//! docs/paper/readings.md: the small model at k = 0.5 and k = 2 under each reading of MODEL §9,
//! whether k changes the band's direction, and the force states at the band tip that say why.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::sweep_report::{facts, gamma_label, last_snapshot, read_events, RunFacts};
use crate::engine::EventKind;
use crate::error::{Error, Result};
use crate::render::{FrameStyle, Frames};

/// Force state of the contacts that triggered the compactions of regular elements.
#[derive(Debug, Clone, Default)]
pub struct TipForces {
    pub events: usize,
    pub median_fn: f64,
    pub median_fs: f64,
    /// Median and largest |Fs|/Fn.
    pub median_ratio: f64,
    pub max_ratio: f64,
    /// Mean share of the shear term in the cap, (|Fs|/k)² / (Fn² + (|Fs|/k)²).
    pub shear_share: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

pub fn tip_forces(f: &RunFacts, dir: &Path) -> Result<TipForces> {
    let events = read_events(dir)?;
    let k = f.setup.scene.cap.k;
    let inv_k = if k.is_finite() { 1.0 / k } else { 0.0 };
    let ev: Vec<(f64, f64)> = events
        .iter()
        .filter(|e| e.kind == EventKind::Compaction && !f.setup.seeds[e.index] && e.wall.is_none())
        .map(|e| (e.fn_, e.fs))
        .collect();
    let share: Vec<f64> = ev
        .iter()
        .map(|(n, s)| {
            let t = (s * inv_k).powi(2);
            t / (n * n + t)
        })
        .collect();
    Ok(TipForces {
        events: ev.len(),
        median_fn: median(ev.iter().map(|e| e.0).collect()),
        median_fs: median(ev.iter().map(|e| e.1).collect()),
        median_ratio: median(ev.iter().map(|e| e.1 / e.0).collect()),
        max_ratio: ev.iter().map(|e| e.1 / e.0).fold(0.0, f64::max),
        shear_share: share.iter().sum::<f64>() / share.len().max(1) as f64,
    })
}

/// The longest segment's γ, and whether the band has an inclined segment (γ < 75°, ≥ 5 mm).
fn direction(f: &RunFacts) -> (f64, bool) {
    let segs = &f.band.band.segments;
    let main = segs
        .iter()
        .max_by(|a, b| a.length_mm.total_cmp(&b.length_mm))
        .map_or(f64::NAN, |s| s.gamma_deg);
    (
        main,
        segs.iter()
            .any(|s| s.gamma_deg < 75.0 && s.length_mm >= 5.0),
    )
}

/// Does k change the direction between the two runs? A verdict with its reason.
pub fn verdict(a: &RunFacts, b: &RunFacts) -> (bool, String) {
    let (ga, ia) = direction(a);
    let (gb, ib) = direction(b);
    if (ga - gb).abs() > 5.0 {
        (
            true,
            format!("main segment γ {ga:.0}° at k = 0.5 against {gb:.0}° at k = 2"),
        )
    } else if ia != ib {
        (
            true,
            format!(
                "main segments both at γ ≈ {ga:.0}°, but only k = {} has an inclined segment (γ < 75°, ≥ 5 mm)",
                if ia { "0.5" } else { "2" }
            ),
        )
    } else {
        (
            false,
            format!(
                "main segments at γ {ga:.0}° and {gb:.0}°, {}",
                if ia {
                    "both with inclined segments"
                } else {
                    "neither with an inclined segment"
                }
            ),
        )
    }
}

/// Writes the report to `doc` (and 800-px final frames beside it in `readings/`) from run
/// folders `out/<reading>_k0.5` and `out/<reading>_k2`.
pub fn write(
    out: &Path,
    readings: &[String],
    doc: &Path,
    sweep_seconds: Option<f64>,
) -> Result<PathBuf> {
    let img_dir = doc.parent().unwrap_or(Path::new(".")).join("readings");
    std::fs::create_dir_all(&img_dir).map_err(|source| Error::Output {
        path: img_dir.clone(),
        source,
    })?;
    let mut md = String::from("# Readings of MODEL §9: does k change the band's direction?\n\n");
    md += "The small model (618 elements, four central seeds, 18,000 compressive steps of 50 time steps) at k = 0.5 and k = 2, \
           under each reading of MODEL §9 changed one at a time from the defaults (and one combination), run with \
           `cbdem sweep scenarios/readings --out out/readings` on the CPU (f64, one scene per core) and written by \
           `cbdem readings out/readings --doc docs/paper/readings.md`.";
    if let Some(s) = sweep_seconds {
        let _ = write!(
            md,
            " Sweep wall time {s:.0} s on the 2-core development machine."
        );
    }
    md += "\n\nγ is each band segment's angle to σ1 (90° = perpendicular to σ1), longest first. Onset: σyy at the first compaction of a regular interior element.\n\n";
    md += "| reading | k | γ of each segment | thickness | onset σyy (MPa) | compactions | k changes direction? |\n|---|---|---|---|---|---|---|\n";
    let mut tips = String::from(
        "\n## Force states at the band tip\n\nFn and |Fs| of the contact that triggered each compaction of a regular element (events.csv), \
         and the share of the shear term (|Fs|/k)² in the cap Fn² + (|Fs|/k)² = Ff². Where |Fs| is small against Fn, \
         the cap is reached near its apex on the Fn axis, where its shape — k — barely matters.\n\n\
         | reading | k | compactions | median Fn (N) | median \\|Fs\\| (N) | median \\|Fs\\|/Fn | max \\|Fs\\|/Fn | mean shear share |\n|---|---|---|---|---|---|---|---|\n",
    );
    let mut frames_md = String::from("\n## Final frames\n\n");
    let mut changes = Vec::new();
    let mut same = Vec::new();
    let mut renderer: Option<Frames> = None;
    for r in readings {
        let dirs = [out.join(format!("{r}_k0.5")), out.join(format!("{r}_k2"))];
        let (a, b) = match (facts(&dirs[0]), facts(&dirs[1])) {
            (Ok(a), Ok(b)) => (a, b),
            (Err(e), _) | (_, Err(e)) => {
                let _ = writeln!(md, "| {r} | — | run missing: {e} ||||");
                continue;
            }
        };
        let (changed, why) = verdict(&a, &b);
        if changed { &mut changes } else { &mut same }.push(format!("`{r}` ({why})"));
        for (f, dir, k) in [(&a, &dirs[0], "0.5"), (&b, &dirs[1], "2")] {
            let _ = writeln!(
                md,
                "| {r} | {k} | {} | {:.1} | {} | {} | {} |",
                gamma_label(&f.band),
                f.band.band.mean_thickness,
                f.band
                    .onset_sigma_yy
                    .map_or("—".into(), |s| format!("{:.1}", s * 1e-6)),
                f.summary
                    .get("compactions")
                    .and_then(|v| v.as_u64())
                    .unwrap_or(0),
                if k == "0.5" {
                    if changed {
                        "yes"
                    } else {
                        "no"
                    }
                } else {
                    ""
                },
            );
            let t = tip_forces(f, dir)?;
            let _ = writeln!(
                tips,
                "| {r} | {k} | {} | {:.2} | {:.2} | {:.3} | {:.3} | {:.4} |",
                t.events, t.median_fn, t.median_fs, t.median_ratio, t.max_ratio, t.shear_share
            );
            let (_, snap) = last_snapshot(dir)?;
            if renderer.is_none() {
                let style = FrameStyle {
                    width: 800,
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
                let l = crate::render::frame::Layout::new(800, snap.extent_mm);
                let name = format!("{}.png", f.name);
                crate::render::frame::write_png(
                    &img_dir.join(&name),
                    l.width,
                    l.height,
                    &rgb,
                    png::Compression::Best,
                )?;
                let _ = writeln!(
                    frames_md,
                    "`{}`\n\n![{}](readings/{name})\n",
                    f.name, f.name
                );
            }
        }
    }
    md += "\n**k changes the band's direction** under: ";
    md += &if changes.is_empty() {
        "none of these readings".to_string()
    } else {
        changes.join("; ")
    };
    md += ".\n\n**k does not change the direction** under: ";
    md += &if same.is_empty() {
        "none of these readings".to_string()
    } else {
        same.join("; ")
    };
    md += ".\n";
    md += &tips;
    md += &frames_md;
    std::fs::write(doc, md).map_err(|source| Error::Output {
        path: doc.to_path_buf(),
        source,
    })?;
    Ok(doc.to_path_buf())
}
