//! Virtual laboratory tests on a scene's lattice and parameters (docs/model.md §7): the model's own E, ν,
//! tensile strength, uniaxial compressive strength and yield stress.

use std::path::Path;

use serde::Serialize;

use crate::base::error::{Error, Result};
use crate::cpu::engine::CpuEngine;
use crate::engine::drive::{drive, Flow, Hooks, Plan, StepView};
use crate::engine::Engine;
use crate::model::records::EventKind;
use crate::model::setup::Setup;
use crate::scene::material::hexagonal_layer_elastic;
use crate::scene::readings::WallStiffness;
use crate::scene::Scene;

/// One loading curve: |εyy| from the walls, |σyy| (Pa), and the lattice's own strains from
/// element displacements (so the wall contacts' compliance is not counted): εyy between the
/// top and bottom rows (shortening positive), εxx between the outermost elements (extension positive).
#[derive(Debug, Clone, Serialize, Default)]
pub struct Curve {
    pub eps_yy: Vec<f64>,
    pub sigma_yy: Vec<f64>,
    /// |σxx| (Pa) on the side walls (0 without them).
    pub sigma_xx: Vec<f64>,
    pub lattice_eps_yy: Vec<f64>,
    pub eps_xx: Vec<f64>,
    /// Index of the first point after the first bond break (the end of the elastic part).
    pub first_break: Option<usize>,
    /// σyy at the first compaction (yield test only).
    pub first_compaction_sigma: Option<f64>,
    /// Index of the point of the first compaction.
    pub first_compaction: Option<usize>,
    /// Index of the point of the first compaction inside the lattice: of an element that
    /// touches no wall, through a bond (the walls are frictionless, so a wall contact reaches
    /// its cap at Fn = Ff whatever k is).
    pub first_interior_compaction: Option<usize>,
    /// Stress drops count from this σyy up ([`drop_floor`], Pa).
    pub drop_floor: f64,
    /// Index of the running peak before the first stress drop ([`first_drop`]), as the
    /// loading went.
    pub first_drop: Option<usize>,
}

#[derive(Debug, Clone, Serialize)]
pub struct LabResult {
    pub scene: String,
    /// Input rock properties.
    pub input_young: f64,
    pub input_nu: f64,
    pub input_tensile: f64,
    pub input_ucs: f64,
    /// Plane-stress moduli of a single hexagonal layer of the scene's Kn, Ks (docs/model.md §9).
    pub layer_young: f64,
    pub layer_nu: f64,
    /// Measured on the lattice.
    pub young: f64,
    pub nu: f64,
    pub tensile: f64,
    pub ucs: f64,
    pub yield_stress: f64,
    pub ucs_curve: Curve,
    pub tension_curve: Curve,
    pub yield_curve: Curve,
}

/// Compressive steps per loading step relative to the reference wall speed: the lab tests
/// run 5× faster per compressive step than the paper's protocol (still quasi-static: the
/// kinetic energy stays below 1e-6 of the elastic energy at the elastic fit).
const SPEEDUP: f64 = 5.0;

/// The most compressive steps of one lab loading.
pub const LAB_STEPS: u64 = 20_000;

/// The lab's loading of the scene's lattice with its seeds removed: the top and bottom walls
/// compress (or pull, `tension`, gripping the outer rows) at `SPEEDUP` times the reference
/// wall speed, the side walls fixed (`sides`) or absent, the cap on or off.
pub fn lab_scene(base: &Scene, tension: bool, cap: bool, sides: bool) -> Scene {
    let mut s = base.clone();
    s.seeds.elements.clear();
    s.cap.enabled = cap;
    s.walls.sides = sides;
    s.walls.moving = vec!["bottom".into(), "top".into()];
    let step = 2.04e-9 * SPEEDUP;
    s.walls.step_y = if tension { -step } else { step };
    s.walls.step_x = 0.0;
    s.walls.servo = None;
    if tension {
        // Walls grip the outermost rows: the boundary-layer reading drives them outward.
        s.readings.wall_stiffness = WallStiffness::BoundaryLayer;
    }
    s
}

/// The element sets the lattice strains are measured on, and the curve being recorded.
struct LabHooks<'a> {
    setup: &'a Setup,
    /// Set where the state left physics ([`crate::engine::check_kinematics`]).
    diverged: Option<String>,
    /// The outermost element of every row on each side, and the bottom and top rows.
    left: Vec<usize>,
    right: Vec<usize>,
    bottom: Vec<usize>,
    top: Vec<usize>,
    span_y: f64,
    span_x: f64,
    until: Until,
    /// The running peak the next stress drop is measured from.
    watch: DropWatch,
    /// Whether each element touches a wall at the start.
    boundary: Vec<bool>,
    curve: Curve,
    peak: f64,
    compacted_for: u32,
}

impl<'a> LabHooks<'a> {
    fn new(setup: &'a Setup, until: Until) -> LabHooks<'a> {
        let lat = &setup.lattice;
        let (mut left, mut right) = (Vec::new(), Vec::new());
        for row in 0..lat.rows {
            left.push(lat.index(row, 0));
            right.push(lat.index(row, lat.row_len(row) - 1));
        }
        let bottom: Vec<usize> = (0..lat.row_len(0)).map(|c| lat.index(0, c)).collect();
        let top_row = lat.rows - 1;
        let top: Vec<usize> = (0..lat.row_len(top_row))
            .map(|c| lat.index(top_row, c))
            .collect();
        let curve = Curve {
            drop_floor: drop_floor(&setup.scene),
            ..Curve::default()
        };
        LabHooks {
            setup,
            diverged: None,
            curve,
            boundary: lat.wall_gaps().iter().map(|g| g.contains(&0.0)).collect(),
            span_y: lat.pos[top[0]][1] - lat.pos[bottom[0]][1],
            span_x: lat.width - lat.d,
            left,
            right,
            bottom,
            top,
            until,
            watch: DropWatch::default(),
            peak: 0.0,
            compacted_for: 0,
        }
    }
}

impl Hooks for LabHooks<'_> {
    fn on_step(&mut self, step: StepView<'_>, engine: &mut dyn Engine) -> Result<Flow> {
        let st = engine.state_f64();
        if let Err(e) = crate::engine::check_kinematics(self.setup, &st, step.cs, false) {
            self.diverged = Some(e.to_string());
            return Ok(Flow::Stop);
        }
        let mean = |ids: &[usize], k: usize| {
            ids.iter().map(|&i| st.kin[i].u[k]).sum::<f64>() / ids.len() as f64
        };
        let c = &mut self.curve;
        let s = step.row.sigma_yy.abs();
        c.eps_yy.push(step.row.eps_yy.abs());
        c.sigma_yy.push(s);
        c.sigma_xx.push(step.row.sigma_xx.abs());
        c.lattice_eps_yy
            .push(((mean(&self.bottom, 1) - mean(&self.top, 1)) / self.span_y).abs());
        c.eps_xx
            .push((mean(&self.right, 0) - mean(&self.left, 0)) / self.span_x);
        let events = step.events;
        if c.first_break.is_none() && events.iter().any(|e| e.kind != EventKind::Compaction) {
            c.first_break = Some(c.sigma_yy.len() - 1);
        }
        if c.first_compaction_sigma.is_none()
            && events.iter().any(|e| e.kind == EventKind::Compaction)
        {
            c.first_compaction_sigma = Some(s);
            c.first_compaction = Some(c.sigma_yy.len() - 1);
        }
        if c.first_interior_compaction.is_none()
            && events[step.new.clone()].iter().any(|e| {
                e.kind == EventKind::Compaction && e.wall.is_none() && !self.boundary[e.index]
            })
        {
            c.first_interior_compaction = Some(c.sigma_yy.len() - 1);
        }
        self.peak = self.peak.max(s);
        if self.peak > 0.0 && s < 0.5 * self.peak {
            return Ok(Flow::Stop);
        }
        if c.first_drop.is_none() {
            c.first_drop = self.watch.see(&c.sigma_yy, c.drop_floor);
        }
        let dropped = self.until == Until::Drop && c.first_drop.is_some();
        if c.first_compaction.is_some() || dropped {
            self.compacted_for += 1;
            let done = match self.until {
                Until::Peak => false,
                Until::Compaction => self.compacted_for > 200,
                Until::Drop => {
                    self.compacted_for > DROP_WINDOW
                        || (dropped && c.first_interior_compaction.is_some())
                }
            };
            if done {
                return Ok(Flow::Stop);
            }
        }
        Ok(Flow::Continue)
    }
}

/// When a lab loading ends (besides |σyy| falling below half its peak, and its step limit).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Until {
    /// At the fall after the peak.
    Peak,
    /// 200 compressive steps after the first compaction.
    Compaction,
    /// Once both the first interior compaction and the first stress drop ([`first_drop`]) are
    /// seen, or [`DROP_WINDOW`] compressive steps after the first compaction or drop.
    Drop,
}

/// Compressive steps after its first compaction or stress drop within which a confined test
/// looks for the other.
pub const DROP_WINDOW: u32 = 2000;

/// A stress drop: σyy this far below its running peak (a compaction avalanche, not the
/// wave-scale ripple of a quasi-static loading).
pub const DROP_FRACTION: f64 = 0.01;

/// Where a test's stress drops begin to count: above the servo's target, if any, and above
/// 5 % of the rock's compressive strength (`material.Cu`), so that the ripple of the first
/// steps, at stresses near zero, is not taken for a drop.
pub fn drop_floor(scene: &Scene) -> f64 {
    let target = scene.walls.servo.map_or(0.0, |s| s.pair().1);
    target.max(0.05 * scene.material.compressive)
}

/// The index of the running peak before the first stress drop of `sigma`: the first point
/// where σ lies [`DROP_FRACTION`] below the largest σ before it, that largest σ above `floor`.
pub fn first_drop(sigma: &[f64], floor: f64) -> Option<usize> {
    let mut watch = DropWatch::default();
    (1..=sigma.len()).find_map(|n| watch.see(&sigma[..n], floor))
}

/// [`first_drop`] as a curve grows: the running peak so far.
#[derive(Debug, Clone, Copy, Default)]
struct DropWatch {
    peak: usize,
}

impl DropWatch {
    /// With the last point of `sigma` new: the peak before the drop, where it is one.
    fn see(&mut self, sigma: &[f64], floor: f64) -> Option<usize> {
        let k = sigma.len().checked_sub(1)?;
        let (s, top) = (sigma[k], sigma[self.peak]);
        if s > top {
            self.peak = k;
        } else if top > floor && s < (1.0 - DROP_FRACTION) * top {
            return Some(self.peak);
        }
        None
    }
}

/// Loads until |σyy| has fallen below half its peak after the peak, or as `until` says, or
/// `max_steps`. Lateral strain from the outermost element of every row on each side;
/// vertical strain from the bottom and top rows.
pub fn load(scene: Scene, max_steps: u64, until: Until) -> Result<Curve> {
    load_with(scene, max_steps, until, 0)
}

/// [`load`] to [`LAB_STEPS`] on `threads` threads (0: the default team).
pub fn load_on(scene: Scene, until: Until, threads: usize) -> Result<Curve> {
    load_with(scene, LAB_STEPS, until, threads)
}

fn load_with(scene: Scene, max_steps: u64, until: Until, threads: usize) -> Result<Curve> {
    let setup = Setup::new(scene, false)?;
    let mut engine = CpuEngine::<f64>::new(&setup, threads);
    // A divergence is caught by the hooks' own check (non-finite values, run-away speeds; a
    // viscosity of 1000 N·s/m once gave E = NaN and a UCS of 2.6e299 MPa, reported as a
    // result), not the run's guards: past the peak a failed lattice's fragments travel more
    // than a diameter and its walls do work the energy guard would call a run-away. A signal
    // (Ctrl-C, Slurm's TERM) ends the test and the command fails: a truncated loading curve
    // is no result.
    let plan = Plan {
        guards: false,
        interruptible: true,
        ..Plan::new(max_steps)
    };
    let mut hooks = LabHooks::new(&setup, until);
    let loaded = drive(&setup, &mut engine, &plan, None, &mut hooks)?;
    let test = &setup.scene.name;
    if let Some(why) = hooks.diverged.take() {
        return Err(Error::Stopped(format!(
            "lab test {test}: {why}; no lab result was written"
        )));
    }
    if loaded.interrupted {
        return Err(Error::Stopped(format!(
            "lab test {test}: interrupted by a signal; no lab result was written"
        )));
    }
    Ok(hooks.curve)
}

/// A strength: finite and above 0 (the peak is taken from 0, so a test that never loaded
/// gives exactly 0). The envelope's Mohr–Coulomb line takes its two strengths through it too.
pub(crate) fn strength(what: &str, value: f64) -> Result<f64> {
    let v = finite(what, value)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(Error::Stopped(format!(
            "lab: the {what} came out as {v} Pa: the test never loaded the lattice; no result was written"
        )))
    }
}

/// Refuses a lab result that is not a number (a diverged or degenerate test), naming it.
fn finite(what: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::Stopped(format!(
            "lab: the {what} came out as {value}, not a measurement (a test that diverged or never loaded); no result was written"
        )))
    }
}

/// Least-squares slope of y on x over the points where y lies in [lo, hi] (absolute bounds).
pub fn slope(x: &[f64], y: &[f64], lo: f64, hi: f64) -> f64 {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(_, &v)| v >= lo && v <= hi)
        .map(|(&a, &b)| (a, b))
        .collect();
    let n = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
    let (mx, my) = (sx / n, sy / n);
    let (num, den) = pts.iter().fold((0.0, 0.0), |(a, b), p| {
        (a + (p.0 - mx) * (p.1 - my), b + (p.0 - mx).powi(2))
    });
    num / den
}

/// Smallest lattice the lab tests measure on: the strains need distinct top and bottom rows
/// and side elements, the elastic fit an interior, and a smaller lattice may never reach the
/// loading curve's end (the peak and its fall) within the tests' step limit.
pub const MIN_ROWS: usize = 4;
pub const MIN_COLUMNS: usize = 6;

/// Refuses a lattice too small for the lab tests, naming the scene's lattice field.
pub fn check_lattice(base: &Scene) -> Result<()> {
    let l = base.lattice;
    for (field, value, min) in [
        ("lattice.rows", l.rows, MIN_ROWS),
        ("lattice.columns", l.columns, MIN_COLUMNS),
    ] {
        if value < min {
            return Err(Error::Invalid {
                field: field.into(),
                value: value.to_string(),
                allowed: format!(
                    "the virtual lab tests (cbdem lab) need a lattice of at least {MIN_ROWS} rows \
                     and {MIN_COLUMNS} columns; this one is {} × {}",
                    l.rows, l.columns
                ),
            });
        }
    }
    Ok(())
}

/// Runs the three tests on the scene's lattice (seeds removed); refuses a lattice smaller than
/// [`MIN_ROWS`] × [`MIN_COLUMNS`].
pub fn run(base: &Scene) -> Result<LabResult> {
    check_lattice(base)?;
    let setup = Setup::new(base.clone(), false)?;
    let ucs_curve = load(lab_scene(base, false, false, false), LAB_STEPS, Until::Peak)?;
    let tension_curve = load(lab_scene(base, true, false, false), LAB_STEPS, Until::Peak)?;
    let yield_curve = load(
        lab_scene(base, false, true, true),
        LAB_STEPS,
        Until::Compaction,
    )?;
    // Elastic part: up to the first bond break (or the peak), between 10 % and 90 % of that stress.
    let end = ucs_curve.first_break.unwrap_or(ucs_curve.sigma_yy.len());
    let top = ucs_curve.sigma_yy[..end]
        .iter()
        .cloned()
        .fold(0.0, f64::max);
    let window: Vec<usize> = (0..end)
        .filter(|&k| ucs_curve.sigma_yy[k] >= 0.1 * top && ucs_curve.sigma_yy[k] <= 0.9 * top)
        .collect();
    let pick = |v: &[f64]| -> Vec<f64> { window.iter().map(|&k| v[k]).collect() };
    let (ey, sy, ex) = (
        pick(&ucs_curve.lattice_eps_yy),
        pick(&ucs_curve.sigma_yy),
        pick(&ucs_curve.eps_xx),
    );
    let young = slope(&ey, &sy, f64::NEG_INFINITY, f64::INFINITY);
    // ν = dεxx/dεyy (εyy shortening and εxx extension both positive).
    let nu = slope(&ey, &ex, f64::NEG_INFINITY, f64::INFINITY);
    let max = |v: &[f64]| v.iter().cloned().fold(0.0, f64::max);
    let (layer_young, layer_nu) =
        hexagonal_layer_elastic(setup.derived.kn, setup.derived.ks, base.material.d);
    Ok(LabResult {
        scene: base.name.clone(),
        input_young: base.material.young,
        input_nu: base.material.nu,
        input_tensile: base.material.tensile,
        input_ucs: base.material.compressive,
        layer_young,
        layer_nu,
        young: finite("Young's modulus E", young)?,
        nu: finite("Poisson's ratio ν", nu)?,
        tensile: strength("tensile strength", max(&tension_curve.sigma_yy))?,
        ucs: strength("UCS", max(&ucs_curve.sigma_yy))?,
        yield_stress: yield_curve.first_compaction_sigma.unwrap_or(f64::NAN),
        ucs_curve,
        tension_curve,
        yield_curve,
    })
}

/// The results beside the input properties and the single-layer formulas, as a markdown table.
pub fn table(r: &LabResult) -> String {
    let mut s = String::from("| property | input | single hexagonal layer (analytical) | measured on the lattice |\n|---|---|---|---|\n");
    s += &format!(
        "| Young's modulus E (GPa) | {:.2} | {:.2} | {:.2} |\n",
        r.input_young * 1e-9,
        r.layer_young * 1e-9,
        r.young * 1e-9
    );
    s += &format!(
        "| Poisson's ratio ν | {:.3} | {:.3} | {:.3} |\n",
        r.input_nu, r.layer_nu, r.nu
    );
    s += &format!(
        "| tensile strength Tu (MPa) | {:.2} | — | {:.2} |\n",
        r.input_tensile * 1e-6,
        r.tensile * 1e-6
    );
    s += &format!(
        "| uniaxial compressive strength (MPa) | {:.1} | — | {:.1} |\n",
        r.input_ucs * 1e-6,
        r.ucs * 1e-6
    );
    s += &format!(
        "| yield stress, sides fixed (MPa) | — | — | {:.1} |\n",
        r.yield_stress * 1e-6
    );
    s
}

/// Runs the three tests and writes their folder: lab.json, lab.md (the [`table`]) and a
/// loading-curve plot per test. Returns the results and the table.
pub fn write_folder(scene: &Scene, dir: &Path) -> Result<(LabResult, String)> {
    crate::base::files::create_dir(dir)?;
    let r = run(scene)?;
    crate::base::files::write(
        &dir.join("lab.json"),
        &serde_json::to_string_pretty(&r).expect("plain data"),
    )?;
    let pct = |c: &Curve| -> Vec<(f64, f64)> {
        c.eps_yy
            .iter()
            .zip(&c.sigma_yy)
            .map(|(e, s)| (e * 100.0, s * 1e-6))
            .collect()
    };
    let curves = [
        (
            "lab_ucs.png",
            "uniaxial compression, cap off, sides free",
            &r.ucs_curve,
        ),
        (
            "lab_tension.png",
            "uniaxial tension, walls gripping the outer rows",
            &r.tension_curve,
        ),
        (
            "lab_yield.png",
            "compression, cap on, side walls fixed",
            &r.yield_curve,
        ),
    ];
    for (file, title, c) in curves {
        crate::render::plot::curves_png(
            &dir.join(file),
            &format!("{} — {title}", scene.name),
            "|εyy| (%)",
            "|σyy| (MPa)",
            &[("σyy", pct(c))],
        )?;
    }
    let md = table(&r);
    crate::base::files::write(&dir.join("lab.md"), &md)?;
    Ok((r, md))
}

/// The most a confined test's side walls move in one compressive step, in its loading's steps
/// (SPEEDUP times the reference step): the same absolute bound as a run's default, 100
/// reference steps.
const CONFINED_MAX_MOVE: f64 = crate::scene::MAX_SERVO_MOVE / SPEEDUP;

/// Compressive steps of a confined test's hydrostatic ramp to σ3: slow enough that both
/// pairs follow it (σxx and σyy within 1 % of each other, measured on the small model at
/// 30 MPa), fast next to the loading (the 13 × 48 lattice yields in about 2500 steps).
pub const CONFINE_STEPS: u64 = 1000;

/// The lab's compression with the side walls held at `sigma3` (Pa) by the servo
/// ([`crate::model::servo`]) and the cap on or off: a biaxial test at constant confining pressure,
/// confined first (all four walls brought to σ3, then the top and bottom walls load).
pub fn confined_scene(base: &Scene, sigma3: f64, cap: bool) -> Scene {
    let mut s = lab_scene(base, false, cap, true);
    // The lattice's envelope, not the walls': a frictionless wall contact has no shear, so
    // it reaches its cap at Fn = Ff whatever k is, and at the walls' stress concentration
    // it would compact first (25.6–26.0 MPa at every σ3 and k, measured).
    s.readings.cap_on_walls = false;
    s.walls.servo = Some(crate::scene::Servo {
        sides: Some(sigma3),
        top_bottom: None,
        gain: 1.0,
        max_move: CONFINED_MAX_MOVE,
        confine_steps: CONFINE_STEPS,
    });
    s
}

#[cfg(test)]
mod drop_tests {
    use super::first_drop;

    #[test]
    fn a_drop_is_one_percent_below_the_running_peak_above_the_floor() {
        // A ripple below the floor does not count; a 0.5 % dip does not; a 2 % fall does,
        // and names the peak before it.
        let s = [0.0, 0.5, 0.4, 1.0, 5.0, 10.0, 9.96, 10.5, 11.0, 10.7, 12.0];
        assert_eq!(first_drop(&s, 2.0), Some(8));
        assert_eq!(first_drop(&s[..9], 2.0), None);
        assert_eq!(first_drop(&s, 0.1), Some(1));
        assert_eq!(first_drop(&s, 20.0), None);
    }
}
