//! A sweep file: a base scene and the values to vary, expanded to one named scene per
//! combination, so that a parameter study is one table instead of one file per variant (as
//! YADE's parameter tables and LAMMPS loops are):
//!
//! ```toml
//! [sweep]
//! base = "../small_k2.toml"     # relative to this file
//! name = "k_fb"                 # the scenes' name prefix (default: the base scene's name)
//! replicas = 0                  # as --replicas, for every scene of the file
//! [sweep.axes]                  # every combination of these (a grid)
//! "cap.k" = [0.5, 1, 2]
//! "interelement.fb_factor" = [1, 2]
//! [sweep.zip]                   # varied together, one value of each per scene (same lengths)
//! "loading.substeps" = [25, 50]
//! "loading.compressive_steps" = [36000, 18000]
//! [sweep.set]                   # the same for every scene
//! "loading.compressive_steps" = 3000
//! ```
//!
//! A scene's name is the prefix and, in key order, each varied key's last part with its value
//! (`k_fb_k0.5_fb_factor1`): it depends on its own values alone, so adding a value to an axis
//! adds scenes and renames none, and each keeps its folder.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::base::error::{Error, Result};
use crate::scene::Scene;

/// Most scenes in one sweep, replicas included (each holds its lattice from the start).
pub const MAX_SCENES: usize = 5000;

/// The `[sweep]` table.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepTable {
    base: PathBuf,
    name: Option<String>,
    #[serde(default)]
    replicas: u32,
    #[serde(default)]
    axes: BTreeMap<String, Vec<toml::Value>>,
    #[serde(default)]
    zip: BTreeMap<String, Vec<toml::Value>>,
    #[serde(default)]
    set: BTreeMap<String, toml::Value>,
}

#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    sweep: SweepTable,
}

/// A sweep file's scenes, and the replicas its `[sweep]` asks for.
#[derive(Debug, Clone)]
pub struct Expanded {
    pub scenes: Vec<Scene>,
    pub replicas: u32,
}

/// Whether the TOML text is a sweep file (it has a `[sweep]` table) rather than a scene.
pub fn is_sweep(text: &str) -> bool {
    text.parse::<toml::Table>()
        .is_ok_and(|t| t.contains_key("sweep"))
}

/// The scenes of the sweep file at `path` (its text `text`), every one validated; an error
/// names the file, and the scene where one is at fault.
pub fn expand(path: &Path, text: &str) -> Result<Expanded> {
    let bad = |message: String| Error::Toml {
        path: path.to_path_buf(),
        message,
    };
    let file: File = toml::from_str(text).map_err(|e| bad(e.to_string()))?;
    let t = file.sweep;
    let base_path = path.parent().unwrap_or(Path::new(".")).join(&t.base);
    let base_text = Scene::read_text(&base_path).map_err(|e| {
        bad(format!(
            "its base scene {} cannot be read: {e}",
            base_path.display()
        ))
    })?;
    if is_sweep(&base_text) {
        return Err(bad(format!(
            "its base {} is a sweep file itself: a base is a scene",
            base_path.display()
        )));
    }
    // Named by line and column, not quoted: a base path that names some unrelated file (a
    // key, a password file) must not have its text echoed to a terminal or a job log.
    let base: toml::Table = base_text.parse().map_err(|e: toml::de::Error| {
        let at = e.span().map_or(String::new(), |r| {
            let before = base_text.get(..r.start).unwrap_or("");
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            format!(" at line {line}, column {column}")
        });
        bad(format!(
            "its base {} is not a scene: not valid TOML{at} ({})",
            base_path.display(),
            e.message()
        ))
    })?;
    let base_name = base
        .get("name")
        .and_then(|v| v.as_str())
        .map(str::to_string)
        .or_else(|| {
            base_path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
        })
        .unwrap_or_else(|| "scene".into());
    let prefix = t.name.clone().unwrap_or(base_name);
    for (key, values) in t.axes.iter().chain(&t.zip) {
        if values.is_empty() {
            return Err(bad(format!("sweep axis \"{key}\" has no values")));
        }
    }
    if let Some(key) = t.zip.keys().find(|k| t.axes.contains_key(*k)) {
        return Err(bad(format!(
            "\"{key}\" is both an axis and a zipped axis: name it once"
        )));
    }
    // Each key varied or set once, and never one inside another ("cap" and "cap.k"): the
    // later would silently undo the earlier.
    let keys: Vec<&String> = t
        .axes
        .keys()
        .chain(t.zip.keys())
        .chain(t.set.keys())
        .collect();
    for (n, a) in keys.iter().enumerate() {
        if a.as_str() == "name" || a.split('.').next() == Some("provenance") {
            return Err(bad(format!(
                "\"{a}\" cannot be swept or set: the name is the sweep's, and a scene loader ignores [provenance]"
            )));
        }
        for b in &keys[n + 1..] {
            let inside = |x: &str, y: &str| y.starts_with(&format!("{x}."));
            if a == b || inside(a, b) || inside(b, a) {
                return Err(bad(format!(
                    "\"{a}\" and \"{b}\" both set one value: name each key once, in one of axes, zip or set"
                )));
            }
        }
    }
    let zip_len = t.zip.values().next().map_or(1, Vec::len);
    if let Some((key, v)) = t.zip.iter().find(|(_, v)| v.len() != zip_len) {
        return Err(bad(format!(
            "the zipped axes need the same number of values: \"{key}\" has {}, the first {zip_len}",
            v.len()
        )));
    }
    // One dimension per axis and one for the zipped axes together.
    let mut dims: Vec<usize> = t.axes.values().map(Vec::len).collect();
    dims.push(zip_len);
    let total = dims.iter().try_fold(1usize, |n, &d| n.checked_mul(d));
    match total {
        Some(n) if n <= MAX_SCENES => {}
        _ => {
            return Err(Error::TooLarge {
                what: format!("sweep file {}", path.display()),
                value: format!(
                    "{} combinations",
                    dims.iter()
                        .map(|d| d.to_string())
                        .collect::<Vec<_>>()
                        .join(" × ")
                ),
                allowed: format!("at most {} scenes in one sweep", MAX_SCENES),
            })
        }
    }
    let varied: Vec<&String> = t.axes.keys().chain(t.zip.keys()).collect();
    let labels = labels(&varied);
    let mut scenes: Vec<Scene> = Vec::with_capacity(total.unwrap_or(0));
    for index in 0..total.unwrap_or(0) {
        // The combination `index`: the last dimension fastest.
        let mut pick = Vec::with_capacity(dims.len());
        let mut rest = index;
        for &d in dims.iter().rev() {
            pick.push(rest % d);
            rest /= d;
        }
        pick.reverse();
        let mut values: BTreeMap<&String, &toml::Value> = BTreeMap::new();
        for ((key, vals), &p) in t.axes.iter().zip(&pick) {
            values.insert(key, &vals[p]);
        }
        let z = pick[dims.len() - 1];
        for (key, vals) in &t.zip {
            values.insert(key, &vals[z]);
        }
        let mut table = base.clone();
        for (key, value) in &t.set {
            set(&mut table, key, value.clone()).map_err(&bad)?;
        }
        let mut name = prefix.clone();
        for key in &varied {
            let value = values[key];
            set(&mut table, key, value.clone()).map_err(&bad)?;
            name.push('_');
            name.push_str(&labels[*key]);
            name.push_str(&value_label(value));
        }
        table.insert("name".into(), toml::Value::String(name.clone()));
        let text = toml::to_string(&table).map_err(|e| bad(e.to_string()))?;
        let scene = Scene::parse(&text, &name).map_err(|e| Error::SweepScene {
            file: path.to_path_buf(),
            scene: name.clone(),
            // The scene text is this file's making: its parse error alone, not "<text>".
            message: match e {
                Error::Toml { message, .. } => message,
                e => e.to_string(),
            },
        })?;
        if let Some(other) = scenes.iter().find(|s| s.name == scene.name) {
            return Err(bad(format!(
                "two combinations give the scene name {}: values that read alike (1 and 1.0, \"a/b\" and \"a-b\") must differ in the name",
                other.name
            )));
        }
        scenes.push(scene);
    }
    Ok(Expanded {
        scenes,
        replicas: t.replicas,
    })
}

/// Sets the dotted `key` (`"cap.k"`) in `table`, making the tables on the way.
fn set(table: &mut toml::Table, key: &str, value: toml::Value) -> std::result::Result<(), String> {
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!("\"{key}\" is not a scene key such as \"cap.k\""));
    }
    let (last, path) = parts.split_last().expect("split gives one part at least");
    let mut at = table;
    for p in path {
        at = at
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| {
                format!("\"{key}\": \"{p}\" is a value in the base scene, not a table")
            })?;
    }
    at.insert(last.to_string(), value);
    Ok(())
}

/// The label of each varied key in scene names: its last part, or the whole key (dots as
/// dashes) where two keys share a last part.
fn labels(keys: &[&String]) -> BTreeMap<String, String> {
    let last = |k: &str| k.rsplit('.').next().unwrap_or(k).to_string();
    keys.iter()
        .map(|k| {
            let shared = keys.iter().filter(|o| last(o) == last(k)).count() > 1;
            let label = if shared { k.replace('.', "-") } else { last(k) };
            (k.to_string(), label)
        })
        .collect()
}

/// A value as it reads in a name: `0.5`, `2` (a float that is whole as an integer), `true`,
/// a string as it is, an array's items joined by `-`.
fn value_label(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) if f.fract() == 0.0 && f.abs() < 1e15 => format!("{}", *f as i64),
        toml::Value::Float(f) => format!("{f}"),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::String(s) => s.replace(['/', ' '], "-"),
        toml::Value::Array(a) => a.iter().map(value_label).collect::<Vec<_>>().join("-"),
        other => other.to_string().replace(['/', ' ', '"'], ""),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_the_values_and_a_shared_last_part_takes_the_whole_key() {
        let a = "cap.k".to_string();
        let b = "interelement.fb_factor".to_string();
        let c = "walls.k".to_string();
        let l = labels(&[&a, &b, &c]);
        assert_eq!(l["cap.k"], "cap-k");
        assert_eq!(l["walls.k"], "walls-k");
        assert_eq!(l["interelement.fb_factor"], "fb_factor");
        assert_eq!(value_label(&toml::Value::Float(1.0)), "1");
        assert_eq!(value_label(&toml::Value::Float(0.5)), "0.5");
        assert_eq!(value_label(&toml::Value::Integer(3)), "3");
    }

    #[test]
    fn a_key_through_a_value_is_refused() {
        let mut t: toml::Table = "[cap]\nk = 2\n".parse().unwrap();
        assert!(set(&mut t, "cap.k.x", toml::Value::Integer(1)).is_err());
        assert!(set(&mut t, "cap..k", toml::Value::Integer(1)).is_err());
        set(&mut t, "loading.substeps", toml::Value::Integer(25)).unwrap();
        assert_eq!(t["loading"]["substeps"].as_integer(), Some(25));
    }
}
