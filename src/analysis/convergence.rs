//! Error against run time: the scene across time steps, settling substeps, backends and
//! precisions, each measured against the finest float64 CPU run (issue: error against run time).

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use plotters::prelude::*;
use serde::Serialize;

use crate::engine::EventKind;
use crate::error::{Error, Result};
use crate::measure::Row;
use crate::pipeline::{self, Backend, Precision};
use crate::scene::Scene;
use crate::setup::Setup;
use crate::state::State;

/// One run of the study and its distance from the reference.
#[derive(Debug, Clone, Serialize)]
pub struct ConvRun {
    pub label: String,
    pub series: String,
    pub dt: f64,
    pub substeps: u32,
    pub wall_s: f64,
    /// Relative L2 distance of the σyy curve from the reference, over the elastic part (before the
    /// reference's first compaction) and over the whole run.
    pub sigma_l2_elastic: f64,
    pub sigma_l2: f64,
    /// RMS distance of the final displacements, relative to the reference's RMS displacement.
    pub rms_u: f64,
    /// Compressive step of the first compaction of a regular element, and its distance from the reference's.
    pub first_regular: Option<u64>,
    pub first_regular_error: Option<i64>,
    /// Jaccard overlap of the final compacted sets with the reference's.
    pub overlap: f64,
    /// Largest mirror asymmetry of u at the checkpoint before any compaction, relative to max |u|.
    pub asymmetry: f64,
}

struct Raw {
    rows: Vec<Row>,
    state: State<f64>,
    checkpoint: State<f64>,
    first_regular: Option<u64>,
    wall_s: f64,
}

fn one(setup: &Setup, backend: &Backend, steps: u64, checkpoint: u64) -> Result<Raw> {
    let mut engine = pipeline::engine(setup, backend)?;
    let start = Instant::now();
    let mut rows = Vec::new();
    let mut events = Vec::new();
    let mut snap = None;
    // A GPU works ahead in batches: let the first batch end at the checkpoint.
    engine.set_horizon(checkpoint);
    for cs in 1..=steps {
        if cs == checkpoint + 1 {
            engine.set_horizon(steps);
        }
        engine.compressive_step(setup, cs, &mut events)?;
        engine.guard(setup, cs)?;
        rows.push(engine.measure(setup, cs));
        if cs == checkpoint {
            snap = Some(engine.state_f64());
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    let substeps = setup.scene.loading.substeps as u64;
    let first_regular = events
        .iter()
        .find(|e| e.kind == EventKind::Compaction && !setup.seeds[e.index])
        .map(|e| e.step.div_ceil(substeps));
    let state = engine.state_f64();
    Ok(Raw {
        rows,
        checkpoint: snap.unwrap_or_else(|| state.clone()),
        state,
        first_regular,
        wall_s,
    })
}

fn l2(a: &[Row], b: &[Row], upto: usize) -> f64 {
    let n = upto.min(a.len()).min(b.len());
    let num: f64 = (0..n)
        .map(|k| (a[k].sigma_yy - b[k].sigma_yy).powi(2))
        .sum();
    let den: f64 = (0..n).map(|k| b[k].sigma_yy.powi(2)).sum();
    (num / den.max(1e-300)).sqrt()
}

fn asymmetry(setup: &Setup, st: &State<f64>) -> f64 {
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    for i in 0..st.kin.len() {
        let m = setup.lattice.mirror(i);
        let (u, v) = (st.kin[i].u, st.kin[m].u);
        worst = worst.max((u[0] + v[0]).abs()).max((u[1] - v[1]).abs());
        scale = scale.max(u[0].abs()).max(u[1].abs());
    }
    worst / scale.max(1e-300)
}

fn compacted(st: &State<f64>) -> std::collections::BTreeSet<usize> {
    (0..st.flags.len())
        .filter(|&i| st.flags[i].compactions > 0)
        .collect()
}

/// What convergence.csv is called in error messages.
const TABLE: &str = "convergence table";

/// Runs the study; `line` is called with each run as it finishes. `steps` (the `--steps` of
/// `cbdem convergence`) must be ≥ 1 and short enough for the reference's 4× substeps.
pub fn study(
    base: &Scene,
    steps: u64,
    gpu: bool,
    line: &mut dyn FnMut(&ConvRun),
) -> Result<Vec<ConvRun>> {
    let dt0 = base.loading.dt;
    let n0 = base.loading.substeps;
    if steps == 0 {
        return Err(Error::Flag {
            flag: "--steps".into(),
            value: "0".into(),
            allowed: "the convergence study needs at least one compressive step per run".into(),
        });
    }
    let finest = steps.saturating_mul(n0 as u64 * 4);
    if finest > crate::scene::MAX_TIME_STEPS {
        return Err(Error::Flag {
            flag: "--steps".into(),
            value: steps.to_string(),
            allowed: format!(
                "the reference runs 4 × {n0} substeps per compressive step ({finest:.3e} time steps); at most {:e} time steps",
                crate::scene::MAX_TIME_STEPS as f64
            ),
        });
    }
    let variant = |dt_factor: f64, substeps: u32| {
        let mut s = base.clone();
        s.loading.dt = dt0 * dt_factor;
        s.loading.substeps = substeps;
        s.loading.compressive_steps = steps;
        Setup::new(s, false)
    };
    // Same time per compressive step for the dt series: substeps × dt constant.
    let dt_series: Vec<(f64, u32)> = [0.5, 1.0, 2.0, 5.0]
        .iter()
        .map(|&f| (f, (n0 as f64 / f).round() as u32))
        .filter(|&(f, n)| n >= 1 && (n as f64 * f - n0 as f64).abs() < 1e-9)
        .collect();
    let cpu = |precision| Backend::Cpu {
        precision,
        threads: 0,
    };
    let mut plan: Vec<(String, String, f64, u32, Backend)> = Vec::new();
    for &(f, n) in &dt_series {
        plan.push((
            format!("cpu f64 dt×{f}"),
            "CPU f64 dt series".into(),
            f,
            n,
            cpu(Precision::F64),
        ));
    }
    for &(f, n) in std::iter::once(&(0.25, n0 * 4)).chain(&dt_series) {
        plan.push((
            format!("cpu f32 dt×{f}"),
            "CPU f32 dt series".into(),
            f,
            n,
            cpu(Precision::F32),
        ));
    }
    for n in [10u32, 25, 100] {
        if n != n0 {
            plan.push((
                format!("cpu f64 substeps {n}"),
                "CPU f64 substeps series (dt fixed)".into(),
                1.0,
                n,
                cpu(Precision::F64),
            ));
        }
    }
    if gpu {
        for &(f, n) in dt_series.iter().filter(|d| d.0 == 1.0 || d.0 == 2.0) {
            plan.push((
                format!("gpu f32 dt×{f}"),
                "GPU f32 dt series".into(),
                f,
                n,
                Backend::Gpu {
                    adapter: None,
                    path: None,
                },
            ));
        }
    }
    let ref_setup = variant(0.25, n0 * 4)?;
    let checkpoint = 1000.min(steps);
    let reference = one(&ref_setup, &cpu(Precision::F64), steps, checkpoint)?;
    let first_compaction = reference
        .rows
        .iter()
        .position(|r| r.compactions > 0)
        .unwrap_or(reference.rows.len());
    let ref_rms = (reference
        .state
        .kin
        .iter()
        .map(|k| k.u[0].powi(2) + k.u[1].powi(2))
        .sum::<f64>()
        / reference.state.kin.len() as f64)
        .sqrt();
    let ref_set = compacted(&reference.state);
    let measure = |label: String, series: String, setup: &Setup, raw: &Raw| {
        let rms = (raw
            .state
            .kin
            .iter()
            .zip(&reference.state.kin)
            .map(|(a, b)| (a.u[0] - b.u[0]).powi(2) + (a.u[1] - b.u[1]).powi(2))
            .sum::<f64>()
            / raw.state.kin.len() as f64)
            .sqrt();
        let set = compacted(&raw.state);
        let union = set.union(&ref_set).count();
        ConvRun {
            label,
            series,
            dt: setup.scene.loading.dt,
            substeps: setup.scene.loading.substeps,
            wall_s: raw.wall_s,
            sigma_l2_elastic: l2(&raw.rows, &reference.rows, first_compaction),
            sigma_l2: l2(&raw.rows, &reference.rows, usize::MAX),
            rms_u: rms / ref_rms.max(1e-300),
            first_regular: raw.first_regular,
            first_regular_error: raw
                .first_regular
                .zip(reference.first_regular)
                .map(|(a, b)| a as i64 - b as i64),
            overlap: if union == 0 {
                1.0
            } else {
                set.intersection(&ref_set).count() as f64 / union as f64
            },
            asymmetry: asymmetry(setup, &raw.checkpoint),
        }
    };
    let mut out = vec![measure(
        "cpu f64 dt×0.25 (reference)".into(),
        "CPU f64 dt series".into(),
        &ref_setup,
        &reference,
    )];
    line(&out[0]);
    for (label, series, f, n, backend) in plan {
        let setup = variant(f, n)?;
        match one(&setup, &backend, steps, checkpoint) {
            Ok(raw) => {
                let r = measure(label, series, &setup, &raw);
                line(&r);
                out.push(r);
            }
            Err(e) => eprintln!("{label}: skipped: {e}"),
        }
    }
    Ok(out)
}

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

/// The runs a log–log plot can show: finite, positive wall time and elastic σyy error.
fn plottable(runs: &[ConvRun]) -> Vec<&ConvRun> {
    let ok = |v: f64| v.is_finite() && v > 0.0;
    runs.iter()
        .filter(|r| ok(r.wall_s) && ok(r.sigma_l2_elastic))
        .collect()
}

/// Why `runs` cannot be drawn on log axes, if they cannot: each axis needs at least two
/// distinct finite positive values (a one-point or zero range has no logarithmic extent).
pub fn degenerate(runs: &[ConvRun]) -> Option<String> {
    let pts = plottable(runs);
    let distinct = |v: Vec<f64>| {
        let mut v = v;
        v.sort_by(f64::total_cmp);
        v.dedup();
        v.len()
    };
    let times = distinct(pts.iter().map(|r| r.wall_s).collect());
    let errors = distinct(pts.iter().map(|r| r.sigma_l2_elastic).collect());
    (times < 2 || errors < 2).then(|| {
        format!(
            "{} of {} runs have a positive wall time and elastic σyy error, with {times} distinct \
             wall time(s) and {errors} distinct error(s): a log–log plot needs at least 2 of each \
             (are the runs too short to reach the reference's first compaction, or all equal?)",
            pts.len(),
            runs.len()
        )
    })
}

/// error_vs_time.png: elastic σyy error against wall time, log–log, one series per backend/precision.
/// Refuses data with fewer than two distinct positive values on an axis ([`degenerate`]).
pub fn plot(path: &Path, title: &str, runs: &[ConvRun]) -> Result<()> {
    if let Some(why) = degenerate(runs) {
        return Err(Error::Malformed {
            what: "error-against-time plot",
            path: path.to_path_buf(),
            message: format!("nothing to plot: {why}"),
        });
    }
    let pts = plottable(runs);
    let (tmin, tmax) = pts.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| {
        (a.min(r.wall_s), b.max(r.wall_s))
    });
    let (emin, emax) = pts.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| {
        (a.min(r.sigma_l2_elastic), b.max(r.sigma_l2_elastic))
    });
    crate::render::plot::png_plot(path, (1100, 750), |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 26))
            .margin(20)
            .x_label_area_size(55)
            .y_label_area_size(85)
            .build_cartesian_2d(
                (tmin * 0.7..tmax * 1.4).log_scale(),
                (emin * 0.5..emax * 2.0).log_scale(),
            )?;
        chart
            .configure_mesh()
            .x_desc("wall time (s)")
            .y_desc("relative L2 error of σyy, elastic part")
            .x_labels(8)
            .y_labels(8)
            .x_label_formatter(&|v| format!("{v:.3}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .label_style(("sans-serif", 18))
            .axis_desc_style(("sans-serif", 20))
            .draw()?;
        let mut series: Vec<&str> = pts.iter().map(|r| r.series.as_str()).collect();
        series.dedup();
        series.sort();
        series.dedup();
        let colors = [
            RGBColor(30, 80, 200),
            RGBColor(200, 30, 30),
            RGBColor(20, 140, 60),
            RGBColor(150, 60, 170),
        ];
        for (k, s) in series.iter().enumerate() {
            let c = colors[k % colors.len()];
            let mut p: Vec<(f64, f64)> = pts
                .iter()
                .filter(|r| r.series == *s)
                .map(|r| (r.wall_s, r.sigma_l2_elastic))
                .collect();
            p.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart
                .draw_series(LineSeries::new(p.clone(), c.stroke_width(2)))?
                .label(*s)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 25, y)], c.stroke_width(2))
                });
            chart.draw_series(p.into_iter().map(|q| Circle::new(q, 5, c.filled())))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", 18))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    })
}

/// Reads back convergence.csv (for rebuilding the table and plot without re-running, as
/// `cbdem convergence --report-only` does). Refuses a file that is not a whole table of
/// [`csv`] — a different header, a line of the wrong width or an unreadable number, naming the
/// line — and one whose runs cannot be plotted ([`degenerate`]), so that nothing is rebuilt,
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
    if let Some(why) = degenerate(&runs) {
        return Err(bad(why));
    }
    Ok(runs)
}
