//! resolved.toml: the whole parameter set in force (scene, derived values, kernel switches)
//! and what ran it. Its `[scene]` table reads back as the scene itself.

use std::path::Path;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::params::Derived;
use crate::scene::Scene;
use crate::setup::Setup;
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
    compressive_steps: u64,
    time_steps: u64,
}

/// The file's text.
pub fn toml(setup: &Setup, backend: &str, compressive_steps: u64) -> String {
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

/// Writes the file into `dir`.
pub fn write(dir: &Path, setup: &Setup, backend: &str, compressive_steps: u64) -> Result<()> {
    super::write(&dir.join(FILE), &toml(setup, backend, compressive_steps))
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
