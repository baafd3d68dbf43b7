//! resolved.toml: the scene as it ran, itself a scene (`cbdem run DIR/resolved.toml` runs it
//! again, `cbdem check` checks it), followed by what ran it in `[provenance]`, a table the
//! scene loader accepts and ignores ([`crate::scene::SceneFile::provenance`]).
//!
//! The scene is the run's, every default filled in, with the options of the command line
//! folded into it: `--steps` as `loading.compressive_steps`, `--frames-every`, `--vtk`,
//! `--color-by` and `--no-bonds` as `[output]`'s `frames_every`, `vtk`, `color_by` and
//! `broken_bonds`. `[provenance]` holds the build (version and git commit), the command line,
//! the date the run started (UTC), the backend, the run's length, `checkpoint_every` (where
//! `--checkpoint-every` was given: what a resume keeps), `[provenance.frames]` (the frame
//! style, which a resume draws its frames in), and the derived values and kernel
//! switches in force (`[provenance.derived]`, `[provenance.switches]`).
//!
//! A folder of a build before this layout holds the scene under `[scene]` and the rest
//! under `[derived]`, `[switches]` and `[run]`; [`parse`] and [`frame_style`] read both.

use std::path::Path;

use serde::Serialize;

use crate::base::error::{Error, Result};
use crate::base::style::FrameStyle;
use crate::engine::drive::CheckpointEvery;
use crate::model::params::Derived;
use crate::model::setup::Setup;
use crate::model::switches::Switches;
use crate::scene::Scene;

pub const FILE: &str = "resolved.toml";

/// What ran the run, besides the build: as the folder's run recorded it.
#[derive(Debug, Clone, Copy)]
pub struct Ran<'a> {
    /// The backend, or the backends a resumed run went through.
    pub backend: &'a str,
    pub compressive_steps: u64,
    /// How the frames are drawn: what a resumed run draws its frames in.
    pub style: FrameStyle,
    /// When the run started ([`crate::base::provenance::now_utc`]).
    pub date: &'a str,
    /// How often it writes its checkpoint: what a resume keeps unless told otherwise.
    pub checkpoint_every: CheckpointEvery,
}

#[derive(Serialize)]
struct Wrapped<'a> {
    provenance: Provenance<'a>,
}

#[derive(Serialize)]
struct Provenance<'a> {
    build: String,
    version: &'a str,
    commit: &'a str,
    command: String,
    date: &'a str,
    backend: &'a str,
    compressive_steps: u64,
    time_steps: u64,
    /// Compressive steps between checkpoints (0: none); absent: about every 2 minutes.
    #[serde(skip_serializing_if = "Option::is_none")]
    checkpoint_every: Option<u64>,
    frames: FrameStyle,
    derived: &'a Derived,
    switches: &'a Switches,
}

/// The file's text: `scene` as the run recorded it (the caller folds the command line's
/// options into it), then `[provenance]`.
pub fn toml(setup: &Setup, scene: &Scene, ran: Ran<'_>) -> String {
    let provenance = Wrapped {
        provenance: Provenance {
            build: crate::base::provenance::build(),
            version: crate::base::provenance::VERSION,
            commit: crate::base::provenance::COMMIT,
            command: crate::base::provenance::command(),
            date: ran.date,
            backend: ran.backend,
            compressive_steps: ran.compressive_steps,
            time_steps: setup.time_steps(ran.compressive_steps),
            checkpoint_every: match ran.checkpoint_every {
                CheckpointEvery::Never => Some(0),
                CheckpointEvery::Steps(n) => Some(n),
                CheckpointEvery::Seconds(_) => None,
            },
            frames: ran.style,
            derived: &setup.derived,
            switches: &setup.switches,
        },
    };
    format!(
        "# The scene of a cbdem run as it ran, defaults and command-line options folded in:\n\
         # `cbdem run` of this file runs it again. [provenance] says what ran it; a scene\n\
         # loader ignores it.\n\n{}\n{}",
        toml::to_string(scene).expect("the scene is plain data"),
        toml::to_string(&provenance).expect("the provenance is plain data")
    )
}

/// Writes the file into `dir`.
pub fn write(dir: &Path, setup: &Setup, scene: &Scene, ran: Ran<'_>) -> Result<()> {
    super::write(&dir.join(FILE), &toml(setup, scene, ran))
}

fn table(path: &Path, text: &str) -> Result<toml::Table> {
    text.parse().map_err(|e: toml::de::Error| Error::Malformed {
        what: super::RUN_FILE,
        path: path.to_path_buf(),
        message: format!("not valid TOML: {e}"),
    })
}

/// The frame style a run folder's frames were drawn in (`[provenance.frames]`, or an older
/// folder's `[run.frames]`; the default for a folder from before either was recorded).
pub fn frame_style(dir: &Path) -> Result<FrameStyle> {
    let path = dir.join(FILE);
    let table = table(&path, &super::read(&path)?)?;
    let (name, frames) = match table.get("provenance") {
        Some(p) => ("[provenance.frames]", p.get("frames")),
        None => (
            "[run.frames]",
            table.get("run").and_then(|r| r.get("frames")),
        ),
    };
    match frames {
        None => Ok(FrameStyle::default()),
        Some(v) => v.clone().try_into().map_err(|e| Error::Malformed {
            what: super::RUN_FILE,
            path,
            message: format!("{name}: {e}"),
        }),
    }
}

/// The `--checkpoint-every` a run folder's run recorded (`[provenance] checkpoint_every`):
/// `Some(n)` steps (0: none), `None` for the default of about every 2 minutes, also for a
/// folder from before it was recorded.
pub fn checkpoint_every(dir: &Path) -> Result<Option<u64>> {
    let path = dir.join(FILE);
    let table = table(&path, &super::read(&path)?)?;
    match table
        .get("provenance")
        .and_then(|p| p.get("checkpoint_every"))
    {
        None => Ok(None),
        Some(toml::Value::Integer(n)) if *n >= 0 => Ok(Some(*n as u64)),
        Some(v) => Err(Error::Malformed {
            what: super::RUN_FILE,
            path,
            message: format!(
                "[provenance] checkpoint_every = {v}: not a count of compressive steps"
            ),
        }),
    }
}

/// The scene of the file's text, as it ran (`path` names it in errors).
pub fn parse(text: &str, path: &Path) -> Result<Scene> {
    let malformed = |message: String| Error::Malformed {
        what: super::RUN_FILE,
        path: path.to_path_buf(),
        message,
    };
    let mut table = table(path, text)?;
    // No scene has a key `scene`: where there is one, the file is of the older layout.
    let (scene_text, within) = match table.remove("scene") {
        Some(scene) => (
            toml::to_string(&scene).map_err(|e| malformed(format!("[scene]: {e}")))?,
            "[scene]: ",
        ),
        None => (text.to_string(), ""),
    };
    Scene::parse(&scene_text, "scene").map_err(|e| match e {
        Error::Toml { message, .. } => malformed(format!("{within}{message}")),
        other => other,
    })
}

/// The scene of a run folder, set up as it ran.
pub fn setup_of(dir: &Path) -> Result<Setup> {
    let path = dir.join(FILE);
    Setup::new(parse(&super::read(&path)?, &path)?, true)
}
