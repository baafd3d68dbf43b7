//! TOML scene files → a validated [`Scene`] with every default filled in; every error names its field.
//!
//! A scene states only what differs from the reference model of docs/model.md §2–§5;
//! the defaults below are that model. Two things have no sensible default and
//! are required: the lattice size (`lattice.rows`, `lattice.columns`) and the
//! length of the run (`loading.compressive_steps`).
//!
//! [`file`] is the file as written; `validate` checks every field and fills the defaults.

mod file;
pub mod material;
pub mod readings;
mod validate;

pub use file::*;
pub use validate::MAX_SERVO_MOVE;

use serde::Serialize;

use crate::base::error::Result;
use crate::base::style::ColorBy;
use crate::scene::material::Conversion;
use crate::scene::readings::Readings;
use validate::check;

/// A validated scene: every value in force, defaults filled in.
#[derive(Debug, Clone, Serialize)]
pub struct Scene {
    pub name: String,
    pub description: String,
    pub material: Material,
    pub interelement: InterelementOverrides,
    pub cap: Cap,
    pub lattice: LatticeSize,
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

impl Cap {
    /// k resolved from `cap.k` and `cap.k_strips`: what every user of k asks (the kernels'
    /// per-element 1/k, the switches, the labels), so that `cap.k`, the unused default of a
    /// strips scene, is read nowhere else.
    pub fn resolved_k(&self) -> CapK {
        if self.k_strips.is_empty() {
            CapK::Uniform(self.k)
        } else {
            CapK::Strips(self.k_strips.clone())
        }
    }

    /// "0.5", "inf", "0.5/1/2/1/0.5": [`CapK::label`] of the resolved k.
    pub fn k_label(&self) -> String {
        self.resolved_k().label()
    }
}

/// The cap's aspect ratio as the kernels use it: one k everywhere, or one per vertical strip of
/// columns (two or more different values: validation folds strips of one k into the uniform k).
#[derive(Debug, Clone, PartialEq)]
pub enum CapK {
    Uniform(f64),
    Strips(Vec<f64>),
}

impl CapK {
    /// Every k in use, the strips' from left to right.
    pub fn values(&self) -> &[f64] {
        match self {
            CapK::Uniform(k) => std::slice::from_ref(k),
            CapK::Strips(ks) => ks,
        }
    }

    /// The k of the element in strip `strip` of [`CapK::values`] (0 for a uniform k).
    pub fn of_strip(&self, strip: usize) -> f64 {
        self.values()[strip.min(self.values().len() - 1)]
    }

    /// The one k where it is uniform.
    pub fn uniform(&self) -> Option<f64> {
        match self {
            CapK::Uniform(k) => Some(*k),
            CapK::Strips(_) => None,
        }
    }

    /// Whether elements differ in k (the kernels then read each element's own 1/k).
    pub fn per_element(&self) -> bool {
        self.values().windows(2).any(|w| w[0] != w[1])
    }

    /// The kernels' uniform 1/k: that of the one k, or (unused, the kernels reading each
    /// element's own) that of the first strip. 0 for k = ∞.
    pub fn uniform_inv(&self) -> f64 {
        let k = self.values()[0];
        if k.is_infinite() {
            0.0
        } else {
            1.0 / k
        }
    }

    /// "0.5", "inf", "0.5/1/2/1/0.5".
    pub fn label(&self) -> String {
        self.values()
            .iter()
            .map(|k| k.to_string())
            .collect::<Vec<_>>()
            .join("/")
    }
}

/// The lattice's size (the lattice itself is [`crate::model::lattice::Lattice`]).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct LatticeSize {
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
    #[serde(skip_serializing_if = "Option::is_none")]
    pub servo: Option<Servo>,
}

/// A resolved `[walls] servo` (written back as it is read: one of `sides`, `top_bottom`).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Servo {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sides: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub top_bottom: Option<f64>,
    pub gain: f64,
    pub max_move: f64,
    /// Confine first over this many compressive steps (0: not): both pairs are held at a
    /// stress ramped from 0 to the target (hydrostatic loading), and once both are within
    /// [`crate::model::servo::CONFINED`] of it the other pair loads by its steps.
    #[serde(skip_serializing_if = "is_zero")]
    pub confine_steps: u64,
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

impl Servo {
    /// The walls held (left and right, or bottom and top, in [`WALL_NAMES`] order) and the
    /// mean stress they are held at.
    pub fn pair(&self) -> ([usize; 2], f64) {
        match (self.sides, self.top_bottom) {
            (Some(s), _) => ([0, 1], s),
            (None, Some(s)) => ([2, 3], s),
            (None, None) => unreachable!("a resolved servo holds one pair"),
        }
    }

    /// Whether wall `w` is held by the servo.
    pub fn holds(&self, w: usize) -> bool {
        self.pair().0.contains(&w)
    }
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
    /// Write the VTK series (`vtu/`, `run.pvd`; crate::output::vtk) at every frame (default false).
    pub vtk: bool,
    /// zlib-compress the VTK files (default true).
    pub vtk_compress: bool,
    /// What the frames' colours show (default state).
    pub color_by: ColorBy,
    /// Draw broken bonds in the frames (default true).
    pub broken_bonds: bool,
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

#[cfg(test)]
mod k_tests {
    use super::*;

    const LATTICE: &str = "[lattice]\nrows = 5\ncolumns = 8\n[loading]\ncompressive_steps = 10\n";

    #[test]
    fn k_resolves_once_from_the_uniform_value_or_the_strips() {
        let strips = Scene::parse(
            &format!("{LATTICE}[cap]\nk = 1\nk_strips = [0.5, 2, inf]\n"),
            "s",
        )
        .unwrap();
        let k = strips.cap.resolved_k();
        // The strips' k, not `cap.k` (1, unused): labels, values, the element's strip.
        assert_eq!(k, CapK::Strips(vec![0.5, 2.0, f64::INFINITY]));
        assert_eq!(
            (k.label(), strips.cap.k_label()),
            ("0.5/2/inf".into(), "0.5/2/inf".into())
        );
        assert_eq!((k.of_strip(1), k.of_strip(2)), (2.0, f64::INFINITY));
        assert!(k.per_element() && k.uniform_inv() == 2.0);
        // Strips of one k are that k, uniform.
        let one =
            Scene::parse(&format!("{LATTICE}[cap]\nk = 1\nk_strips = [2, 2]\n"), "o").unwrap();
        assert_eq!(one.cap.resolved_k(), CapK::Uniform(2.0));
        let inf = Scene::parse(&format!("{LATTICE}[cap]\nk = inf\n"), "i")
            .unwrap()
            .cap
            .resolved_k();
        assert_eq!(
            (inf.label(), inf.uniform_inv(), inf.per_element()),
            ("inf".into(), 0.0, false)
        );
    }
}
