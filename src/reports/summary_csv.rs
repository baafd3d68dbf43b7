//! summary.csv of a sweep: one row per scene, for pandas or a spreadsheet. Its parameter
//! columns are the scene keys whose values differ between the sweep's scenes (a sweep file's
//! axes, or whatever differs between the scene files), as dotted keys (`cap.k`); then the
//! status and the results, in SI units named in the column (`_Pa`, `_s`, `_deg`). An empty
//! cell is a value the run does not have (no band past the seeds, or a run that did not get
//! that far).

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::band::run_band::BandReport;
use crate::base::error::Result;
use crate::scene::Scene;

pub const FILE: &str = "summary.csv";

/// What one scene contributes: each part where its folder has it.
pub struct SceneRow<'a> {
    pub name: &'a str,
    pub status: Option<&'a str>,
    pub scene: Option<&'a Scene>,
    pub summary: Option<&'a serde_json::Value>,
    pub band: Option<&'a BandReport>,
}

/// The result columns after the parameters.
pub const RESULTS: [&str; 12] = [
    "status",
    "compressive_steps",
    "arms_gamma_deg",
    "limbs_gamma_deg",
    "limbs",
    "turns_at_wall",
    "central_onset_sigma_yy_Pa",
    "boundary_first",
    "peak_sigma_yy_Pa",
    "compactions",
    "compacted_elements",
    "wall_time_s",
];

/// Writes `out/summary.csv`; returns its path.
pub fn write(out: &Path, rows: &[SceneRow<'_>]) -> Result<PathBuf> {
    let flat: Vec<BTreeMap<String, String>> = rows
        .iter()
        .map(|r| r.scene.map(flatten).unwrap_or_default())
        .collect();
    let params = varied(&flat);
    let mut csv = String::from("scene");
    for p in params.iter().map(String::as_str).chain(RESULTS) {
        csv.push(',');
        csv.push_str(&cell(p));
    }
    csv.push('\n');
    for (r, f) in rows.iter().zip(&flat) {
        csv.push_str(&cell(r.name));
        for p in &params {
            csv.push(',');
            csv.push_str(&cell(f.get(p).map_or("", String::as_str)));
        }
        for v in results(r) {
            let _ = write!(csv, ",{}", cell(&v));
        }
        csv.push('\n');
    }
    let path = out.join(FILE);
    crate::base::files::write(&path, &csv)?;
    Ok(path)
}

/// The cells of [`RESULTS`] for one scene.
fn results(r: &SceneRow<'_>) -> Vec<String> {
    let num = |k: &str| {
        r.summary
            .and_then(|s| s.get(k))
            .filter(|v| !v.is_null())
            .map_or(String::new(), |v| v.to_string())
    };
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
    let band = r.band;
    vec![
        r.status.unwrap_or("not run").to_string(),
        num("compressive_steps"),
        opt(band.and_then(|b| b.arms.first_48.arm_gamma_deg)),
        opt(band.and_then(|b| b.limbs.mean_gamma_deg)),
        band.map_or(String::new(), |b| b.limbs.limbs.len().to_string()),
        band.map_or(String::new(), |b| {
            b.limbs
                .turns
                .iter()
                .filter(|t| t.at_wall)
                .count()
                .to_string()
        }),
        opt(band.and_then(|b| b.central_onset.sigma_yy)),
        band.map_or(String::new(), |b| {
            b.central_onset.boundary_first.to_string()
        }),
        num("peak_sigma_yy"),
        num("compactions"),
        num("compacted_elements"),
        num("wall_time_s"),
    ]
}

/// The scene as dotted keys and their TOML values (`cap.k` → `2.0`), the name and the
/// description left out (the name is the first column).
fn flatten(scene: &Scene) -> BTreeMap<String, String> {
    fn walk(prefix: &str, v: &toml::Value, out: &mut BTreeMap<String, String>) {
        match v {
            toml::Value::Table(t) => {
                for (k, v) in t {
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&key, v, out);
                }
            }
            toml::Value::String(s) => {
                out.insert(prefix.to_string(), s.clone());
            }
            other => {
                out.insert(prefix.to_string(), other.to_string());
            }
        }
    }
    let mut out = BTreeMap::new();
    if let Ok(v) = toml::Value::try_from(scene) {
        walk("", &v, &mut out);
    }
    out.remove("name");
    out.remove("description");
    out
}

/// The keys whose values are not the same in every scene (a key some scenes lack included);
/// a scene whose folder holds none (it did not run) has no say.
fn varied(flat: &[BTreeMap<String, String>]) -> Vec<String> {
    let known: Vec<&BTreeMap<String, String>> = flat.iter().filter(|f| !f.is_empty()).collect();
    let keys: BTreeSet<&String> = known.iter().flat_map(|f| f.keys()).collect();
    keys.into_iter()
        .filter(|k| {
            let mut values = known.iter().map(|f| f.get(*k));
            let first = values.next().flatten();
            values.any(|v| v != first)
        })
        .cloned()
        .collect()
}

/// A CSV cell: quoted where it holds a comma, a quote or a line break (RFC 4180).
fn cell(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_keys_that_differ_are_columns_and_cells_are_quoted() {
        let lattice = "[lattice]\nrows = 3\ncolumns = 4\n[loading]\ncompressive_steps = 5\n";
        let a = Scene::parse(&format!("{lattice}[cap]\nk = 2\n"), "a").unwrap();
        let b = Scene::parse(&format!("{lattice}[cap]\nk = 0.5\n"), "b").unwrap();
        let flat = [flatten(&a), flatten(&b)];
        assert_eq!(varied(&flat), vec!["cap.k".to_string()]);
        assert_eq!(flat[1]["cap.k"], "0.5");
        assert_eq!(cell("a,b"), "\"a,b\"");
        assert_eq!(cell("say \"x\""), "\"say \"\"x\"\"\"");
        assert_eq!(cell("plain"), "plain");
    }
}
