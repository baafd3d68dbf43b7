//! report.md and contact_sheet.png of a sweep, rebuilt from the run folders alone.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::report_table::{status_cell, ReportRow, COLUMNS, LEGEND};
use super::summary_csv::SceneRow;
use crate::band::run_band::{analyze, BandReport};
use crate::base::error::{Error, Result};
use crate::model::records::Event;
use crate::model::setup::Setup;
use crate::model::snapshot::Snapshot;
use crate::output;

/// Everything the report says about one run folder.
pub struct RunFacts {
    pub name: String,
    pub setup: Setup,
    pub summary: serde_json::Value,
    pub band: BandReport,
    pub final_frame: Option<PathBuf>,
    /// events.csv, read once for the band analysis and kept for the tip records.
    pub events: Vec<Event>,
    /// The last snapshot, read once for the band analysis and kept for the contact sheet's
    /// order views.
    pub snap: Snapshot,
}

pub fn facts(dir: &Path) -> Result<RunFacts> {
    let setup = output::resolved::setup_of(dir)?;
    let summary = output::summary::read(dir)?;
    let (snap_path, snap) = output::snapshots::last(dir)?;
    let events = output::events::read(dir)?;
    let band = analyze(&setup, &snap, &output::stress_strain::read(dir)?, &events);
    let frame = dir
        .join("frames")
        .join(snap_path.file_name().unwrap())
        .with_extension("png");
    Ok(RunFacts {
        events,
        name: setup.scene.name.clone(),
        final_frame: frame.exists().then_some(frame),
        setup,
        summary,
        band,
        snap,
    })
}

fn deg(g: Option<f64>) -> String {
    g.map_or("—".into(), |g| format!("{g:.0}°"))
}

/// γ of each segment, longest first, as "90 (12 mm), 45 (5 mm)".
pub fn gamma_label(b: &BandReport) -> String {
    let mut segs = b.band.segments.clone();
    segs.sort_by(|a, b| b.length_mm.total_cmp(&a.length_mm));
    if segs.is_empty() {
        return "—".into();
    }
    segs.iter()
        .map(|s| format!("{:.0}° ({:.0} mm)", s.gamma_deg, s.length_mm))
        .collect::<Vec<_>>()
        .join(", ")
}

fn mpa(v: Option<f64>) -> String {
    v.map_or("—".into(), |x| format!("{:.1}", x * 1e-6))
}

/// The table row of a run, one text per column of [`COLUMNS`].
pub fn row_cells(f: &RunFacts) -> Vec<String> {
    let s = &f.summary;
    let num = |k: &str| s.get(k).and_then(|v| v.as_f64()).unwrap_or(f64::NAN);
    vec![
        f.name.clone(),
        status_cell(
            s.get("status").and_then(|v| v.as_str()),
            s.get("compressive_steps").and_then(|v| v.as_u64()),
            f.setup.scene.loading.compressive_steps,
        ),
        f.setup.scene.cap.k_label(),
        f.setup
            .scene
            .interelement
            .ff
            .map_or(format!("{}", f.setup.scene.cap.c), |ff| {
                format!("{:.2}", ff / f.setup.derived.fs0)
            }),
        format!("{}", f.setup.scene.interelement.fb_factor),
        deg(f.band.arms.first_48.arm_gamma_deg),
        format!(
            "{} ({}, {})",
            deg(f.band.limbs.mean_gamma_deg),
            f.band.limbs.limbs.len(),
            f.band.limbs.turns.iter().filter(|t| t.at_wall).count()
        ),
        gamma_label(&f.band),
        format!("{:.1}", f.band.band.mean_thickness),
        format!("{} ({:.2})", f.band.band_elements, f.band.twice_share),
        mpa(f.band.central_onset.sigma_yy),
        if f.band.central_onset.boundary_first {
            "yes"
        } else {
            "no"
        }
        .into(),
        mpa(f.band.propagation_sigma_xx),
        format!("{}", num("compactions")),
        format!("{}", num("breaks_tension") + num("breaks_shear")),
        format!("{:.0}", num("wall_time_s")),
        format!("{:.2e}", num("element_steps_per_s")),
    ]
}

/// One folder as read for the report: its facts, or the scene and summary of a folder whose
/// facts could not be read (no snapshot, say).
enum Read {
    Facts(Box<RunFacts>),
    Parts(Option<Box<crate::scene::Scene>>, Option<serde_json::Value>),
}

/// A folder's status as the sweep's report and verdict take it: its summary's, except that a
/// run of another scene than the sweep's own (`cbdem run … --out SWEEP/scene --steps 100`
/// into the folder, a scene file edited since) is never this sweep's `complete` result.
pub const FOREIGN: &str = "not this sweep's scene";

/// Whether the scene a folder ran is the sweep's `expected` one.
pub fn same_scene(ran: &crate::scene::Scene, expected: &crate::scene::Scene) -> bool {
    let text = |s: &crate::scene::Scene| toml::to_string(s).ok();
    // A run records `output.vtk` as it ran: off where the scene has no frames to write the
    // series at (run::folder::open), so the scene asked for is compared the same way.
    let mut expected = expected.clone();
    expected.output.vtk &= expected.output.frames_every > 0;
    text(ran) == text(&expected)
}

/// The folder's status as the sweep takes it: [`FOREIGN`] where its resolved.toml is not
/// `expected`, else its summary's (None: no summary, the scene did not run).
pub fn folder_status(dir: &Path, expected: &crate::scene::Scene) -> Option<String> {
    let status = output::summary::status(dir)?;
    match output::resolved::setup_of(dir) {
        Ok(ran) if !same_scene(&ran.scene, expected) => Some(FOREIGN.to_string()),
        _ => Some(status),
    }
}

/// Writes `out/report.md`, `out/summary.csv` ([`super::summary_csv`]), `out/contact_sheet.png` (final frames, with the order frame beside
/// each state frame where the run wrote final_order.png) and `out/report.html` (see
/// [`super::report_html`]) for the runs `names` under `out`.
pub fn write(
    out: &Path,
    scenes: &[crate::scene::Scene],
    sweep_seconds: Option<f64>,
) -> Result<PathBuf> {
    let names: Vec<String> = scenes.iter().map(|s| s.name.clone()).collect();
    let names = &names[..];
    let mut md = String::from("# Sweep report\n\n");
    if let Some(s) = sweep_seconds {
        let _ = writeln!(md, "Sweep wall time: {s:.0} s ({} scenes).\n", names.len());
    }
    md += LEGEND;
    md += "\n\n";
    let _ = writeln!(md, "| {} |", COLUMNS.join(" | "));
    let _ = writeln!(md, "|{}", "---|".repeat(COLUMNS.len()));
    let mut tiles = Vec::new();
    let mut rows = Vec::new();
    // What summary.csv needs of each folder: its facts, or what could be read of it.
    let mut read: Vec<Read> = Vec::new();
    for (name, expected) in names.iter().zip(scenes) {
        let dir = out.join(name);
        match facts(&dir) {
            Ok(mut f) => {
                if !same_scene(&f.setup.scene, expected) {
                    if let Some(o) = f.summary.as_object_mut() {
                        o.insert("status".into(), FOREIGN.into());
                    }
                }
                let cells = row_cells(&f);
                let _ = writeln!(md, "| {} |", cells.join(" | "));
                if let Some(p) = f.final_frame.clone() {
                    let order = dir.join(crate::render::order::FINAL_ORDER);
                    tiles.push((f.name.clone(), p, order.exists().then_some(order)));
                }
                rows.push(ReportRow {
                    name: name.clone(),
                    // The summary facts() read, not the file again.
                    status: f
                        .summary
                        .get("status")
                        .and_then(|v| v.as_str())
                        .map(str::to_string),
                    cells: Ok(cells),
                });
                read.push(Read::Facts(Box::new(f)));
            }
            Err(e) => {
                let status = folder_status(&dir, expected);
                let row = ReportRow {
                    name: name.clone(),
                    status: status.clone(),
                    cells: Err(
                        if status.is_none() && !dir.join(output::resolved::FILE).exists() {
                            "no outputs: the scene did not run".to_string()
                        } else {
                            format!("run folder unreadable: {e}")
                        },
                    ),
                };
                let _ = writeln!(
                    md,
                    "| {name} | {} | {} |{}",
                    row.status_text(),
                    row.cells.as_ref().expect_err("an error row"),
                    "|".repeat(COLUMNS.len() - 3)
                );
                rows.push(row);
                read.push(Read::Parts(
                    output::resolved::setup_of(&dir)
                        .ok()
                        .map(|s| Box::new(s.scene)),
                    output::summary::read(&dir).ok(),
                ));
            }
        }
    }
    let csv_rows: Vec<SceneRow<'_>> = names
        .iter()
        .zip(&rows)
        .zip(&read)
        .map(|((name, row), r)| {
            let (scene, summary, band) = match r {
                Read::Facts(f) => (Some(&f.setup.scene), Some(&f.summary), Some(&f.band)),
                Read::Parts(scene, summary) => (scene.as_deref(), summary.as_ref(), None),
            };
            SceneRow {
                name,
                status: row.status.as_deref(),
                scene,
                summary,
                band,
            }
        })
        .collect();
    super::summary_csv::write(out, &csv_rows)?;
    let incomplete = rows.iter().filter(|r| !r.complete()).count();
    if incomplete > 0 {
        let _ = writeln!(
            md,
            "\n**{incomplete} of {} scenes are not complete**: their rows (status in bold) are not results.",
            rows.len()
        );
    }
    md += "\n![contact sheet](contact_sheet.png)\n";
    let report = out.join("report.md");
    std::fs::write(&report, md).map_err(|source| Error::Output {
        path: report.clone(),
        source,
    })?;
    if !tiles.is_empty() {
        shared_order(out, &read, &mut tiles)?;
        contact_sheet(&out.join("contact_sheet.png"), &tiles)?;
    }
    super::report_html::write(out, &rows, sweep_seconds)?;
    Ok(report)
}

/// Where the contact sheet's order views, drawn again over one colour map, go.
pub const SHARED_ORDER: &str = "contact_sheet_order";

/// Draws the order view of every tile that has one again, over one colour map for the whole
/// sweep (its earliest to its latest first compaction) into `out/contact_sheet_order/`, and
/// points the tiles at those: each run's own final_order.png spans its own steps, so the
/// sheet's panels would not compare.
fn shared_order(
    out: &Path,
    read: &[Read],
    tiles: &mut [(String, PathBuf, Option<PathBuf>)],
) -> Result<()> {
    let facts: Vec<&RunFacts> = read
        .iter()
        .filter_map(|r| match r {
            Read::Facts(f) => Some(f.as_ref()),
            Read::Parts(..) => None,
        })
        .collect();
    let steps: Vec<(&RunFacts, Vec<Option<u64>>)> = facts
        .iter()
        .map(|f| {
            (
                *f,
                crate::render::order::first_compaction_steps(&f.setup, &f.events),
            )
        })
        .collect();
    let all = || steps.iter().flat_map(|(_, s)| s.iter().flatten().copied());
    let (Some(lo), Some(hi)) = (all().min(), all().max()) else {
        return Ok(());
    };
    let dir = out.join(SHARED_ORDER);
    output::create_dir(&dir)?;
    for tile in tiles.iter_mut().filter(|t| t.2.is_some()) {
        let Some((f, first)) = steps.iter().find(|(f, _)| f.name == tile.0) else {
            continue;
        };
        let run_dir = out.join(&f.name);
        let mut style = output::resolved::frame_style(&run_dir).unwrap_or_default();
        style.order_range = Some([lo, hi.max(lo + 1)]);
        let frames = crate::render::Frames::still(f.snap.extent_mm, style)?;
        let path = dir.join(format!("{}.png", f.name));
        crate::render::final_pictures::order_png(&frames, &path, &f.snap, first)?;
        tile.2 = Some(path);
    }
    Ok(())
}

fn decode(path: &Path) -> Result<(u32, u32, Vec<u8>)> {
    let file = std::fs::File::open(path).map_err(|source| Error::Read {
        what: "frame",
        path: path.to_path_buf(),
        source,
    })?;
    let bad = |e: png::DecodingError| Error::Malformed {
        what: "frame",
        path: path.to_path_buf(),
        message: format!("not a PNG: {e}"),
    };
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .map_err(bad)?;
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).map_err(bad)?;
    buf.truncate(info.buffer_size());
    let rgb = match info.color_type {
        png::ColorType::Rgb => buf,
        png::ColorType::Rgba => buf.chunks(4).flat_map(|p| [p[0], p[1], p[2]]).collect(),
        other => {
            return Err(Error::Malformed {
                what: "frame",
                path: path.to_path_buf(),
                message: format!("unexpected PNG colour type {other:?}"),
            })
        }
    };
    Ok((info.width, info.height, rgb))
}

/// A decoded frame: scene name, width, height, RGB rows.
type Tile = (String, u32, u32, Vec<u8>);

/// Final frames at half size, two per row, each under its scene name; where any run wrote
/// final_order.png, one scene per row instead: its final frame, then its order frame (a blank
/// where that run has none).
fn contact_sheet(path: &Path, tiles: &[(String, PathBuf, Option<PathBuf>)]) -> Result<()> {
    crate::render::fonts();
    let load = |n: String, p: &Path| decode(p).map(|(w, h, rgb)| (n, w, h, rgb));
    let with_order = tiles.iter().any(|t| t.2.is_some());
    let mut images: Vec<Option<Tile>> = Vec::new();
    for (name, state, order) in tiles {
        images.push(Some(load(name.clone(), state)?));
        if with_order {
            images.push(match order {
                Some(p) => Some(load(format!("{name}: order of compaction"), p)?),
                None => None,
            });
        }
    }
    let cols = 2usize;
    let tile_w = images
        .iter()
        .flatten()
        .map(|i| i.1 / 2)
        .max()
        .unwrap_or(800);
    let label = 34u32;
    let rows: Vec<&[Option<Tile>]> = images.chunks(cols).collect();
    let row_h: Vec<u32> = rows
        .iter()
        .map(|r| r.iter().flatten().map(|i| i.2 / 2).max().unwrap_or(0) + label)
        .collect();
    let (w, h) = (tile_w * cols as u32, row_h.iter().sum::<u32>());
    let mut sheet = vec![255u8; (w * h * 3) as usize];
    let mut y0 = 0;
    let mut labels = Vec::new();
    for (r, row) in rows.iter().enumerate() {
        for (c, cell) in row.iter().enumerate() {
            let Some((name, iw, ih, rgb)) = cell else {
                continue;
            };
            let x0 = c as u32 * tile_w;
            labels.push((name.clone(), x0 + 10, y0 + 4));
            for y in 0..ih / 2 {
                for x in 0..(iw / 2).min(tile_w) {
                    for ch in 0..3 {
                        let at = |dy: u32, dx: u32| {
                            rgb[(((2 * y + dy) * iw + 2 * x + dx) * 3 + ch) as usize] as u32
                        };
                        let v = (at(0, 0) + at(0, 1) + at(1, 0) + at(1, 1) + 2) / 4;
                        sheet[(((y0 + label + y) * w + x0 + x) * 3 + ch) as usize] = v as u8;
                    }
                }
            }
        }
        y0 += row_h[r];
    }
    {
        let root = BitMapBackend::with_buffer(&mut sheet, (w, h)).into_drawing_area();
        let style = TextStyle::from(("sans-serif", 26).into_font()).color(&BLACK);
        for (name, x, y) in labels {
            root.draw_text(&name, &style, (x as i32, y as i32))
                .map_err(|e| Error::Output {
                    path: path.to_path_buf(),
                    source: std::io::Error::other(e.to_string()),
                })?;
        }
        root.present().map_err(|e| Error::Output {
            path: path.to_path_buf(),
            source: std::io::Error::other(e.to_string()),
        })?;
    }
    crate::render::frame::write_png(path, w, h, &sheet, png::Compression::Best)
}
