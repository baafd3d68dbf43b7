//! The scene file as written: every value optional, unknown keys refused. [`super::validate`]
//! turns it into a [`super::Scene`].

use serde::{Deserialize, Serialize};

use crate::base::style::ColorBy;
use crate::scene::material::Conversion;
use crate::scene::readings::Readings;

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
    /// What ran a run folder's resolved.toml (its build, command, date, backend, derived
    /// values and switches): accepted and ignored, so that resolved.toml is itself a scene.
    pub provenance: Option<toml::Table>,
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
    /// Stress-controlled walls (beyond the paper): `{ sides = σ3 }` or `{ top_bottom = σ }`.
    pub servo: Option<ServoFile>,
}

/// `[walls] servo`: one pair of walls held at a mean stress (Pa, compression positive) by
/// moving them under a gain, once per compressive step ([`crate::model::servo`]).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoFile {
    /// Target mean stress on the left and right walls (Pa).
    pub sides: Option<f64>,
    /// Target mean stress on the bottom and top walls (Pa).
    pub top_bottom: Option<f64>,
    /// Fraction of the stress error closed per compressive step against the walls' contact
    /// stiffness, in (0, 1] (default 1).
    pub gain: Option<f64>,
    /// Most a servo wall moves in one compressive step, in steps of the other pair's
    /// strain-controlled step, in (0, 100] (default 100).
    pub max_move: Option<f64>,
    /// Confine first, as a triaxial cell does, over this many compressive steps: both pairs
    /// follow a stress ramped from 0 to the target, and once both are within 1 % of it the
    /// other pair loads by its steps (default 0: no confining phase).
    pub confine_steps: Option<i64>,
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
    /// Write the VTK series (crate::output::vtk) at every frame.
    pub vtk: Option<bool>,
    /// zlib-compress the VTK files.
    pub vtk_compress: Option<bool>,
    /// What the frames' colours show (`cbdem run --color-by`).
    pub color_by: Option<ColorBy>,
    /// Draw broken bonds in the frames (`cbdem run --no-bonds` turns it off).
    pub broken_bonds: Option<bool>,
}
