//! The output folder: resolved.toml, stress_strain.csv, events.csv, summary.json.

use std::path::Path;

use serde::Serialize;

use crate::engine::{Event, EventKind};
use crate::error::{Error, Result};
use crate::measure::Row;
use crate::params::Derived;
use crate::run::RunOutput;
use crate::scene::Scene;
use crate::setup::Setup;
use crate::switches::Switches;

#[derive(Serialize)]
struct Resolved<'a> {
    scene: &'a Scene,
    derived: &'a Derived,
    switches: &'a Switches,
    run: RunInfo<'a>,
}

#[derive(Serialize)]
struct RunInfo<'a> {
    backend: &'a str,
    compressive_steps: u64,
    time_steps: u64,
}

/// Writes `text` to `path` through a temporary file and a rename, so a reader (or an
/// interrupted run) never sees half a file.
pub fn write(path: &Path, text: &str) -> Result<()> {
    write_bytes(path, text.as_bytes())
}

/// [`write`] for bytes (the binary VTK files).
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path
        .file_name()
        .map_or("out".into(), |n| n.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    let err = |source| Error::Output {
        path: path.to_path_buf(),
        source,
    };
    std::fs::write(&tmp, bytes).map_err(err)?;
    std::fs::rename(&tmp, path).map_err(err)
}

/// Before the first time step: the folder exists and is writable, and it says what is running
/// (resolved.toml, and summary.json with `"status": "running"`).
pub fn write_start(dir: &Path, setup: &Setup, backend: &str, compressive_steps: u64) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Output {
        path: dir.to_path_buf(),
        source,
    })?;
    write(
        &dir.join("resolved.toml"),
        &resolved_toml(setup, backend, compressive_steps),
    )?;
    let running =
        serde_json::json!({ "scene": setup.scene.name, "backend": backend, "status": "running" });
    write(
        &dir.join("summary.json"),
        &serde_json::to_string_pretty(&running).expect("plain data"),
    )
}

/// The whole parameter set in force, derived values included.
pub fn resolved_toml(setup: &Setup, backend: &str, compressive_steps: u64) -> String {
    let r = Resolved {
        scene: &setup.scene,
        derived: &setup.derived,
        switches: &setup.switches,
        run: RunInfo {
            backend,
            compressive_steps,
            time_steps: setup.time_steps(compressive_steps),
        },
    };
    toml::to_string(&r).expect("the resolved scene is plain data")
}

pub const STRESS_STRAIN_HEADER: &str =
    "compressive_step,eps_yy,eps_xx,sigma_yy_pa,sigma_xx_pa,compacted,compactions,broken_bonds,kinetic_j\n";

/// One line of stress_strain.csv.
pub fn stress_strain_line(r: &Row) -> String {
    format!(
        "{},{:.9e},{:.9e},{:.9e},{:.9e},{},{},{},{:.6e}\n",
        r.compressive_step,
        r.eps_yy,
        r.eps_xx,
        r.sigma_yy,
        r.sigma_xx,
        r.compacted,
        r.compactions,
        r.broken_bonds,
        r.kinetic
    )
}

/// Whether row `k` of `n` goes into stress_strain.csv: every `every` compressive steps and the last.
pub fn row_kept(r: &Row, k: usize, n: usize, every: u64) -> bool {
    r.compressive_step.is_multiple_of(every) || k + 1 == n
}

pub fn stress_strain_csv(out: &RunOutput, every: u64) -> String {
    let mut s = String::from(STRESS_STRAIN_HEADER);
    let n = out.rows.len();
    for (k, r) in out.rows.iter().enumerate() {
        if row_kept(r, k, n, every) {
            s += &stress_strain_line(r);
        }
    }
    s
}

pub const EVENTS_HEADER: &str =
    "time_step,kind,index,compaction_number,fn_n,fs_n,wall,sigma_yy_pa,trigger,runner,runner_r,settled_fn_n\n";

/// One line of events.csv.
pub fn event_line(e: &Event) -> String {
    let num = |x: f64| {
        if x.is_nan() {
            String::new()
        } else {
            format!("{x:.9e}")
        }
    };
    format!(
        "{},{},{},{},{:.9e},{:.9e},{},{},{},{},{},{}\n",
        e.step,
        e.kind.name(),
        e.index,
        e.number,
        e.fn_,
        e.fs,
        e.wall
            .map_or(String::new(), |w| crate::scene::WALL_NAMES[w as usize]
                .to_string()),
        num(e.sigma_yy),
        contact_name(e.trigger),
        contact_name(e.runner),
        if e.kind == EventKind::Compaction {
            num(e.runner_r)
        } else {
            String::new()
        },
        num(e.settled_fn),
    )
}

pub fn events_csv(out: &RunOutput) -> String {
    let mut s = String::from(EVENTS_HEADER);
    for e in &out.events {
        s += &event_line(e);
    }
    s
}

/// A contact code as events.csv writes it: `b<bond>`, `wall_<name>`, or empty for none.
pub fn contact_name(code: u32) -> String {
    if code == 0 {
        String::new()
    } else if code & crate::state::WALL_EVENT != 0 {
        format!("wall_{}", crate::scene::WALL_NAMES[(code & 3) as usize])
    } else {
        format!("b{}", code - 1)
    }
}

/// The inverse of [`contact_name`].
pub fn contact_code(name: &str) -> u32 {
    if let Some(w) = name.strip_prefix("wall_") {
        crate::scene::WALL_NAMES
            .iter()
            .position(|n| *n == w)
            .map_or(0, |w| crate::state::WALL_EVENT | w as u32)
    } else if let Some(b) = name.strip_prefix('b') {
        b.parse::<u32>().map_or(0, |b| b + 1)
    } else {
        0
    }
}

/// Writes the four files into `dir` (created if needed).
pub fn write_outputs(dir: &Path, setup: &Setup, out: &RunOutput) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Output {
        path: dir.to_path_buf(),
        source,
    })?;
    write(
        &dir.join("resolved.toml"),
        &resolved_toml(setup, &out.summary.backend, out.summary.compressive_steps),
    )?;
    write(
        &dir.join("stress_strain.csv"),
        &stress_strain_csv(out, setup.scene.output.every),
    )?;
    write(&dir.join("events.csv"), &events_csv(out))?;
    write(
        &dir.join("summary.json"),
        &serde_json::to_string_pretty(&out.summary).expect("the summary is plain data"),
    )?;
    Ok(())
}
