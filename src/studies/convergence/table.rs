//! The study's tables: the terminal line, the markdown table, convergence.csv (written and read
//! back for `--report-only`) and the observed order in dt.

use std::fmt::Write as _;
use std::path::Path;

use super::ConvRun;
use crate::base::error::{Error, Result};

/// What convergence.csv is called in error messages.
const TABLE: &str = "convergence table";

/// Slope of log(σyy elastic error) against log(dt) over a series (the observed order in dt).
/// Runs at the reference's own dt are left out: their distance is round-off, not dt error.
pub fn order(runs: &[ConvRun], series: &str) -> Option<f64> {
    let dt_ref = runs.iter().map(|r| r.dt).fold(f64::INFINITY, f64::min);
    let pts: Vec<(f64, f64)> = runs
        .iter()
        .filter(|r| r.series == series && r.sigma_l2_elastic > 0.0 && r.dt > dt_ref * 1.000001)
        .map(|r| (r.dt.ln(), r.sigma_l2_elastic.ln()))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let num: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let den: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    Some(num / den)
}

/// One run as a line of terminal output.
pub fn line(r: &ConvRun) -> String {
    format!(
        "{:<34} dt {:.2e} s ×{:>3}: {:7.1} s, σyy L2 elastic {:.2e}, whole {:.2e}, RMS u {:.2e}, first regular compaction {}, overlap {:.3}, asymmetry {:.1e}",
        r.label,
        r.dt,
        r.substeps,
        r.wall_s,
        r.sigma_l2_elastic,
        r.sigma_l2,
        r.rms_u,
        r.first_regular.map_or("—".into(), |c| c.to_string()),
        r.overlap,
        r.asymmetry
    )
}

pub fn table(runs: &[ConvRun]) -> String {
    let mut s = String::from(
        "| run | dt (s) | substeps | wall time (s) | σyy L2, elastic | σyy L2, whole run | RMS u error | first regular compaction (Δ compressive steps) | compacted-set overlap | mirror asymmetry before compaction |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in runs {
        let _ = writeln!(
            s,
            "| {} | {:.2e} | {} | {:.1} | {:.2e} | {:.2e} | {:.2e} | {} | {:.3} | {:.1e} |",
            r.label,
            r.dt,
            r.substeps,
            r.wall_s,
            r.sigma_l2_elastic,
            r.sigma_l2,
            r.rms_u,
            match (r.first_regular, r.first_regular_error) {
                (Some(c), Some(e)) => format!("{c} ({e:+})"),
                (Some(c), None) => format!("{c}"),
                _ => "—".into(),
            },
            r.overlap,
            r.asymmetry
        );
    }
    s
}

pub fn csv(runs: &[ConvRun]) -> String {
    let mut s = String::from("label,series,dt_s,substeps,wall_s,sigma_l2_elastic,sigma_l2,rms_u,first_regular_cs,first_regular_error,overlap,asymmetry\n");
    for r in runs {
        let _ = writeln!(
            s,
            "{},{},{:e},{},{:.3},{:e},{:e},{:e},{},{},{:.4},{:e}",
            r.label,
            r.series,
            r.dt,
            r.substeps,
            r.wall_s,
            r.sigma_l2_elastic,
            r.sigma_l2,
            r.rms_u,
            r.first_regular.map_or(String::new(), |c| c.to_string()),
            r.first_regular_error
                .map_or(String::new(), |c| c.to_string()),
            r.overlap,
            r.asymmetry
        );
    }
    s
}

/// Reads back convergence.csv (for rebuilding the table and plot without re-running, as
/// `cbdem convergence --report-only` does). Refuses a file that is not a whole table of
/// [`csv`] — a different header, a line of the wrong width or an unreadable number, naming the
/// line — and one whose runs cannot be plotted ([`super::plot::degenerate`]), so that nothing is rebuilt,
/// and nothing overwritten, from it.
pub fn read_csv(path: &Path) -> Result<Vec<ConvRun>> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
        what: TABLE,
        path: path.to_path_buf(),
        source,
    })?;
    let bad = |message: String| Error::Malformed {
        what: TABLE,
        path: path.to_path_buf(),
        message,
    };
    let mut lines = text.lines().enumerate();
    let header = csv(&[]);
    match lines.next() {
        Some((_, h)) if h.trim_end() == header.trim_end() => {}
        Some((_, h)) => {
            return Err(bad(format!(
                "line 1 is {h:?}, not the header of a convergence table ({:?})",
                header.trim_end()
            )))
        }
        None => return Err(bad("is empty".into())),
    }
    let mut runs = Vec::new();
    for (n, l) in lines {
        if l.trim().is_empty() {
            continue;
        }
        let line = n + 1;
        let f: Vec<&str> = l.split(',').collect();
        if f.len() != 12 {
            return Err(bad(format!(
                "line {line} has {} field(s), a convergence table has 12",
                f.len()
            )));
        }
        let num = |k: usize, name: &str| -> Result<f64> {
            f[k].trim()
                .parse()
                .map_err(|_| bad(format!("line {line}: {name} = {:?} is not a number", f[k])))
        };
        let opt_int = |k: usize, name: &str| -> Result<Option<i64>> {
            let v = f[k].trim();
            if v.is_empty() {
                return Ok(None);
            }
            v.parse()
                .map(Some)
                .map_err(|_| bad(format!("line {line}: {name} = {v:?} is not an integer")))
        };
        runs.push(ConvRun {
            label: f[0].into(),
            series: f[1].into(),
            dt: num(2, "dt_s")?,
            substeps: f[3]
                .trim()
                .parse()
                .map_err(|_| bad(format!("line {line}: substeps = {:?} is not a count", f[3])))?,
            wall_s: num(4, "wall_s")?,
            sigma_l2_elastic: num(5, "sigma_l2_elastic")?,
            sigma_l2: num(6, "sigma_l2")?,
            rms_u: num(7, "rms_u")?,
            first_regular: match opt_int(8, "first_regular_cs")? {
                Some(c) if c < 0 => {
                    return Err(bad(format!(
                        "line {line}: first_regular_cs = {c} is negative"
                    )))
                }
                c => c.map(|c| c as u64),
            },
            first_regular_error: opt_int(9, "first_regular_error")?,
            overlap: num(10, "overlap")?,
            asymmetry: num(11, "asymmetry")?,
        });
    }
    if runs.is_empty() {
        return Err(bad("holds a header and no runs".into()));
    }
    if let Some(why) = super::degenerate(&runs) {
        return Err(bad(why));
    }
    Ok(runs)
}
