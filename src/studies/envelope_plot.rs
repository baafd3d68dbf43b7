//! The envelope study's folder (envelope.csv, .json, .md) and envelope.png: the confined tests' yield points in the p–q plane (the first compaction
//! inside the lattice, the first stress drop), the elliptical caps fitted through them and
//! the Mohr–Coulomb line of the lattice's UCS and tensile strength. (The first compactions
//! of any element are in envelope.csv; with the cap off on wall contacts, as the study
//! runs, they are the interior ones.)

use std::path::Path;

use plotters::prelude::*;

use super::envelope::{CapFit, Envelope, Yield};
use crate::base::error::Result;
use crate::render::plot::png_plot;
use crate::scene::Scene;

const INTERIOR: RGBColor = RGBColor(20, 140, 60);
const DROP: RGBColor = RGBColor(200, 30, 30);
const MOHR_COULOMB: RGBColor = RGBColor(90, 90, 90);

/// Draws `e` to `path`.
pub fn envelope_png(path: &Path, e: &Envelope) -> Result<()> {
    let mpa = |y: &Yield| (y.p * 1e-6, y.q * 1e-6);
    let interior: Vec<(f64, f64)> = e
        .points
        .iter()
        .filter_map(|p| p.first_interior_compaction.as_ref().map(mpa))
        .collect();
    let drop: Vec<(f64, f64)> = e
        .points
        .iter()
        .filter_map(|p| p.first_drop.as_ref().map(mpa))
        .collect();
    let all = interior.iter().chain(&drop);
    let cap_end = |f: &Option<CapFit>| f.map_or(0.0, |f| (f.p0 + f.a) * 1e-6);
    let pmax = all
        .clone()
        .map(|p| p.0)
        .fold(cap_end(&e.cap_first_interior_compaction), f64::max)
        .max(cap_end(&e.cap_first_drop))
        .max(1.0)
        * 1.1;
    let qmax = all.map(|p| p.1).fold(1.0, f64::max) * 1.3;
    let mc = e.mohr_coulomb;
    png_plot(path, (1000, 750), |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("{} — yield envelope, k = {}", e.scene, e.k_label),
                ("sans-serif", 28),
            )
            .margin(20)
            .x_label_area_size(55)
            .y_label_area_size(75)
            .build_cartesian_2d(0.0..pmax, 0.0..qmax)?;
        chart
            .configure_mesh()
            .x_desc("p = (σ1 + σ3)/2 (MPa)")
            .y_desc("q = σ1 − σ3 (MPa)")
            .label_style(("sans-serif", 18))
            .axis_desc_style(("sans-serif", 20))
            .draw()?;
        // The line from uniaxial tension (σ3 = −Tu) up to where it leaves the plot.
        let line: Vec<(f64, f64)> = (0..=400)
            .map(|i| -mc.tensile + i as f64 / 400.0 * (mc.tensile + 2.0 * pmax * 1e6))
            .map(|s3| mc.at(s3))
            .map(|(p, q)| (p * 1e-6, q * 1e-6))
            .filter(|&(p, q)| p >= 0.0 && p <= pmax && q <= qmax)
            .collect();
        chart
            .draw_series(LineSeries::new(line, MOHR_COULOMB.stroke_width(2)))?
            .label(format!(
                "Mohr–Coulomb of UCS {:.0} MPa, Tu {:.1} MPa (φ = {:.0}°)",
                mc.ucs * 1e-6,
                mc.tensile * 1e-6,
                mc.friction_deg
            ))
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 25, y)], MOHR_COULOMB.stroke_width(2))
            });
        for (fit, color, what) in [
            (
                e.cap_first_interior_compaction,
                INTERIOR,
                "first interior compactions",
            ),
            (e.cap_first_drop, DROP, "first stress drops"),
        ] {
            // A cap run to the fit's flattest says the points lie on no centred ellipse: the
            // straight line is drawn instead (for the interior compactions).
            let Some(f) = fit.filter(|f| !f.at_edge) else {
                continue;
            };
            let arc: Vec<(f64, f64)> = (0..=2000)
                .map(|i| f.p0 - f.a + 2.0 * f.a * i as f64 / 2000.0)
                .map(|p| {
                    let t = ((p - f.p0) / f.a).clamp(-1.0, 1.0);
                    (p * 1e-6, f.b * (1.0 - t * t).sqrt() * 1e-6)
                })
                .filter(|&(p, q)| p >= 0.0 && p <= pmax && q <= qmax)
                .collect();
            chart
                .draw_series(LineSeries::new(arc, color.mix(0.7).stroke_width(2)))?
                .label(format!(
                    "cap through the {what}: a = {:.0}, b = {:.0} MPa",
                    f.a * 1e-6,
                    f.b * 1e-6
                ))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 25, y)], color.stroke_width(2))
                });
        }
        if let (Some(l), true) = (
            e.line_first_interior_compaction,
            e.cap_first_interior_compaction.is_none_or(|f| f.at_edge),
        ) {
            let line: Vec<(f64, f64)> = (0..=400)
                .map(|i| i as f64 / 400.0 * pmax)
                .map(|p| (p, l.q0 * 1e-6 - l.m * p))
                .filter(|&(_, q)| (0.0..=qmax).contains(&q))
                .collect();
            chart
                .draw_series(LineSeries::new(line, INTERIOR.mix(0.7).stroke_width(2)))?
                .label(format!(
                    "line through the first interior compactions: q = {:.0} MPa − {:.2}·p (no centred ellipse fits)",
                    l.q0 * 1e-6,
                    l.m
                ))
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 25, y)], INTERIOR.stroke_width(2))
                });
        }
        chart
            .draw_series(
                interior
                    .iter()
                    .map(|&(p, q)| TriangleMarker::new((p, q), 9, INTERIOR.filled())),
            )?
            .label("first compaction inside the lattice")
            .legend(|(x, y)| TriangleMarker::new((x + 12, y), 8, INTERIOR.filled()));
        chart
            .draw_series(drop.iter().map(|&c| {
                EmptyElement::at(c) + Rectangle::new([(-7, -7), (7, 7)], DROP.stroke_width(2))
            }))?
            .label("first stress drop")
            .legend(|(x, y)| {
                Rectangle::new([(x + 6, y - 6), (x + 18, y + 6)], DROP.stroke_width(2))
            });
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .label_font(("sans-serif", 17))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    })
}

/// Runs the study ([`super::envelope::run`]) and writes its folder: envelope.csv, envelope.json, envelope.md (the
/// [`super::envelope::table`]) and envelope.png. Returns the envelope and the table.
pub fn write_folder(
    base: &Scene,
    sigma3: &[f64],
    threads: usize,
    dir: &std::path::Path,
) -> Result<(Envelope, String)> {
    super::envelope::check_pressures(sigma3)?;
    crate::base::files::create_dir(dir)?;
    let e = super::envelope::run(base, sigma3, threads)?;
    crate::base::files::write(&dir.join("envelope.csv"), &super::envelope::csv(&e))?;
    crate::base::files::write(
        &dir.join("envelope.json"),
        &serde_json::to_string_pretty(&e).expect("plain data"),
    )?;
    let md = super::envelope::table(&e);
    crate::base::files::write(&dir.join("envelope.md"), &md)?;
    envelope_png(&dir.join("envelope.png"), &e)?;
    Ok((e, md))
}
