//! error_vs_time.png: each series' error against its run time on log–log axes.

use std::path::Path;

use plotters::prelude::*;

use super::ConvRun;
use crate::base::error::{Error, Result};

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
            // Points, not a line: a run's wall time is noisy, and a line through them in
            // either order draws a trend the runs do not have.
            chart
                .draw_series(p.into_iter().map(|q| Circle::new(q, 5, c.filled())))?
                .label(*s)
                .legend(move |(x, y)| Circle::new((x + 12, y), 5, c.filled()));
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
