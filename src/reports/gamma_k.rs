//! γ(k): how the band's angle to σ1 depends on the cap's aspect ratio, one line per reading
//! (docs/results/paper/gamma_k.png, .md and .csv; `cbdem readings DIRS --gamma-k PNG`).
//!
//! It answers where the k effect saturates and at what angle. Run folders are named
//! `<reading>_k<k>[_r<seed>]` with any k (a number or `inf`); replicas are pooled into a mean
//! and a spread (half the range).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::readings_report::{mean_spread, measure, run_folders, RunMeasure};
use super::sweep_report::facts;
use crate::base::error::{Error, Result};
use crate::render::plot::{png_plot, Area, DrawResult};

/// The paper's γ at k = 0.5, 1 and 2 (PAPER.md: 90°, about 65°, about 45°).
pub const PAPER: [(f64, f64); 3] = [(0.5, 90.0), (1.0, 65.0), (2.0, 45.0)];

/// One (reading, k) cell: its runs pooled.
#[derive(Debug, Clone)]
pub struct Cell {
    pub reading: String,
    pub k: f64,
    pub runs: usize,
    pub arm: Option<(f64, f64)>,
    pub limb: Option<(f64, f64)>,
    pub horizontal: Option<(f64, f64)>,
    pub onset: Option<(f64, f64)>,
    pub compactions: f64,
}

/// Splits `<reading>_k<k>[_r<seed>]`, k any positive number or `inf`.
pub fn parse(name: &str) -> Option<(String, f64)> {
    let rest = match name.rsplit_once("_r") {
        Some((r, s)) if !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()) => r,
        _ => name,
    };
    let (reading, k) = rest.rsplit_once("_k")?;
    let k: f64 = k.parse().ok()?;
    (k > 0.0 && !reading.is_empty()).then(|| (reading.to_string(), k))
}

/// The cells of the finished runs in `dirs`, by reading then k.
pub fn cells(dirs: &[PathBuf]) -> Result<Vec<Cell>> {
    let mut by: BTreeMap<(String, u64), (f64, Vec<RunMeasure>)> = BTreeMap::new();
    for d in dirs {
        for dir in run_folders(d)? {
            let name = dir.file_name().and_then(|n| n.to_str()).unwrap_or("");
            let Some((reading, k)) = parse(name) else {
                continue;
            };
            if crate::output::summary::status(&dir).as_deref() != Some("complete") {
                continue;
            }
            let f = facts(&dir)?;
            // f64 keys sort by their bits for positive k (infinity last).
            by.entry((reading, k.to_bits()))
                .or_insert_with(|| (k, Vec::new()))
                .1
                .push(measure(&f, &dir)?);
        }
    }
    if by.is_empty() {
        return Err(Error::Flag {
            flag: "cbdem readings DIRS --gamma-k".into(),
            value: format!("{dirs:?}"),
            allowed: "sweep folders holding complete runs named <reading>_k<k>[_r<seed>] (a sweep of scenarios/gamma_k); none found, so nothing was written".into(),
        });
    }
    Ok(by
        .into_iter()
        .map(|((reading, _), (k, rs))| {
            let pool = |f: &dyn Fn(&RunMeasure) -> Option<f64>| {
                mean_spread(&rs.iter().map(f).collect::<Vec<_>>())
            };
            Cell {
                reading,
                k,
                runs: rs.len(),
                arm: pool(&|r| r.arm_gamma),
                limb: pool(&|r| r.limb_gamma),
                horizontal: pool(&|r| r.front_horizontal),
                onset: pool(&|r| r.onset_mpa),
                compactions: rs.iter().map(|r| r.compactions as f64).sum::<f64>() / rs.len() as f64,
            }
        })
        .collect())
}

fn k_name(k: f64) -> String {
    if k.is_finite() {
        format!("{k}")
    } else {
        "∞".into()
    }
}

fn ms(v: Option<(f64, f64)>, scale: f64, unit: &str) -> String {
    v.map_or("—".into(), |(m, s)| {
        format!("{:.0}{unit} ± {:.0}", m * scale, s * scale)
    })
}

/// Writes `png`, and the table beside it as `.md` and `.csv`; returns the three paths.
pub fn write(dirs: &[PathBuf], png: &Path, wall_seconds: Option<f64>) -> Result<[PathBuf; 3]> {
    let cells = cells(dirs)?;
    let md_path = png.with_extension("md");
    let csv_path = png.with_extension("csv");
    let mut csv = String::from(
        "reading,k,runs,arm_gamma_deg,arm_spread_deg,limb_gamma_deg,limb_spread_deg,front_horizontal_share,front_horizontal_spread,central_onset_mpa,onset_spread_mpa,compactions\n",
    );
    let opt = |v: Option<(f64, f64)>, i: usize| {
        v.map_or(String::new(), |x| format!("{:.3}", [x.0, x.1][i]))
    };
    for c in &cells {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{:.1}",
            c.reading,
            if c.k.is_finite() {
                format!("{}", c.k)
            } else {
                "inf".into()
            },
            c.runs,
            opt(c.arm, 0),
            opt(c.arm, 1),
            opt(c.limb, 0),
            opt(c.limb, 1),
            opt(c.horizontal, 0),
            opt(c.horizontal, 1),
            opt(c.onset, 0),
            opt(c.onset, 1),
            c.compactions
        );
    }
    let mut md = String::from("# γ(k): the band's angle to σ1 against the cap's aspect ratio\n\n");
    md += "Small model (618 elements, four seeds in a diamond, 18,000 compressive steps of 50 time steps, CPU f64), \
           written by `cbdem readings DIRS --gamma-k`. Each cell pools its replicas (perturbations of the initial \
           positions up to 1e-6·d): mean ± half the range. *Arms*: γ of the first 48 non-seed compactions about the \
           seeds; *limbs*: length-weighted mean γ of the band skeleton's straight limbs; *horizontal*: share of the \
           front's single steps along a horizontal bond. The paper: 90° at k = 0.5, about 65° at k = 1, 45° at k = 2.";
    if let Some(s) = wall_seconds {
        let _ = write!(
            md,
            " Wall time of the runs: {s:.0} s on the 2-core development machine."
        );
    }
    md += "\n\n![γ(k)](gamma_k.png)\n\n| reading | k | runs | arms γ | limbs γ | horizontal steps | central onset (MPa) | compactions |\n|---|---|---|---|---|---|---|---|\n";
    for c in &cells {
        let _ = writeln!(
            md,
            "| `{}` | {} | {} | {} | {} | {} | {} | {:.0} |",
            c.reading,
            k_name(c.k),
            c.runs,
            ms(c.arm, 1.0, "°"),
            ms(c.limb, 1.0, "°"),
            ms(c.horizontal, 100.0, " %"),
            c.onset
                .map_or("—".into(), |(m, s)| format!("{m:.1} ± {s:.1}")),
            c.compactions
        );
    }
    png_plot(png, (1800, 640), |root| draw(root, &cells))?;
    for (path, text) in [(&md_path, &md), (&csv_path, &csv)] {
        std::fs::write(path, text).map_err(|source| Error::Output {
            path: path.to_path_buf(),
            source,
        })?;
    }
    Ok([png.to_path_buf(), md_path, csv_path])
}

/// The x position of k: log2 k, with k = ∞ one unit past the largest finite k.
fn x_of(k: f64, inf_at: f64) -> f64 {
    if k.is_finite() {
        k.log2()
    } else {
        inf_at
    }
}

fn draw(root: &Area, cells: &[Cell]) -> DrawResult {
    root.fill(&WHITE)?;
    let finite_max = cells
        .iter()
        .filter(|c| c.k.is_finite())
        .map(|c| c.k.log2())
        .fold(1.0, f64::max);
    let inf_at = finite_max + 1.0;
    let x_min = cells.iter().map(|c| x_of(c.k, inf_at)).fold(-1.0, f64::min) - 0.3;
    let x_max = inf_at + 0.3;
    let readings: Vec<String> = {
        let mut r: Vec<String> = cells.iter().map(|c| c.reading.clone()).collect();
        r.dedup();
        r
    };
    let panels = root.split_evenly((1, 3));
    type Get = fn(&Cell) -> Option<(f64, f64)>;
    /// Title, y label, the value and its spread, the y range, whether the paper's γ is drawn.
    type Panel<'a> = (&'a str, &'a str, Get, (f64, f64), bool);
    let specs: [Panel; 3] = [
        (
            "arms: the first 48 compactions",
            "γ (°)",
            |c| c.arm,
            (30.0, 95.0),
            true,
        ),
        (
            "limbs of the final band",
            "γ (°)",
            |c| c.limb,
            (30.0, 95.0),
            true,
        ),
        (
            "front steps along a horizontal bond",
            "share (%)",
            |c| c.horizontal.map(|(m, s)| (100.0 * m, 100.0 * s)),
            (0.0, 130.0),
            false,
        ),
    ];
    for (n_panel, (area, (title, ylab, get, yr, paper))) in panels.iter().zip(specs).enumerate() {
        // One legend for the three panels, in the share panel's empty top.
        let legend = n_panel == 2;
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 24))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(60)
            .build_cartesian_2d(x_min..x_max, yr.0..yr.1)?;
        let ticks: Vec<f64> = {
            let mut t: Vec<f64> = cells.iter().map(|c| c.k).collect();
            t.sort_by(f64::total_cmp);
            t.dedup();
            t
        };
        chart
            .configure_mesh()
            .x_desc("cap aspect ratio k (log scale)")
            .y_desc(ylab)
            .x_labels(0)
            .y_label_formatter(&|v| format!("{v:.0}"))
            .label_style(("sans-serif", 17))
            .axis_desc_style(("sans-serif", 19))
            .draw()?;
        for &k in &ticks {
            let x = x_of(k, inf_at);
            chart.draw_series(std::iter::once(Text::new(
                k_name(k),
                (x, yr.0 + 0.02 * (yr.1 - yr.0)),
                ("sans-serif", 17).into_font(),
            )))?;
        }
        if paper {
            let pts: Vec<(f64, f64)> = PAPER.iter().map(|&(k, g)| (k.log2(), g)).collect();
            chart.draw_series(LineSeries::new(pts.clone(), BLACK.stroke_width(2)))?;
            chart.draw_series(pts.iter().map(|&p| Cross::new(p, 9, BLACK.stroke_width(3))))?;
        }
        if legend {
            chart
                .draw_series(LineSeries::new(
                    std::iter::empty::<(f64, f64)>(),
                    BLACK.stroke_width(2),
                ))?
                .label("the paper's γ (90 / 65 / 45°), crosses")
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2))
                });
        }
        for (n, r) in readings.iter().enumerate() {
            let colour = Palette99::pick(n).to_rgba();
            let mut line: Vec<(f64, f64, f64)> = cells
                .iter()
                .filter(|c| &c.reading == r)
                .filter_map(|c| get(c).map(|(m, s)| (x_of(c.k, inf_at), m, s)))
                .collect();
            line.sort_by(|a, b| a.0.total_cmp(&b.0));
            let series = chart.draw_series(LineSeries::new(
                line.iter().map(|p| (p.0, p.1)),
                colour.stroke_width(3),
            ))?;
            if legend {
                series.label(r.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(3))
                });
            }
            chart.draw_series(
                line.iter()
                    .map(|p| Circle::new((p.0, p.1), 5, colour.filled())),
            )?;
            chart.draw_series(line.iter().filter(|p| p.2 > 0.0).map(|p| {
                PathElement::new(
                    vec![(p.0, p.1 - p.2), (p.0, p.1 + p.2)],
                    colour.stroke_width(2),
                )
            }))?;
        }
        if legend {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 15))
                .draw()?;
        }
    }
    Ok(())
}
