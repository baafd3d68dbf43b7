//! TOML scene files → a validated [`Scene`] with every default filled in; every error names its field.
//!
//! A scene states only what differs from the reference model of docs/model.md §2–§5;
//! the defaults below are that model. Two things have no sensible default and
//! are required: the lattice size (`lattice.rows`, `lattice.columns`) and the
//! length of the run (`loading.compressive_steps`).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::material::Conversion;
use crate::readings::Readings;

/// The scene file as written: every value optional, unknown keys refused.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    pub name: Option<String>,
    pub description: Option<String>,
    #[serde(default)]
    pub material: MaterialFile,
    #[serde(default)]
    pub interelement: InterelementFile,
    #[serde(default)]
    pub cap: CapFile,
    #[serde(default)]
    pub lattice: LatticeFile,
    #[serde(default)]
    pub seeds: SeedsFile,
    #[serde(default)]
    pub walls: WallsFile,
    #[serde(default)]
    pub loading: LoadingFile,
    #[serde(default)]
    pub readings: Readings,
    #[serde(default)]
    pub output: OutputFile,
    pub perturbation: Option<PerturbationFile>,
}

/// A tiny reproducible jitter of the initial positions (replicas of a chaotic run).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerturbationFile {
    pub seed: Option<i64>,
    /// Largest displacement of an element from its lattice site, as a fraction of d.
    pub amplitude: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialFile {
    #[serde(rename = "E")]
    pub young: Option<f64>,
    pub nu: Option<f64>,
    #[serde(rename = "Tu")]
    pub tensile: Option<f64>,
    #[serde(rename = "Cu")]
    pub compressive: Option<f64>,
    pub mu_i: Option<f64>,
    pub rho: Option<f64>,
    pub d: Option<f64>,
    pub conversion: Option<Conversion>,
    /// Poisson's ratio the paper measured on its lattice (reading `ks = "tested_nu"`).
    pub tested_nu: Option<f64>,
}

/// Direct interelement values; each one given overrides the conversion.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InterelementFile {
    #[serde(rename = "Kn")]
    pub kn: Option<f64>,
    #[serde(rename = "Ks")]
    pub ks: Option<f64>,
    #[serde(rename = "Fb")]
    pub fb: Option<f64>,
    #[serde(rename = "Fs0")]
    pub fs0: Option<f64>,
    pub mu_p: Option<f64>,
    #[serde(rename = "Ff")]
    pub ff: Option<f64>,
    /// Factor on Fb after conversion ("stronger cement" scenes use 2).
    pub fb_factor: Option<f64>,
    /// Shear springs on (false compiles them out: Ks = 0).
    pub shear: Option<bool>,
    /// Bond breakage on (false: bonds never break).
    pub breakable: Option<bool>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CapFile {
    pub enabled: Option<bool>,
    /// Ff = c·Fs0.
    pub c: Option<f64>,
    /// Cap aspect ratio; `inf` for a cap on Fn alone.
    pub k: Option<f64>,
    /// k of equal vertical strips, left to right; overrides `k`.
    pub k_strips: Option<Vec<f64>>,
    pub epsilon: Option<f64>,
    pub max_compactions: Option<i64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatticeFile {
    pub rows: Option<i64>,
    pub columns: Option<i64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeedsFile {
    /// Factor on Ff of the seed elements.
    pub factor: Option<f64>,
    /// `[row, column]` of each seed, counted from 0 at the bottom left.
    pub elements: Option<Vec<Vec<i64>>>,
    /// A named shape at the model centre instead of `elements`.
    pub shape: Option<SeedShape>,
}

/// Seed shapes at the model centre, mirror-symmetric about its vertical axis. On a lattice
/// with an even `columns`, even rows have two central elements and odd rows one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SeedShape {
    /// Four: the two central elements of the middle row (an even row) and the central
    /// elements of the rows above and below (the paper's small model).
    Diamond,
    /// Three in a row: the central three of the odd row nearest the middle (the middle row
    /// itself when it is odd, else the one below it).
    Row3,
    /// Three in a triangle: the two central elements of the even row nearest the middle and
    /// the central element of the row above it.
    Triangle3,
}

impl SeedShape {
    /// The `[row, column]` of the shape's elements on a `rows` × `columns` lattice.
    pub fn elements(
        self,
        rows: usize,
        columns: usize,
    ) -> std::result::Result<Vec<[usize; 2]>, String> {
        if !columns.is_multiple_of(2) || columns < 4 || rows < 3 {
            return Err("seed shapes need an even lattice.columns ≥ 4 and lattice.rows ≥ 3 (a mirror-symmetric centre)".into());
        }
        let mid = rows / 2;
        let (even_mid, odd_mid) = if mid.is_multiple_of(2) {
            (mid, mid - 1)
        } else {
            (mid - 1, mid)
        };
        let c2 = columns / 2; // even rows: centre between c2 − 1 and c2; odd rows: c2 − 1
        Ok(match self {
            SeedShape::Diamond => {
                if !mid.is_multiple_of(2) {
                    return Err(format!(
                        "the diamond needs an even middle row; row {mid} of {rows} rows is odd"
                    ));
                }
                vec![
                    [mid, c2 - 1],
                    [mid, c2],
                    [mid - 1, c2 - 1],
                    [mid + 1, c2 - 1],
                ]
            }
            SeedShape::Row3 => vec![[odd_mid, c2 - 2], [odd_mid, c2 - 1], [odd_mid, c2]],
            SeedShape::Triangle3 => {
                vec![[even_mid, c2 - 1], [even_mid, c2], [even_mid + 1, c2 - 1]]
            }
        })
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallsFile {
    /// Wall stiffness Kw (N/m); overrides `readings.wall_stiffness`.
    #[serde(rename = "Kw")]
    pub kw: Option<f64>,
    /// Wall stiffness as a multiple of Kn; overrides `readings.wall_stiffness`.
    pub kw_factor: Option<f64>,
    /// Inward displacement of the top and of the bottom wall per compressive step (m).
    pub step_y: Option<f64>,
    /// Inward displacement of the left and of the right wall per compressive step (m).
    pub step_x: Option<f64>,
    /// Which walls move: any of "left", "right", "bottom", "top".
    pub moving: Option<Vec<String>>,
    /// Whether the left and right walls exist (false: sides free, as in unconfined lab tests).
    pub sides: Option<bool>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadingFile {
    pub compressive_steps: Option<i64>,
    pub substeps: Option<i64>,
    pub dt: Option<f64>,
    pub eta: Option<f64>,
    /// Gravitational acceleration (m/s², acting in −y); 0 compiles gravity out.
    pub gravity: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputFile {
    /// Compressive steps between rows of stress_strain.csv.
    pub every: Option<i64>,
    /// Compressive steps between frames (0: none).
    pub frames_every: Option<i64>,
    /// Write the VTK series (crate::vtk) at every frame.
    pub vtk: Option<bool>,
    /// zlib-compress the VTK files.
    pub vtk_compress: Option<bool>,
}

/// A validated scene: every value in force, defaults filled in.
#[derive(Debug, Clone, Serialize)]
pub struct Scene {
    pub name: String,
    pub description: String,
    pub material: Material,
    pub interelement: InterelementOverrides,
    pub cap: Cap,
    pub lattice: Lattice,
    pub seeds: Seeds,
    pub walls: Walls,
    pub loading: Loading,
    pub readings: Readings,
    pub output: Output,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub perturbation: Option<Perturbation>,
}

#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Perturbation {
    pub seed: u64,
    /// Largest jitter of an initial position, as a fraction of d (≤ 1e-6).
    pub amplitude: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct Material {
    #[serde(rename = "E")]
    pub young: f64,
    pub nu: f64,
    #[serde(rename = "Tu")]
    pub tensile: f64,
    #[serde(rename = "Cu")]
    pub compressive: f64,
    pub mu_i: f64,
    pub rho: f64,
    pub d: f64,
    pub conversion: Conversion,
    pub tested_nu: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct InterelementOverrides {
    #[serde(rename = "Kn", skip_serializing_if = "Option::is_none")]
    pub kn: Option<f64>,
    #[serde(rename = "Ks", skip_serializing_if = "Option::is_none")]
    pub ks: Option<f64>,
    #[serde(rename = "Fb", skip_serializing_if = "Option::is_none")]
    pub fb: Option<f64>,
    #[serde(rename = "Fs0", skip_serializing_if = "Option::is_none")]
    pub fs0: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mu_p: Option<f64>,
    #[serde(rename = "Ff", skip_serializing_if = "Option::is_none")]
    pub ff: Option<f64>,
    pub fb_factor: f64,
    pub shear: bool,
    pub breakable: bool,
}

#[derive(Debug, Clone, Serialize)]
pub struct Cap {
    pub enabled: bool,
    pub c: f64,
    /// Cap aspect ratio; infinity is written as `inf`.
    pub k: f64,
    pub k_strips: Vec<f64>,
    pub epsilon: f64,
    pub max_compactions: u32,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub struct Lattice {
    pub rows: usize,
    pub columns: usize,
}

#[derive(Debug, Clone, Serialize)]
pub struct Seeds {
    pub factor: f64,
    pub elements: Vec<[usize; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shape: Option<SeedShape>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Walls {
    #[serde(rename = "Kw", skip_serializing_if = "Option::is_none")]
    pub kw: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kw_factor: Option<f64>,
    pub step_y: f64,
    pub step_x: f64,
    pub moving: Vec<String>,
    pub sides: bool,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub struct Loading {
    pub compressive_steps: u64,
    pub substeps: u32,
    pub dt: f64,
    pub eta: f64,
    pub gravity: f64,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub struct Output {
    pub every: u64,
    pub frames_every: u64,
    /// Write the VTK series (`vtu/`, `run.pvd`; crate::vtk) at every frame (default false).
    pub vtk: bool,
    /// zlib-compress the VTK files (default true).
    pub vtk_compress: bool,
}

/// Most time steps (compressive steps × substeps) a scene may ask for: far beyond any run of
/// the paper (≈ 1e6), and at 1e10 element-steps/s still a day of a one-element lattice.
pub const MAX_TIME_STEPS: u64 = 10_000_000_000;

impl Loading {
    /// Time steps of the whole run, compressive steps × substeps (saturating).
    pub fn time_steps(&self) -> u64 {
        self.compressive_steps.saturating_mul(self.substeps as u64)
    }

    /// Refuses a run longer than [`MAX_TIME_STEPS`] time steps, naming `loading.compressive_steps`.
    pub fn check_time_steps(&self) -> Result<()> {
        check(
            self.time_steps() <= MAX_TIME_STEPS,
            "loading.compressive_steps",
            self.compressive_steps,
            &format!(
                "compressive_steps × loading.substeps ({} × {} = {:.3e} time steps) must be at most {:e} time steps",
                self.compressive_steps,
                self.substeps,
                self.time_steps() as f64,
                MAX_TIME_STEPS as f64
            ),
        )
    }
}

/// Wall order used everywhere (state arrays, kernels, CSV): left, right, bottom, top.
pub const WALL_NAMES: [&str; 4] = ["left", "right", "bottom", "top"];

/// Checks `ok` and otherwise names the field, its value and what is allowed.
fn check(ok: bool, field: &str, value: impl std::fmt::Display, allowed: &str) -> Result<()> {
    if ok {
        Ok(())
    } else {
        Err(Error::Invalid {
            field: field.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        })
    }
}

/// Upper bound of each physical field: far beyond any rock or any sensible model, but small
/// enough that the derived quantities (d³, Kn·d², …) stay finite in float64.
fn limit_of(field: &str) -> f64 {
    match field {
        "material.E" | "material.Tu" | "material.Cu" => 1e13,
        "material.rho" => 1e6,
        "material.d" => 1.0,
        "material.mu_i" | "interelement.mu_p" => 100.0,
        "interelement.Kn" | "interelement.Ks" | "walls.Kw" => 1e15,
        "interelement.Fb" | "interelement.Fs0" | "interelement.Ff" => 1e12,
        "walls.step_y" | "walls.step_x" => 1e-3,
        "loading.dt" => 1.0,
        "loading.gravity" => 1e4,
        _ => 1e6,
    }
}

fn positive(v: Option<f64>, default: f64, field: &str) -> Result<f64> {
    let x = v.unwrap_or(default);
    let max = limit_of(field);
    check(
        x.is_finite() && x > 0.0 && x <= max,
        field,
        x,
        &format!("must be a finite number > 0 and ≤ {max:e}"),
    )?;
    Ok(x)
}

fn non_negative(v: Option<f64>, default: f64, field: &str) -> Result<f64> {
    let x = v.unwrap_or(default);
    let max = limit_of(field);
    check(
        x.is_finite() && x >= 0.0 && x <= max,
        field,
        x,
        &format!("must be a finite number ≥ 0 and ≤ {max:e}"),
    )?;
    Ok(x)
}

fn optional_positive(v: Option<f64>, field: &str) -> Result<Option<f64>> {
    match v {
        None => Ok(None),
        Some(x) => positive(Some(x), x, field).map(Some),
    }
}

fn count(v: Option<i64>, default: Option<i64>, min: i64, field: &str, what: &str) -> Result<i64> {
    let x = match v.or(default) {
        Some(x) => x,
        None => {
            return Err(Error::Missing {
                field: field.to_string(),
                allowed: format!("required, {what}"),
            })
        }
    };
    check(x >= min && x <= u32::MAX as i64, field, x, what)?;
    Ok(x)
}

impl Scene {
    /// Reads and validates a scene file; the scene's name defaults to the file stem.
    pub fn load(path: &Path) -> Result<Scene> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into());
        Scene::parse(&text, &stem).map_err(|e| match e {
            Error::Toml { message, .. } => Error::Toml {
                path: path.to_path_buf(),
                message,
            },
            other => other,
        })
    }

    /// Parses and validates scene text; `default_name` is used when it names none.
    pub fn parse(text: &str, default_name: &str) -> Result<Scene> {
        let file: SceneFile = toml::from_str(text).map_err(|e| Error::Toml {
            path: "<text>".into(),
            message: e.to_string(),
        })?;
        Scene::resolve(file, default_name)
    }

    /// Fills in defaults and checks every value against its allowed range.
    pub fn resolve(f: SceneFile, default_name: &str) -> Result<Scene> {
        let m = &f.material;
        let conversion = m.conversion.unwrap_or_default();
        let nu = m.nu.unwrap_or(0.16);
        let limit = conversion.nu_limit();
        check(
            nu.is_finite() && (0.0..limit).contains(&nu),
            "material.nu",
            nu,
            &format!(
                "must be ≥ 0 and < {limit:.4} with conversion \"{}\" (ν ≥ {limit:.4} makes Ks ≤ 0)",
                match conversion {
                    Conversion::ThreeD => "3d",
                    Conversion::TwoD => "2d",
                }
            ),
        )?;
        let material = Material {
            young: positive(m.young, 15e9, "material.E")?,
            nu,
            tensile: positive(m.tensile, 10e6, "material.Tu")?,
            compressive: positive(m.compressive, 180e6, "material.Cu")?,
            mu_i: non_negative(m.mu_i, 1.0, "material.mu_i")?,
            rho: positive(m.rho, 2250.0, "material.rho")?,
            d: positive(m.d, 1e-3, "material.d")?,
            conversion,
            tested_nu: {
                let t = m.tested_nu.unwrap_or(0.19);
                check(
                    t.is_finite() && (0.0..1.0 / 3.0).contains(&t),
                    "material.tested_nu",
                    t,
                    "must be ≥ 0 and < 1/3 (a single hexagonal layer needs Ks > 0)",
                )?;
                t
            },
        };
        check(
            !(f.readings.ks == crate::readings::ShearStiffness::TestedNu
                && f.interelement.ks.is_some()),
            "interelement.Ks",
            f.interelement.ks.unwrap_or(0.0),
            "cannot be given with readings.ks = \"tested_nu\" (that reading sets Ks)",
        )?;

        let i = &f.interelement;
        let interelement = InterelementOverrides {
            kn: optional_positive(i.kn, "interelement.Kn")?,
            ks: match i.ks {
                None => None,
                Some(x) => Some(non_negative(Some(x), x, "interelement.Ks")?),
            },
            fb: optional_positive(i.fb, "interelement.Fb")?,
            fs0: optional_positive(i.fs0, "interelement.Fs0")?,
            mu_p: match i.mu_p {
                None => None,
                Some(x) => Some(non_negative(Some(x), x, "interelement.mu_p")?),
            },
            ff: optional_positive(i.ff, "interelement.Ff")?,
            fb_factor: positive(i.fb_factor, 1.0, "interelement.fb_factor")?,
            shear: i.shear.unwrap_or(true),
            breakable: i.breakable.unwrap_or(true),
        };

        let c = &f.cap;
        let k = c.k.unwrap_or(2.0);
        check(
            !k.is_nan() && k > 0.0,
            "cap.k",
            k,
            "must be > 0 (inf for a cap on Fn alone)",
        )?;
        let mut k_strips = c.k_strips.clone().unwrap_or_default();
        for (n, ks) in k_strips.iter().enumerate() {
            check(
                !ks.is_nan() && *ks > 0.0,
                &format!("cap.k_strips[{n}]"),
                ks,
                "must be > 0 (inf for a cap on Fn alone)",
            )?;
        }
        // Strips of one k are that k everywhere: the kernels then use it as the uniform k,
        // and resolved.toml says so instead of claiming strips the kernels would not see.
        let k = if !k_strips.is_empty() && k_strips.iter().all(|x| *x == k_strips[0]) {
            let uniform = k_strips[0];
            k_strips.clear();
            uniform
        } else {
            k
        };
        let epsilon = c.epsilon.unwrap_or(0.005);
        check(
            epsilon.is_finite() && epsilon > 0.0 && epsilon < 0.5,
            "cap.epsilon",
            epsilon,
            "must be > 0 and < 0.5 (radius shrink per compaction as a fraction of R0)",
        )?;
        let max_compactions = count(
            c.max_compactions,
            Some(2),
            0,
            "cap.max_compactions",
            "an integer ≥ 0",
        )? as u32;
        check(
            epsilon * max_compactions as f64 <= 0.5,
            "cap.max_compactions",
            max_compactions,
            "epsilon × max_compactions must not exceed 0.5 (an element would lose half its radius)",
        )?;
        let cap = Cap {
            enabled: c.enabled.unwrap_or(true),
            c: positive(c.c, 2.0, "cap.c")?,
            k,
            k_strips,
            epsilon,
            max_compactions,
        };

        let rows = count(
            f.lattice.rows,
            None,
            1,
            "lattice.rows",
            "an integer ≥ 1 (rows of the hexagonal packing)",
        )?;
        let columns = count(
            f.lattice.columns,
            None,
            2,
            "lattice.columns",
            "an integer ≥ 2 (elements in an even row; odd rows hold one fewer)",
        )?;
        check(
            rows.checked_mul(columns).is_some_and(|n| n <= 50_000_000),
            "lattice.rows",
            rows,
            "rows × columns must be at most 5e7 elements",
        )?;
        let lattice = Lattice {
            rows: rows as usize,
            columns: columns as usize,
        };

        let factor = f.seeds.factor.unwrap_or(0.1);
        check(
            factor.is_finite() && factor > 0.0,
            "seeds.factor",
            factor,
            "must be a finite number > 0 (factor on Ff of the seed elements)",
        )?;
        let mut elements: Vec<[usize; 2]> = Vec::new();
        for (n, pair) in f
            .seeds
            .elements
            .clone()
            .unwrap_or_default()
            .into_iter()
            .enumerate()
        {
            let field = format!("seeds.elements[{n}]");
            check(
                pair.len() == 2,
                &field,
                format!("{pair:?}"),
                "must be a pair [row, column]",
            )?;
            let (r, col) = (pair[0], pair[1]);
            check(
                r >= 0 && (r as usize) < lattice.rows,
                &field,
                format!("[{r}, {col}]"),
                &format!("row must be in 0..{}", lattice.rows),
            )?;
            let in_row = lattice.columns - (r as usize % 2);
            check(
                col >= 0 && (col as usize) < in_row,
                &field,
                format!("[{r}, {col}]"),
                &format!("column must be in 0..{in_row} in row {r}"),
            )?;
            check(
                !elements.contains(&[r as usize, col as usize]),
                &field,
                format!("[{r}, {col}]"),
                "each seed once (this one is listed twice)",
            )?;
            elements.push([r as usize, col as usize]);
        }
        if let Some(shape) = f.seeds.shape {
            let placed = shape
                .elements(lattice.rows, lattice.columns)
                .map_err(|why| Error::Invalid {
                    field: "seeds.shape".into(),
                    value: format!("{shape:?}"),
                    allowed: why,
                })?;
            // resolved.toml states both; a scene file gives one or the other.
            check(
                elements.is_empty() || elements == placed,
                "seeds.shape",
                format!("{shape:?}"),
                "cannot be given with different seeds.elements (one or the other)",
            )?;
            elements = placed;
        }
        let seeds = Seeds {
            factor,
            elements,
            shape: f.seeds.shape,
        };

        let w = &f.walls;
        let moving = w
            .moving
            .clone()
            .unwrap_or_else(|| WALL_NAMES.iter().map(|s| s.to_string()).collect());
        for (n, name) in moving.iter().enumerate() {
            check(
                WALL_NAMES.contains(&name.as_str()),
                &format!("walls.moving[{n}]"),
                format!("{name:?}"),
                "must be one of \"left\", \"right\", \"bottom\", \"top\"",
            )?;
        }
        check(
            !(w.kw.is_some() && w.kw_factor.is_some()),
            "walls.kw_factor",
            w.kw_factor.unwrap_or(0.0),
            "cannot be given with walls.Kw (one or the other)",
        )?;
        let walls = Walls {
            kw: optional_positive(w.kw, "walls.Kw")?,
            kw_factor: optional_positive(w.kw_factor, "walls.kw_factor")?,
            step_y: non_negative(w.step_y, 2.04e-9, "walls.step_y")?,
            step_x: non_negative(w.step_x, 6.13e-10, "walls.step_x")?,
            moving,
            sides: w.sides.unwrap_or(true),
        };

        let l = &f.loading;
        let loading = Loading {
            compressive_steps: count(
                l.compressive_steps,
                None,
                1,
                "loading.compressive_steps",
                "an integer ≥ 1",
            )? as u64,
            substeps: count(
                l.substeps,
                Some(50),
                1,
                "loading.substeps",
                "an integer ≥ 1 (time steps per compressive step)",
            )? as u32,
            dt: positive(l.dt, 4e-8, "loading.dt")?,
            eta: non_negative(l.eta, 0.5023, "loading.eta")?,
            gravity: non_negative(l.gravity, 0.0, "loading.gravity")?,
        };
        loading.check_time_steps()?;
        let output = Output {
            every: count(
                f.output.every,
                Some(10),
                1,
                "output.every",
                "an integer ≥ 1 (compressive steps per CSV row)",
            )? as u64,
            frames_every: count(
                f.output.frames_every,
                Some(500),
                0,
                "output.frames_every",
                "an integer ≥ 0 (compressive steps per frame; 0 for none)",
            )? as u64,
            vtk: f.output.vtk.unwrap_or(false),
            vtk_compress: f.output.vtk_compress.unwrap_or(true),
        };
        check(
            !(f.readings.cap_check == crate::readings::CapCheck::QuasiStatic
                && f.readings.wall_stiffness == crate::readings::WallStiffness::BoundaryLayer),
            "readings.cap_check",
            "\"quasi_static\"",
            "cannot be combined with readings.wall_stiffness = \"boundary_layer\" (a settling re-runs the compressive step, whose last time step already places the boundary layer at the next wall position)",
        )?;
        let name = f.name.unwrap_or_else(|| default_name.to_string());
        check(
            !name.is_empty()
                && name != "."
                && name != ".."
                && !name.contains(['/', '\\', '\0'])
                && !name.starts_with('.'),
            "name",
            format!("{name:?}"),
            "must be a plain file name (no path separators, not starting with '.'): it names the output folder",
        )?;
        Ok(Scene {
            name,
            description: f.description.unwrap_or_default(),
            material,
            interelement,
            cap,
            lattice,
            seeds,
            walls,
            loading,
            readings: f.readings,
            output,
            perturbation: match &f.perturbation {
                None => None,
                Some(p) => {
                    let seed = p.seed.unwrap_or(0);
                    check(seed >= 0, "perturbation.seed", seed, "an integer ≥ 0")?;
                    let amplitude = p.amplitude.unwrap_or(1e-6);
                    check(
                        amplitude.is_finite() && amplitude > 0.0 && amplitude <= 1e-6,
                        "perturbation.amplitude",
                        amplitude,
                        "must be > 0 and ≤ 1e-6 (a fraction of d: a perturbation, not a new packing)",
                    )?;
                    Some(Perturbation {
                        seed: seed as u64,
                        amplitude,
                    })
                }
            },
        })
    }

    /// Whether wall `w` (in [`WALL_NAMES`] order) moves.
    pub fn wall_moves(&self, w: usize) -> bool {
        self.wall_exists(w) && self.walls.moving.iter().any(|m| m == WALL_NAMES[w])
    }

    /// Whether wall `w` is there at all.
    pub fn wall_exists(&self, w: usize) -> bool {
        w >= 2 || self.walls.sides
    }
}
