//! tip_paths.png: the tip's competing bonds in the (Fn, |Fs|) plane with the cap and the
//! Coulomb line (the paper's Fig. 6e–f), beside the σyy field around the tip (Fig. 6a–d).

use std::path::Path;

use plotters::prelude::*;

use crate::base::error::Result;
use crate::render::plot::{png_plot, Area, DrawResult};
use crate::studies::tip_paths::TipPaths;

/// Half the width of the σyy panel's window about the tip element (in d).
const FIELD_HALF: f64 = 7.0;

pub fn tip_paths_png(path: &Path, title: &str, t: &TipPaths) -> Result<()> {
    png_plot(path, (1800, 800), |root| {
        root.fill(&WHITE)?;
        let root = root.titled(title, ("sans-serif", 30))?;
        let (left, right) = root.split_horizontally(900);
        paths(&left.margin(10, 10, 10, 10), t)?;
        field(&right.margin(10, 10, 10, 10), t)
    })
}

/// One colour per bond direction, the same in both panels.
fn colour(direction_deg: f64) -> RGBColor {
    match ((direction_deg / 60.0).round() as i32).rem_euclid(6) {
        0 => RGBColor(31, 119, 180),
        1 => RGBColor(214, 39, 40),
        2 => RGBColor(255, 127, 14),
        3 => RGBColor(23, 190, 207),
        4 => RGBColor(148, 103, 189),
        _ => RGBColor(44, 160, 44),
    }
}

fn label(b: &crate::studies::tip_paths::BondPath) -> String {
    format!(
        "{:.0}° {}{}{}",
        b.direction_deg,
        if b.horizontal {
            "AC (along the rows)"
        } else {
            "AB (across the rows)"
        },
        if b.into_band {
            ", to a compacted element"
        } else {
            ""
        },
        if b.trigger { ": the trigger" } else { "" }
    )
}

/// A path as the panel draws it: held inside the chart (plotters does not clip a line at the
/// chart's edge, so a bond in tension would run across the other panel), and without the
/// near-duplicate consecutive points of the steps where a bond barely moves.
fn drawable(path: &[[f64; 2]], x_max: f64, y_max: f64) -> Vec<(f64, f64)> {
    let min_step = 2e-3 * x_max.max(y_max);
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (n, p) in path.iter().enumerate() {
        let q = (p[0].clamp(0.0, x_max), p[1].clamp(0.0, y_max));
        let far = out
            .last()
            .is_none_or(|l| (q.0 - l.0).hypot(q.1 - l.1) >= min_step);
        if far || n + 1 == path.len() {
            out.push(q);
        }
    }
    out
}

fn paths(area: &Area, t: &TipPaths) -> DrawResult {
    let fs_max = t
        .bonds
        .iter()
        .flat_map(|b| b.path.iter().map(|p| p[1]))
        .fold(0.0, f64::max);
    let x_max = 1.15 * t.ff;
    // High enough for the Coulomb line to show where it starts (Fs0 at Fn = 0).
    let y_max = (1.5 * fs_max).max(1.3 * t.fs0);
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!(
                "force state of the tip element's bonds, compressive steps {}–{}",
                t.from_compressive_step, t.compressive_step
            ),
            ("sans-serif", 22),
        )
        .margin(10)
        .x_label_area_size(50)
        .y_label_area_size(65)
        .build_cartesian_2d(0.0..x_max, 0.0..y_max)?;
    chart
        .configure_mesh()
        .x_desc("Fn (N, compression positive)")
        .y_desc("|Fs| (N)")
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()?;
    // The cap Fn² + (|Fs|/k)² = Ff² and the intact Coulomb line |Fs| = Fs0 + μp·Fn.
    let cap: Vec<(f64, f64)> = (0..=400)
        .map(|n| {
            let fs = y_max * n as f64 / 400.0;
            let s = if t.k.is_finite() { fs / t.k } else { 0.0 };
            ((t.ff * t.ff - s * s).max(0.0).sqrt(), fs)
        })
        .collect();
    chart
        .draw_series(LineSeries::new(cap, BLACK.stroke_width(3)))?
        .label(format!("cap, Ff = {:.2} N, k = {}", t.ff, t.k))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(3)));
    chart
        .draw_series(LineSeries::new(
            [(0.0, t.fs0), (x_max, t.fs0 + t.mu_p * x_max)],
            BLACK.mix(0.5).stroke_width(2),
        ))?
        .label("Coulomb line Fs0 + μp·Fn")
        .legend(|(x, y)| {
            PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.5).stroke_width(2))
        });
    // A decision point: the cap at k*, where the two competing bonds' order flips.
    if let Some(k) = t.decision.as_ref().and_then(|d| d.k_star) {
        let cap: Vec<(f64, f64)> = (0..=400)
            .map(|n| {
                let fs = y_max * n as f64 / 400.0;
                ((t.ff * t.ff - (fs / k).powi(2)).max(0.0).sqrt(), fs)
            })
            .collect();
        let grey = RGBColor(120, 120, 120);
        chart
            .draw_series(DashedLineSeries::new(cap, 10, 6, grey.stroke_width(3)))?
            .label(format!(
                "cap at k* = {k:.3}: the two competitors' order flips"
            ))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], grey.stroke_width(3))
            });
    }
    let role = |b: &crate::studies::tip_paths::BondPath| match &t.decision {
        Some(d) if d.winner_bond == b.bond => Some("decision winner"),
        Some(d) if d.loser_bond == b.bond => Some("decision loser"),
        _ => None,
    };
    for b in &t.bonds {
        let c = colour(b.direction_deg);
        let competing = role(b);
        let width = if competing.is_some() {
            6
        } else if b.trigger {
            4
        } else {
            2
        };
        let style = if t.decision.is_some() && competing.is_none() {
            c.mix(0.3).stroke_width(width)
        } else if b.into_band {
            c.mix(0.45).stroke_width(width)
        } else {
            c.stroke_width(width)
        };
        let text = match competing {
            Some(r) => format!("{} — {r}", label(b)),
            None => label(b),
        };
        chart
            // Segment by segment: plotters joins a wide polyline with mitres, and where a path
            // turns back on itself (a bond unloading) the mitre becomes a spike across the
            // picture.
            .draw_series(
                drawable(&b.path, x_max, y_max)
                    .windows(2)
                    .map(|w| PathElement::new(vec![w[0], w[1]], style))
                    .collect::<Vec<_>>(),
            )?
            .label(text)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        if let Some(p) = b.path.last() {
            chart.draw_series(std::iter::once(Circle::new((p[0], p[1]), 6, c.filled())))?;
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()?;
    Ok(())
}

fn field(area: &Area, t: &TipPaths) -> DrawResult {
    let a = t.pos_mm[t.element];
    let d = 1.0f64.max(
        t.bonds
            .iter()
            .map(|b| {
                let p = t.pos_mm[b.other];
                ((p[0] - a[0]).powi(2) + (p[1] - a[1]).powi(2)).sqrt()
            })
            .fold(0.0, f64::max),
    );
    let half = FIELD_HALF * d;
    let near: Vec<usize> = (0..t.pos_mm.len())
        .filter(|&i| {
            (t.pos_mm[i][0] - a[0]).abs() <= half && (t.pos_mm[i][1] - a[1]).abs() <= 0.6 * half
        })
        .collect();
    let (lo, hi) = near
        .iter()
        .map(|&i| t.sigma_yy[i] * 1e-6)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), s| {
            (l.min(s), h.max(s))
        });
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("element σyy at the tip's compaction: {lo:.1} (dark) to {hi:.1} MPa (yellow)"),
            ("sans-serif", 22),
        )
        .margin(10)
        .x_label_area_size(50)
        .y_label_area_size(65)
        .build_cartesian_2d(
            a[0] - half..a[0] + half,
            a[1] - 0.6 * half..a[1] + 0.6 * half,
        )?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (mm)")
        .y_desc("y (mm)")
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()?;
    // Pixels per mm, for discs of the element's size.
    let px = area.dim_in_pixel().0 as f64 / (2.0 * half) * 0.82;
    let radius = (0.45 * d * px) as i32;
    for &i in &near {
        let s = (t.sigma_yy[i] * 1e-6 - lo) / (hi - lo).max(1e-9);
        let c = ViridisRGB.get_color_normalized(s as f32, 0.0, 1.0);
        let p = (t.pos_mm[i][0], t.pos_mm[i][1]);
        chart.draw_series(std::iter::once(Circle::new(p, radius, c.filled())))?;
        if t.compactions[i] > 0 {
            chart.draw_series(std::iter::once(Circle::new(
                p,
                radius,
                BLACK.stroke_width(3),
            )))?;
        }
    }
    for b in &t.bonds {
        let p = t.pos_mm[b.other];
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(a[0], a[1]), (p[0], p[1])],
            colour(b.direction_deg).stroke_width(if b.trigger { 6 } else { 3 }),
        )))?;
    }
    chart.draw_series(std::iter::once(Text::new(
        "A",
        (a[0] - 0.12 * d, a[1] + 0.15 * d),
        ("sans-serif", 26).into_font().color(&WHITE),
    )))?;
    chart.draw_series(std::iter::once(Text::new(
        "black rings: compacted before or at A's step; lines: A's bonds, coloured as at left",
        (a[0] - half + 0.2 * d, a[1] - 0.6 * half + 0.5 * d),
        ("sans-serif", 16).into_font(),
    )))?;
    Ok(())
}
