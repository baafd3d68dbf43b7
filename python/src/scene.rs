//! `cbdem.Scene`: a validated scene, and the table it was given as.

use std::path::{Path, PathBuf};

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{py_err, table_to_py, to_table, to_toml};

/// A validated scene (every default filled in), built from a scene file, a dict shaped as the
/// TOML, or another scene with some values changed.
#[pyclass(module = "cbdem._native", frozen)]
#[derive(Clone)]
pub struct Scene {
    /// What was given, as a scene file would hold it (its name always set). Changes apply to
    /// this and are validated again, so that a default that follows another value (the seeds'
    /// places follow the lattice's size) follows the changed value too.
    pub given: toml::Table,
    pub scene: cbdem::scene::Scene,
}

impl Scene {
    /// Validates `given` as a scene file's table; `default_name` where it names none.
    fn of(mut given: toml::Table, default_name: &str) -> PyResult<Scene> {
        // Through the text, as a file is read: the same parser, the same messages.
        let text = toml::to_string(&given)
            .map_err(|e| PyValueError::new_err(format!("scene: not a TOML table: {e}")))?;
        let scene = cbdem::scene::Scene::parse(&text, default_name).map_err(|e| match e {
            cbdem::base::error::Error::Toml { message, .. } => {
                PyValueError::new_err(toml_fault(&text, &message))
            }
            other => py_err(other),
        })?;
        given.insert("name".into(), toml::Value::String(scene.name.clone()));
        Ok(Scene { given, scene })
    }

    /// The given table as a scene file, for `cbdem run` to read.
    pub fn file_text(&self) -> String {
        toml::to_string(&self.given).expect("a table that validated serialises")
    }

    /// Writes the scene file into `dir`, named after the scene.
    pub fn write_into(&self, dir: &Path) -> std::io::Result<PathBuf> {
        let path = dir.join(format!("{}.toml", self.scene.name));
        std::fs::write(&path, self.file_text())?;
        Ok(path)
    }
}

#[pymethods]
impl Scene {
    /// Reads and validates a scene file (its name defaults to the file's stem).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Scene> {
        let scene = py
            .detach(|| cbdem::scene::Scene::load(&path))
            .map_err(py_err)?;
        let text = std::fs::read_to_string(&path).map_err(|e| {
            pyo3::exceptions::PyOSError::new_err(format!("{}: {e}", path.display()))
        })?;
        let mut given: toml::Table = text
            .parse()
            .map_err(|e| PyValueError::new_err(format!("{}: {e}", path.display())))?;
        // A run folder's resolved.toml is a scene; what ran it is no part of the scene.
        given.remove("provenance");
        given.insert("name".into(), toml::Value::String(scene.name.clone()));
        Ok(Scene { given, scene })
    }

    /// Parses and validates scene text (TOML); `name` where the text names none.
    #[staticmethod]
    #[pyo3(signature = (text, name = "scene"))]
    fn parse(text: &str, name: &str) -> PyResult<Scene> {
        let mut given: toml::Table = text
            .parse()
            .map_err(|e| PyValueError::new_err(format!("scene: {e}")))?;
        given.remove("provenance");
        Scene::of(given, name)
    }

    /// A scene from a dict shaped as the TOML: `{"cap": {"k": 2}, "lattice": {...}, ...}`.
    #[staticmethod]
    #[pyo3(signature = (d, name = "scene"))]
    fn from_dict(d: &Bound<'_, PyDict>, name: &str) -> PyResult<Scene> {
        Scene::of(to_table("", d)?, name)
    }

    /// A new scene with these values changed, validated: dotted keys (`"cap.k"`,
    /// `"material.nu"`), given as a dict, as keywords (`**{"cap.k": 2}`), or both. A value of
    /// None removes the key, so that its default applies again.
    #[pyo3(signature = (changes = None, **more))]
    fn with_(
        &self,
        changes: Option<&Bound<'_, PyDict>>,
        more: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Scene> {
        let mut given = self.given.clone();
        for d in changes.into_iter().chain(more) {
            for (k, v) in d.iter() {
                let key: String = k.extract().map_err(|_| {
                    PyValueError::new_err("Scene.with_: keys are dotted field names (str)")
                })?;
                let value = if v.is_none() {
                    None
                } else {
                    Some(to_toml(&key, &v)?)
                };
                set(&mut given, &key, value)?;
            }
        }
        Scene::of(given, &self.scene.name)
    }

    #[getter]
    fn name(&self) -> &str {
        &self.scene.name
    }

    /// Compressive steps of the whole run (`loading.compressive_steps`).
    #[getter]
    fn compressive_steps(&self) -> u64 {
        self.scene.loading.compressive_steps
    }

    /// The scene as it runs, every default filled in, as TOML: a scene file that runs the same.
    fn to_toml(&self) -> String {
        toml::to_string(&self.scene).expect("the scene is plain data")
    }

    /// The scene as a dict: with every default filled in (`resolved=True`), or only what was
    /// given (`resolved=False`), which `Scene.from_dict` takes back.
    #[pyo3(signature = (resolved = true))]
    fn to_dict<'py>(&self, py: Python<'py>, resolved: bool) -> PyResult<Bound<'py, PyDict>> {
        if resolved {
            let t = toml::Table::try_from(&self.scene)
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
            table_to_py(py, &t)
        } else {
            table_to_py(py, &self.given)
        }
    }

    fn __repr__(&self) -> String {
        let s = &self.scene;
        format!(
            "Scene({:?}: {} × {} elements, k = {}, {} compressive steps)",
            s.name, s.lattice.rows, s.lattice.columns, s.cap.k, s.loading.compressive_steps
        )
    }
}

/// The TOML parser's message about `text` (which this module wrote from a table, and which the
/// caller never saw) as a field's fault: its line and column say nothing to the caller, so the
/// field is named from the line's key and the table above it.
fn toml_fault(text: &str, message: &str) -> String {
    let why = message.trim_end().lines().last().unwrap_or(message);
    let line = message
        .split("at line ")
        .nth(1)
        .and_then(|rest| rest.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|n| n.parse::<usize>().ok());
    let lines: Vec<&str> = text.lines().collect();
    let Some(n) = line.filter(|&n| n >= 1 && n <= lines.len()) else {
        return format!("scene: {message}");
    };
    let key = lines[n - 1].split('=').next().unwrap_or("").trim();
    let table = lines[..n - 1]
        .iter()
        .rev()
        .map(|l| l.trim())
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']'));
    let field = match table {
        Some(t) if !key.is_empty() => format!("{t}.{key}"),
        Some(t) => t.to_string(),
        None => key.to_string(),
    };
    format!("scene field `{field}`: {why}")
}

/// Sets (or with `None` removes) the dotted `key` in `t`, making the tables on its way.
fn set(t: &mut toml::Table, key: &str, value: Option<toml::Value>) -> PyResult<()> {
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(PyValueError::new_err(format!(
            "scene field `{key}`: not a dotted field name such as \"cap.k\""
        )));
    }
    let (last, tables) = parts.split_last().expect("split gives one part at least");
    let mut here = t;
    for (i, p) in tables.iter().enumerate() {
        let entry = here
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        here = match entry {
            toml::Value::Table(inner) => inner,
            _ => {
                return Err(PyValueError::new_err(format!(
                    "scene field `{}` is a value, not a table: `{key}` cannot be set",
                    parts[..=i].join(".")
                )))
            }
        };
    }
    match value {
        Some(v) => {
            here.insert(last.to_string(), v);
        }
        None => {
            here.remove(*last);
        }
    }
    Ok(())
}
