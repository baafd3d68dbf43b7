//! A finished run in its folder: the band analysis, the final pictures, the error check, the
//! movie closed and every file written; a complete run's checkpoint removed.

use std::path::Path;

use super::{FrameReport, Opened, RunOutput};
use crate::band::{run_band, tip};
use crate::base::error::{Error, Result};
use crate::base::observe::Observer;
use crate::engine::checkpoint;
use crate::engine::Engine;
use crate::model::setup::Setup;
use crate::model::snapshot::Snapshot;
use crate::output::{self, events, resolved, stress_strain};
use crate::render::{plot, FrameStyle, Frames};
use crate::studies::error_check;

/// A finished run's band analysis, final pictures, error check, movie and files; a complete
/// run's checkpoint removed.
#[expect(clippy::too_many_arguments, reason = "the run's options, taken apart")]
pub(super) fn finish(
    setup: &Setup,
    engine: &mut dyn Engine,
    out_dir: &Path,
    style: FrameStyle,
    opened: &Opened,
    mut output: RunOutput,
    frames: Option<Frames>,
    observer: &dyn Observer,
) -> Result<(RunOutput, FrameReport)> {
    // An unstable run's final state is no band, nor is the diverged state a guard stopped:
    // they are reported, not analysed.
    let analysed = !matches!(output.summary.status.as_str(), "unstable" | "stopped");
    if let Some(last) = output.rows.last().filter(|_| analysed) {
        let snap = Snapshot::new(setup, &engine.state_f64(), last);
        let band = run_band::analyze(setup, &snap, &output.rows, &output.events);
        crate::render::final_pictures::write(
            setup,
            out_dir,
            &snap,
            &output.events,
            &band,
            frames.as_ref(),
            style,
        )
        .unwrap_or_else(|e| {
            observer.note(&format!(
                "{}: final_order.png and final_analysis.png skipped: {e}",
                setup.scene.name
            ))
        });
        output.summary.band = Some(band);
    }
    // What the run cost is in the summary; how far it is from float64 at a finer dt is this.
    output.summary.error_check = error_check::check(setup, &output.rows, 0.05)?;
    let mut rep = FrameReport {
        frames: frames.as_ref().map_or(0, |f| f.count),
        gif_seconds: 0.0,
    };
    let gif_start = std::time::Instant::now();
    if let Some(f) = frames {
        f.finish()?;
    }
    rep.gif_seconds = gif_start.elapsed().as_secs_f64();
    write_outputs(out_dir, setup, opened, style, &output)?;
    if matches!(output.summary.status.as_str(), "complete" | "unstable") {
        let path = checkpoint::path(out_dir);
        match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(Error::Output { path, source: e })
            }
            _ => {}
        }
    }
    Ok((output, rep))
}

/// The files of a finished run: resolved.toml, the two CSVs whole, summary.json, tip.csv and
/// the stress–strain plot.
fn write_outputs(
    dir: &Path,
    setup: &Setup,
    opened: &Opened,
    style: FrameStyle,
    out: &RunOutput,
) -> Result<()> {
    output::create_dir(dir)?;
    let s = &out.summary;
    let ran = resolved::Ran {
        backend: &s.backend,
        // The run's length, not the steps done: the recorded scene reruns the run, and a
        // stopped run's summary says where it stopped.
        compressive_steps: opened.recorded.loading.compressive_steps,
        style,
        date: &opened.date,
        checkpoint_every: opened.checkpoint_every,
    };
    resolved::write(dir, setup, &opened.recorded, ran)?;
    output::write(
        &dir.join(stress_strain::FILE),
        &stress_strain::csv(&out.rows, setup.scene.output.every),
    )?;
    output::write(&dir.join(events::FILE), &events::csv(&out.events))?;
    output::summary::write(dir, s)?;
    let tips = tip::records(setup, &out.events);
    output::write(&dir.join("tip.csv"), &tip::csv(&tips))?;
    // The onset the summary leads with, the central one; the boundary's drops apart.
    let eps_at = |cs: u64| {
        out.rows
            .get((cs as usize).saturating_sub(1))
            .map_or(f64::NAN, |r| r.eps_yy)
    };
    let marks = match &s.band {
        Some(b) => plot::Marks {
            central: b.central_onset.eps_yy.zip(b.central_onset.sigma_yy),
            first_compaction: None,
            boundary: b
                .central_onset
                .boundary_drops
                .iter()
                .map(|d| (eps_at(d.compressive_step), d.sigma_yy_event))
                .collect(),
        },
        None => plot::Marks {
            first_compaction: s.onset_eps_yy.zip(s.onset_sigma_yy),
            ..plot::Marks::default()
        },
    };
    plot::stress_strain_png(
        &dir.join("stress_strain.png"),
        &format!("{} — {}", setup.scene.name, s.backend),
        &out.rows,
        &marks,
    )
}
