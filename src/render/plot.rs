//! stress_strain.png: σyy and σxx against εyy, compactions on a second axis, the onset marked.

use std::path::Path;

use plotters::prelude::*;

use crate::base::error::{Error, Result};
use crate::model::records::Row;

/// The drawing area of a plot, over a white RGB image.
pub type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// What drawing on an [`Area`] can fail with.
pub type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;

/// Draws a `size` plot with `draw` and writes it to `path` as a PNG: the one place that owns
/// the fonts, the image buffer, the error mapping and the encoding of every plot.
pub fn png_plot(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Area) -> DrawResult,
) -> Result<()> {
    super::fonts();
    let (w, h) = size;
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        draw(&root)
            .and_then(|()| Ok(root.present()?))
            .map_err(|e| Error::Output {
                path: path.to_path_buf(),
                source: std::io::Error::other(e.to_string()),
            })?;
    }
    super::frame::write_png(path, w, h, &rgb, png::Compression::Best)
}

/// What the plot marks on the σyy curve, each as (εyy, σyy in Pa).
#[derive(Debug, Clone, Default)]
pub struct Marks {
    /// The central onset: the band grows past the seeds (the onset the README and the
    /// summary lead with), a dot and a line down to the axis.
    pub central: Option<(f64, f64)>,
    /// Where the band analysis has none: the first compaction of an element that is not a
    /// seed, marked as such.
    pub first_compaction: Option<(f64, f64)>,
    /// Compactions of boundary elements before the central onset, each step's as an open
    /// square: drops of σyy that are not the band's.
    pub boundary: Vec<(f64, f64)>,
}

/// Draws the curve with its `marks`.
pub fn stress_strain_png(path: &Path, title: &str, rows: &[Row], marks: &Marks) -> Result<()> {
    png_plot(path, (1200, 800), |root| draw(root, title, rows, marks))
}

fn draw(root: &Area, title: &str, rows: &[Row], marks: &Marks) -> DrawResult {
    let eps_max = rows.iter().map(|r| r.eps_yy * 100.0).fold(1e-9, f64::max);
    let s_max = rows
        .iter()
        .map(|r| r.sigma_yy.max(r.sigma_xx) * 1e-6)
        .fold(1e-9, f64::max)
        * 1.08;
    let c_max = rows
        .iter()
        .map(|r| r.compactions as f64)
        .fold(1.0, f64::max)
        * 1.08;
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 30))
        .margin(20)
        .x_label_area_size(55)
        .y_label_area_size(75)
        .right_y_label_area_size(75)
        .build_cartesian_2d(0.0..eps_max, 0.0..s_max)?
        .set_secondary_coord(0.0..eps_max, 0.0..c_max);
    chart
        .configure_mesh()
        .x_desc("vertical strain εyy (%)")
        .y_desc("wall stress (MPa)")
        .label_style(("sans-serif", 20))
        .axis_desc_style(("sans-serif", 22))
        .draw()?;
    chart
        .configure_secondary_axes()
        .y_desc("compactions")
        // A count: whole numbers, never "450.0".
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style(("sans-serif", 20))
        .axis_desc_style(("sans-serif", 22))
        .draw()?;
    let blue = RGBColor(30, 80, 200);
    let green = RGBColor(20, 140, 60);
    let red = RGBColor(200, 30, 30);
    chart
        .draw_series(LineSeries::new(
            rows.iter().map(|r| (r.eps_yy * 100.0, r.sigma_yy * 1e-6)),
            blue.stroke_width(2),
        ))?
        .label("σyy")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 25, y)], blue.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(
            rows.iter().map(|r| (r.eps_yy * 100.0, r.sigma_xx * 1e-6)),
            green.stroke_width(2),
        ))?
        .label("σxx")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 25, y)], green.stroke_width(2)));
    chart
        .draw_secondary_series(LineSeries::new(
            rows.iter()
                .map(|r| (r.eps_yy * 100.0, r.compactions as f64)),
            red.stroke_width(2),
        ))?
        .label("compactions (right axis)")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 25, y)], red.stroke_width(2)));
    if let Some(&(e, s)) = marks.boundary.first() {
        let grey = RGBColor(110, 110, 110);
        let square = move |(x, y): (i32, i32)| {
            Rectangle::new([(x - 5, y - 5), (x + 5, y + 5)], grey.stroke_width(2))
        };
        chart
            .draw_series(
                marks
                    .boundary
                    .iter()
                    .map(|&(e, s)| EmptyElement::at((e * 100.0, s * 1e-6)) + square((0, 0))),
            )?
            .label(format!(
                "boundary compactions before the onset (first at {:.1} MPa, εyy {:.3} %)",
                s * 1e-6,
                e * 100.0
            ))
            .legend(move |(x, y)| square((x + 12, y)));
    }
    let (onset, what) = match (marks.central, marks.first_compaction) {
        (Some(c), _) => (Some(c), "central onset (the band past the seeds)"),
        (None, Some(f)) => (Some(f), "first non-seed compaction"),
        (None, None) => (None, ""),
    };
    if let Some((e, s)) = onset {
        let e = e * 100.0;
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(e, 0.0), (e, s_max)],
            BLACK.stroke_width(1),
        )))?;
        chart
            .draw_series(std::iter::once(Circle::new(
                (e, s * 1e-6),
                7,
                BLACK.filled(),
            )))?
            .label(format!("{what}, σyy = {:.1} MPa", s * 1e-6))
            .legend(|(x, y)| Circle::new((x + 12, y), 6, BLACK.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font(("sans-serif", 20))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// A plain plot of named (x, y) series, for the lab tests.
pub fn curves_png(
    path: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[(&str, Vec<(f64, f64)>)],
) -> Result<()> {
    png_plot(path, (1000, 700), |root| {
        let xmax = series
            .iter()
            .flat_map(|s| s.1.iter().map(|p| p.0))
            .fold(1e-12, f64::max);
        let ymax = series
            .iter()
            .flat_map(|s| s.1.iter().map(|p| p.1))
            .fold(1e-12, f64::max)
            * 1.08;
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 28))
            .margin(20)
            .x_label_area_size(55)
            .y_label_area_size(75)
            .build_cartesian_2d(0.0..xmax, 0.0..ymax)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .label_style(("sans-serif", 18))
            .axis_desc_style(("sans-serif", 20))
            .draw()?;
        let colors = [
            RGBColor(30, 80, 200),
            RGBColor(200, 30, 30),
            RGBColor(20, 140, 60),
        ];
        for (k, (name, pts)) in series.iter().enumerate() {
            let c = colors[k % colors.len()];
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?
                .label(*name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 25, y)], c.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font(("sans-serif", 18))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    })
}
