//! Everything derived from a scene before a run: interelement values, mass, wall stiffness, critical dt.

use serde::Serialize;

use crate::base::error::{Error, Result};
use crate::model::lattice::Lattice;
use crate::scene::material::{convert, Rock};
use crate::scene::readings::{ShearStiffness, WallStiffness};
use crate::scene::Scene;

/// The parameters every kernel reads, in the kernels' precision: the one record a scene
/// resolves into ([`Params::resolve`]), which the twin and the fast path read from
/// [`crate::model::state::Model`]. The GPU's uniform ([`crate::gpu::layout::GpuParams`]) is
/// this record in f32 with the buffer sizes, built by naming every field with no `..` (a
/// field added on one side only does not compile), and tests/shaders.rs checks it against the
/// WGSL `Params` member by member.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params<T> {
    pub kn: T,
    pub ks: T,
    pub fb: T,
    pub fs0: T,
    pub mu_p: T,
    pub kw: T,
    pub eta: T,
    pub mass: T,
    pub dt: T,
    /// Radius lost per compaction, ε·R0 (m).
    pub shrink: T,
    /// Gravitational acceleration (m/s², acting in −y).
    pub gravity: T,
    /// 1/k where k is uniform (0 for k = ∞; [`crate::scene::CapK::uniform_inv`]).
    pub inv_k: T,
    pub max_compactions: u32,
}

impl Params<f64> {
    /// The scene's kernel parameters: the derived interelement values, mass and shrink, the
    /// loading's damping, time step and gravity, and the cap's k and compaction limit.
    pub fn resolve(scene: &Scene, derived: &Derived) -> Params<f64> {
        Params {
            kn: derived.kn,
            ks: derived.ks,
            fb: derived.fb,
            fs0: derived.fs0,
            mu_p: derived.mu_p,
            kw: derived.kw,
            eta: scene.loading.eta,
            mass: derived.mass,
            dt: scene.loading.dt,
            shrink: derived.shrink,
            gravity: scene.loading.gravity,
            inv_k: scene.cap.resolved_k().uniform_inv(),
            max_compactions: scene.cap.max_compactions,
        }
    }
}

impl<T> Params<T> {
    /// The record in another precision, every field by name.
    pub fn map<U>(self, f: impl Fn(T) -> U) -> Params<U> {
        let Params {
            kn,
            ks,
            fb,
            fs0,
            mu_p,
            kw,
            eta,
            mass,
            dt,
            shrink,
            gravity,
            inv_k,
            max_compactions,
        } = self;
        Params {
            kn: f(kn),
            ks: f(ks),
            fb: f(fb),
            fs0: f(fs0),
            mu_p: f(mu_p),
            kw: f(kw),
            eta: f(eta),
            mass: f(mass),
            dt: f(dt),
            shrink: f(shrink),
            gravity: f(gravity),
            inv_k: f(inv_k),
            max_compactions,
        }
    }
}

/// Derived parameters in force for a run (written to resolved.toml).
#[derive(Debug, Clone, Serialize)]
pub struct Derived {
    #[serde(rename = "Kn")]
    pub kn: f64,
    #[serde(rename = "Ks")]
    pub ks: f64,
    pub mu_p: f64,
    #[serde(rename = "Fb")]
    pub fb: f64,
    #[serde(rename = "Fs0")]
    pub fs0: f64,
    /// Failure force of a regular element, Ff = c·Fs0 unless given.
    #[serde(rename = "Ff")]
    pub ff: f64,
    #[serde(rename = "Xb")]
    pub xb: f64,
    /// Wall stiffness (0 with a boundary layer).
    #[serde(rename = "Kw")]
    pub kw: f64,
    /// Element mass m = ρ·√2·d³/2 (kg), constant through compaction.
    pub mass: f64,
    /// Initial radius R0 (m).
    pub radius: f64,
    /// Effective area Ae = π d²/4 (m²).
    pub area: f64,
    /// Radius lost per compaction, ε·R0 (m).
    pub shrink: f64,
    /// Upper bound on the highest angular frequency (rad/s).
    pub omega_max: f64,
    /// Critical time step 2/ω_max of velocity Verlet (s).
    pub dt_crit: f64,
    /// dt / dt_crit of the scene.
    pub dt_fraction: f64,
    /// Number of elements and bonds.
    pub elements: usize,
    pub bonds: usize,
}

impl Derived {
    /// Derives the parameters; refuses a dt above the stability limit unless `allow_unstable`.
    pub fn new(scene: &Scene, lattice: &Lattice, allow_unstable: bool) -> Result<Derived> {
        let m = &scene.material;
        let rock = Rock {
            young: m.young,
            poisson: m.nu,
            tensile: m.tensile,
            compressive: m.compressive,
            friction: m.mu_i,
            diameter: m.d,
        };
        let conv = convert(&rock, m.conversion);
        let o = &scene.interelement;
        let kn = o.kn.unwrap_or(conv.kn);
        let ks = if !o.shear {
            0.0
        } else if scene.readings.ks == ShearStiffness::TestedNu {
            // Single hexagonal layer: ν = (Kn − Ks)/(3Kn + Ks) (docs/model.md, readings).
            let nu = m.tested_nu;
            kn * (1.0 - 3.0 * nu) / (1.0 + nu)
        } else {
            o.ks.unwrap_or(conv.ks)
        };
        let fb = o.fb.unwrap_or(conv.fb) * o.fb_factor;
        let fs0 = o.fs0.unwrap_or(conv.fs0);
        let mu_p = o.mu_p.unwrap_or(conv.mu_p);
        let ff = o.ff.unwrap_or(scene.cap.c * fs0);
        let kw = match (scene.walls.kw, scene.readings.wall_stiffness) {
            (_, WallStiffness::BoundaryLayer) => 0.0,
            (Some(kw), _) => kw,
            (None, _) if scene.walls.kw_factor.is_some() => {
                scene.walls.kw_factor.unwrap_or(1.0) * kn
            }
            (None, WallStiffness::Kn | WallStiffness::WallElements) => kn,
            (None, WallStiffness::TwoKn) => 2.0 * kn,
        };
        let d = m.d;
        let mass = m.rho * std::f64::consts::SQRT_2 * d * d * d / 2.0;
        for (name, v) in [
            ("Kn", kn),
            ("Ks", ks),
            ("Fb", fb),
            ("Fs0", fs0),
            ("mu_p", mu_p),
            ("Ff", ff),
            ("Kw", kw),
            ("m", mass),
        ] {
            if !v.is_finite() || v < 0.0 || (v == 0.0 && !matches!(name, "Ks" | "Kw" | "mu_p")) {
                return Err(Error::Invalid {
                    field: "material".into(),
                    value: format!("{name} = {v:e}"),
                    allowed:
                        "the rock properties must give finite, positive interelement parameters"
                            .into(),
                });
            }
        }
        let (omega_max, stiffest) = omega_bound(lattice, kn.max(ks), kw, mass);
        let dt_crit = 2.0 / omega_max;
        let dt = scene.loading.dt;
        if dt > dt_crit && !allow_unstable {
            return Err(Error::Unstable {
                dt,
                dt_crit,
                stiffest,
            });
        }
        // The damping −η·v is integrated explicitly: alone it multiplies a velocity by
        // 1 − η·dt/m per step, which diverges past 2 (η = 1000 N·s/m, 25 here, ran away in
        // its first compressive step). Refused from 2 on; the paper's η gives 0.0126, and the
        // 0.1-mm stress scene runs stably at 1.26 (tests/stress.rs).
        let damping = scene.loading.eta * dt / mass;
        if damping >= 2.0 && !allow_unstable {
            return Err(Error::Invalid {
                field: "loading.eta".into(),
                value: format!("{:e} N·s/m", scene.loading.eta),
                allowed: format!(
                    "η·dt/m below 2 (the explicit damping's stability limit; here {damping:.3} with dt = {dt:e} s and m = {mass:e} kg): a smaller eta or dt"
                ),
            });
        }
        Ok(Derived {
            kn,
            ks,
            mu_p,
            fb,
            fs0,
            ff,
            xb: fb / kn,
            kw,
            mass,
            radius: d / 2.0,
            area: std::f64::consts::PI * d * d / 4.0,
            shrink: scene.cap.epsilon * d / 2.0,
            omega_max,
            dt_crit,
            dt_fraction: dt / dt_crit,
            elements: lattice.len(),
            bonds: lattice.bonds.len(),
        })
    }
}

/// A guaranteed upper bound on ω_max of the lattice: by block Gershgorin,
/// λ(M⁻¹K) ≤ max_i (2·Σ_bonds k_max + Σ_walls Kw)/m_i, with k_max = max(Kn, Ks)
/// the largest eigenvalue of one bond's 2×2 stiffness block. It is a bound,
/// so dt ≤ 2/ω_bound is stable; for the reference lattice it is 0.72 of the
/// ~2.5·√(Kn/m) estimate of docs/model.md §5, i.e. conservative by 28 %.
fn omega_bound(lattice: &Lattice, k_bond: f64, kw: f64, mass: f64) -> (f64, String) {
    let mut degree = vec![0u32; lattice.len()];
    for &[i, j] in &lattice.bonds {
        degree[i as usize] += 1;
        degree[j as usize] += 1;
    }
    let gaps = lattice.wall_gaps();
    let mut best = (0.0, 0, 0);
    for i in 0..lattice.len() {
        let walls = if kw > 0.0 {
            gaps[i].iter().filter(|&&g| g == 0.0).count()
        } else {
            0
        };
        let lambda = (2.0 * degree[i] as f64 * k_bond + walls as f64 * kw) / mass;
        if lambda > best.0 {
            best = (lambda, degree[i], walls);
        }
    }
    let (lambda, bonds, walls) = best;
    (
        lambda.sqrt(),
        format!(
            "an element of mass {mass:.4e} kg with {bonds} bonds of stiffness {k_bond:.4e} N/m and {walls} wall contact(s) of {kw:.4e} N/m"
        ),
    )
}
