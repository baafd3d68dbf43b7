//! resolved.toml: the whole parameter set in force (scene, derived values, kernel switches)
//! and what ran it. Its `[scene]` table reads back as the scene itself.

use std::path::Path;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::params::Derived;
use crate::scene::Scene;
use crate::setup::Setup;
use crate::style::FrameStyle;
use crate::switches::Switches;

pub const FILE: &str = "resolved.toml";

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
    build: String,
    compressive_steps: u64,
    time_steps: u64,
    /// How the frames are drawn (their cadence and the VTK series are the scene's
    /// `[output]`): what a resumed run draws its frames in.
    frames: FrameStyle,
}

/// The file's text: `scene` is `setup`'s with the run's output options in its `[output]`
/// (frames and VTK asked for on the command line), so the folder records what the run did.
pub fn toml(
    setup: &Setup,
    scene: &Scene,
    backend: &str,
    compressive_steps: u64,
    style: FrameStyle,
) -> String {
    let r = Resolved {
        scene,
        derived: &setup.derived,
        switches: &setup.switches,
        run: RunInfo {
            backend,
            build: crate::provenance::build(),
            compressive_steps,
            time_steps: setup.time_steps(compressive_steps),
            frames: style,
        },
    };
    toml::to_string(&r).expect("the resolved scene is plain data")
}

/// Writes the file into `dir`.
pub fn write(
    dir: &Path,
    setup: &Setup,
    scene: &Scene,
    backend: &str,
    compressive_steps: u64,
    style: FrameStyle,
) -> Result<()> {
    super::write(
        &dir.join(FILE),
        &toml(setup, scene, backend, compressive_steps, style),
    )
}

/// The frame style a run folder's frames were drawn in (`[run.frames]`; the default for a
/// folder from before it was recorded).
pub fn frame_style(dir: &Path) -> Result<FrameStyle> {
    let path = dir.join(FILE);
    let table: toml::Table =
        super::read(&path)?
            .parse()
            .map_err(|e: toml::de::Error| Error::Malformed {
                what: super::RUN_FILE,
                path: path.clone(),
                message: format!("not valid TOML: {e}"),
            })?;
    match table.get("run").and_then(|r| r.get("frames")) {
        None => Ok(FrameStyle::default()),
        Some(v) => v.clone().try_into().map_err(|e| Error::Malformed {
            what: super::RUN_FILE,
            path,
            message: format!("[run.frames]: {e}"),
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
    let table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| malformed(format!("not valid TOML: {e}")))?;
    let scene = table
        .get("scene")
        .ok_or_else(|| malformed("no [scene] table".into()))?;
    let scene_text = toml::to_string(scene).expect("a TOML value re-serialises");
    Scene::parse(&scene_text, "scene").map_err(|e| match e {
        Error::Toml { message, .. } => malformed(format!("[scene]: {message}")),
        other => other,
    })
}

/// The scene of a run folder, set up as it ran.
pub fn setup_of(dir: &Path) -> Result<Setup> {
    let path = dir.join(FILE);
    Setup::new(parse(&super::read(&path)?, &path)?, true)
}
