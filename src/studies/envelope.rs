//! The lattice's macroscopic yield envelope (`cbdem lab --envelope`; beyond the paper,
//! docs/model.md "The macroscopic yield cap"): compressions of the intact lattice (seeds
//! removed, cap on) with the side walls held at each confining pressure σ3 by the servo,
//! each one's yield point in the p–q plane, an elliptical cap fitted through them, and the
//! Mohr–Coulomb line of the lattice's own uniaxial compressive and tensile strengths.
//!
//! The model is two-dimensional, so the invariants are the in-plane ones: p = (σ1 + σ3)/2,
//! q = σ1 − σ3 (σ1 the larger principal wall stress, compression positive).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use serde::Serialize;

use super::lab::{self, Curve, Until};
use crate::base::error::{Error, Result};
use crate::scene::Scene;

/// A yield point: the wall stresses at one compressive step of a confined test.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Yield {
    /// Index of the compressive step in the test's curve (from 0: step 1).
    pub point: usize,
    pub sigma1: f64,
    pub sigma3: f64,
    pub p: f64,
    pub q: f64,
}

impl Yield {
    fn at(c: &Curve, k: usize) -> Yield {
        let (a, b) = (c.sigma_yy[k], c.sigma_xx[k]);
        let (sigma1, sigma3) = (a.max(b), a.min(b));
        Yield {
            point: k,
            sigma1,
            sigma3,
            p: 0.5 * (sigma1 + sigma3),
            q: sigma1 - sigma3,
        }
    }
}

/// One confined test.
#[derive(Debug, Clone, Serialize)]
pub struct Point {
    /// The servo's target on the side walls (Pa).
    pub sigma3_target: f64,
    /// At the first compaction (often of an element against a wall).
    pub first_compaction: Option<Yield>,
    /// At the first compaction inside the lattice ([`Curve::first_interior_compaction`]).
    pub first_interior_compaction: Option<Yield>,
    /// At the running peak of σyy before its first stress drop ([`lab::first_drop`]): a
    /// compaction avalanche, or the lattice's failure where no element compacts first.
    pub first_drop: Option<Yield>,
    /// The largest side-wall stress |σxx| the test reached (Pa): below the target, the servo
    /// never confined the sample as asked ([`Point::short_of_target`]).
    pub sigma3_reached: f64,
    /// Compressive steps run.
    pub steps: usize,
    /// Wall time of this test alone (s).
    pub wall_s: f64,
}

impl Point {
    /// Whether the side walls never came within the servo's tolerance
    /// ([`crate::model::servo::CONFINED`]) of the target: the test's yield points are not at σ3.
    pub fn short_of_target(&self) -> bool {
        self.sigma3_target > 0.0
            && self.sigma3_reached < (1.0 - crate::model::servo::CONFINED) * self.sigma3_target
    }
}

/// An elliptical cap `(p − p0)²/a² + q²/b² = 1`, centred on the p axis, fitted to yield
/// points: for each centre p0 on a grid, q² = b² − (b²/a²)·(p − p0)² is linear in b² and
/// b²/a² (least squares); the centre kept is the one whose cap lies closest to the points in q.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct CapFit {
    /// Centre on the p axis (Pa).
    pub p0: f64,
    /// Half-axis along p (Pa): the cap closes the p axis at p0 + a.
    pub a: f64,
    /// Half-axis along q (Pa): the largest q on the cap.
    pub b: f64,
    /// The cap's aspect ratio a/b in this plane.
    pub aspect: f64,
    /// Root-mean-square of q − q_fit over the points (Pa).
    pub rms: f64,
    /// The best centre is the grid's leftmost: a flatter cap would fit better still, and the
    /// points lie closer to a straight line than to any centred ellipse ([`LineFit`]).
    pub at_edge: bool,
}

/// The Mohr–Coulomb line through the lattice's uniaxial tension (σ3 = −Tu, σ1 = 0) and
/// compression (σ3 = 0, σ1 = UCS): σ1 = UCS + N·σ3 with N = UCS/Tu.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct MohrCoulomb {
    pub ucs: f64,
    pub tensile: f64,
    pub n: f64,
    /// Friction angle φ, from N = (1 + sin φ)/(1 − sin φ) (degrees).
    pub friction_deg: f64,
}

impl MohrCoulomb {
    fn new(ucs: f64, tensile: f64) -> MohrCoulomb {
        let n = ucs / tensile;
        MohrCoulomb {
            ucs,
            tensile,
            n,
            friction_deg: ((n - 1.0) / (n + 1.0)).asin().to_degrees(),
        }
    }

    /// (p, q) on the line at confining pressure σ3.
    pub fn at(&self, sigma3: f64) -> (f64, f64) {
        let sigma1 = self.ucs + self.n * sigma3;
        (0.5 * (sigma1 + sigma3), sigma1 - sigma3)
    }
}

/// A straight line q = q0 − m·p fitted to yield points by least squares: what an envelope that
/// no centred ellipse fits (its best ellipse runs to the fit's flattest) is closest to.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct LineFit {
    /// q at p = 0 (Pa).
    pub q0: f64,
    /// −dq/dp.
    pub m: f64,
    /// p where the line meets the p axis (Pa): q0/m.
    pub p_end: f64,
    pub rms: f64,
}

/// The line through `pq`, where there are two or more points spread in p.
pub fn fit_line(pq: &[(f64, f64)]) -> Option<LineFit> {
    let n = pq.len() as f64;
    if pq.len() < 2 {
        return None;
    }
    let (p, q): (Vec<f64>, Vec<f64>) = pq.iter().copied().unzip();
    // NaN where the points share one p.
    let slope = lab::slope(&p, &q, f64::NEG_INFINITY, f64::INFINITY);
    if !slope.is_finite() {
        return None;
    }
    let (mx, my) = (p.iter().sum::<f64>() / n, q.iter().sum::<f64>() / n);
    let q0 = my - slope * mx;
    let rms = (pq
        .iter()
        .map(|p| (p.1 - q0 - slope * p.0).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    Some(LineFit {
        q0,
        m: -slope,
        p_end: -q0 / slope,
        rms,
    })
}

#[derive(Debug, Clone, Serialize)]
pub struct Envelope {
    pub scene: String,
    /// The cap's k where it is one value (none for a strips scene).
    pub k: Option<f64>,
    /// The cap's k as the tables and the plot show it ([`crate::scene::CapK::label`]: "2", or a
    /// strips scene's "0.5/1/2").
    pub k_label: String,
    pub points: Vec<Point>,
    /// The cap through the first compactions, the first interior compactions and the first
    /// stress drops (each where three or more points have one and the fit is an ellipse).
    pub cap_first_compaction: Option<CapFit>,
    pub cap_first_interior_compaction: Option<CapFit>,
    pub cap_first_drop: Option<CapFit>,
    /// The straight line through the first interior compactions.
    pub line_first_interior_compaction: Option<LineFit>,
    pub mohr_coulomb: MohrCoulomb,
    /// The whole study, its tests run side by side (s).
    pub wall_s: f64,
    /// Tests run at once.
    pub threads: usize,
}

/// Refuses an empty, negative or non-finite list of confining pressures, naming the flag.
pub fn check_pressures(sigma3: &[f64]) -> Result<()> {
    let bad = sigma3
        .iter()
        .find(|s| !(s.is_finite() && **s >= 0.0 && **s <= 1e12));
    if sigma3.is_empty() || bad.is_some() {
        // A flag, not a scene field (Error::Invalid says "scene field").
        return Err(Error::Flag {
            flag: "--envelope".into(),
            value: bad.map_or("(none)".into(), |b| b.to_string()),
            allowed: "one or more confining pressures σ3 in Pa, each finite and in [0, 1e12], comma-separated (e.g. 0,5e6,10e6)".into(),
        });
    }
    Ok(())
}

/// Runs the confined tests at each `sigma3` and the UCS and tension tests, `threads` at a
/// time (each on one thread; 0: as many as the cores this process may use).
pub fn run(base: &Scene, sigma3: &[f64], threads: usize) -> Result<Envelope> {
    check_pressures(sigma3)?;
    lab::check_lattice(base)?;
    let start = Instant::now();
    // Job 0: UCS, 1: tension, 2..: the confined tests.
    let jobs = sigma3.len() + 2;
    let threads = if threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        threads
    }
    .clamp(1, jobs);
    let next = AtomicUsize::new(0);
    // Each job's curve and wall time, filled in by whichever thread ran it.
    type Slot = std::sync::Mutex<Option<Result<(Curve, f64)>>>;
    let slots: Vec<Slot> = (0..jobs).map(|_| std::sync::Mutex::new(None)).collect();
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                let j = next.fetch_add(1, Ordering::Relaxed);
                if j >= jobs {
                    break;
                }
                let t = Instant::now();
                let curve = match j {
                    0 => lab::load_on(lab::lab_scene(base, false, false, false), Until::Peak, 1),
                    1 => lab::load_on(lab::lab_scene(base, true, false, false), Until::Peak, 1),
                    _ => lab::load_on(
                        lab::confined_scene(base, sigma3[j - 2], true),
                        Until::Drop,
                        1,
                    ),
                };
                *slots[j].lock().unwrap_or_else(|e| e.into_inner()) =
                    Some(curve.map(|c| (c, t.elapsed().as_secs_f64())));
            });
        }
    });
    let mut curves = Vec::with_capacity(jobs);
    for slot in slots {
        let done = slot.into_inner().unwrap_or_else(|e| e.into_inner());
        curves.push(done.expect("every job ran")?);
    }
    let max = |v: &[f64]| v.iter().cloned().fold(0.0, f64::max);
    // A test that never loaded (an overdamped scene) leaves a strength of 0: the line's N
    // would be inf and φ NaN, reported as a result.
    let ucs = lab::strength("UCS", max(&curves[0].0.sigma_yy))?;
    let tensile = lab::strength("tensile strength", max(&curves[1].0.sigma_yy))?;
    let mohr_coulomb = MohrCoulomb::new(ucs, tensile);
    let points: Vec<Point> = curves[2..]
        .iter()
        .zip(sigma3)
        .map(|((c, wall_s), &target)| Point {
            sigma3_target: target,
            first_compaction: c.first_compaction.map(|k| Yield::at(c, k)),
            first_interior_compaction: c.first_interior_compaction.map(|k| Yield::at(c, k)),
            first_drop: c.first_drop.map(|k| Yield::at(c, k)),
            sigma3_reached: c.sigma_xx.iter().cloned().fold(0.0, f64::max),
            steps: c.sigma_yy.len(),
            wall_s: *wall_s,
        })
        .collect();
    let pq_of = |pick: fn(&Point) -> Option<Yield>| -> Vec<(f64, f64)> {
        points.iter().filter_map(pick).map(|y| (y.p, y.q)).collect()
    };
    let fit_of = |pick: fn(&Point) -> Option<Yield>| fit_cap(&pq_of(pick));
    Ok(Envelope {
        scene: base.name.clone(),
        k: base.cap.resolved_k().uniform(),
        k_label: base.cap.k_label(),
        cap_first_compaction: fit_of(|p| p.first_compaction),
        cap_first_interior_compaction: fit_of(|p| p.first_interior_compaction),
        cap_first_drop: fit_of(|p| p.first_drop),
        line_first_interior_compaction: fit_line(&pq_of(|p| p.first_interior_compaction)),
        points,
        mohr_coulomb,
        wall_s: start.elapsed().as_secs_f64(),
        threads,
    })
}

/// Centres tried by [`fit_cap`], from far left of the points (a flat cap, whose right end is
/// all the points see) to their right end.
const CENTRES: usize = 2000;

/// The cap through `pq` (p, q in Pa), where there are three or more points spread in p.
pub fn fit_cap(pq: &[(f64, f64)]) -> Option<CapFit> {
    if pq.len() < 3 {
        return None;
    }
    // In MPa, so the sums stay well scaled.
    let s = 1e-6;
    let pts: Vec<(f64, f64)> = pq.iter().map(|&(p, q)| (p * s, q * s)).collect();
    let (lo, hi) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let span = hi - lo;
    if span.is_nan() || span <= 1e-9 {
        return None;
    }
    let mut best: Option<CapFit> = None;
    for i in 0..=CENTRES {
        let p0 = lo - 20.0 * span + 21.0 * span * i as f64 / CENTRES as f64;
        // q² = β0 − β1·x with x = (p − p0)².
        let n = pts.len() as f64;
        let (sx, sy, sxx, sxy) = pts.iter().fold((0.0, 0.0, 0.0, 0.0), |acc, &(p, q)| {
            let (x, y) = ((p - p0).powi(2), q * q);
            (acc.0 + x, acc.1 + y, acc.2 + x * x, acc.3 + x * y)
        });
        let den = n * sxx - sx * sx;
        if den.abs() < 1e-300 {
            continue;
        }
        let beta1 = -(n * sxy - sx * sy) / den;
        let beta0 = (sy + beta1 * sx) / n;
        if !(beta1 > 0.0 && beta0 > 0.0) {
            continue;
        }
        let (a, b) = ((beta0 / beta1).sqrt(), beta0.sqrt());
        let rms = (pts
            .iter()
            .map(|&(p, q)| (q - b * (1.0 - ((p - p0) / a).powi(2)).max(0.0).sqrt()).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        if best.is_none_or(|f| rms < f.rms * s) {
            best = Some(CapFit {
                p0: p0 / s,
                a: a / s,
                b: b / s,
                aspect: a / b,
                rms: rms / s,
                at_edge: i == 0,
            });
        }
    }
    best
}

/// envelope.csv: one line per test, the yield points' σ1, σ3, p and q (Pa), empty where a
/// test has none.
pub fn csv(e: &Envelope) -> String {
    let mut s = String::from(
        "sigma3_target_pa,yield,sigma1_pa,sigma3_pa,p_pa,q_pa,compressive_step,steps,wall_s\n",
    );
    for pt in &e.points {
        for (name, y) in [
            ("first_compaction", pt.first_compaction),
            ("first_interior_compaction", pt.first_interior_compaction),
            ("first_drop", pt.first_drop),
        ] {
            let fields = y.map_or(",,,,".to_string(), |y| {
                format!(
                    "{:.6e},{:.6e},{:.6e},{:.6e},{}",
                    y.sigma1,
                    y.sigma3,
                    y.p,
                    y.q,
                    y.point + 1
                )
            });
            s += &format!(
                "{:.6e},{name},{fields},{},{:.2}\n",
                pt.sigma3_target, pt.steps, pt.wall_s
            );
        }
    }
    s
}

/// The fitted caps and the Mohr–Coulomb line as a markdown table.
pub fn table(e: &Envelope) -> String {
    let mut s = format!(
        "| k = {} | p0 (MPa) | a (MPa) | b (MPa) | a/b | rms (MPa) |\n|---|---|---|---|---|---|\n",
        e.k_label
    );
    for (name, fit) in [
        ("cap through the first compactions", e.cap_first_compaction),
        (
            "cap through the first interior compactions",
            e.cap_first_interior_compaction,
        ),
        ("cap through the first stress drops", e.cap_first_drop),
    ] {
        s += &match fit {
            Some(f) => format!(
                "| {name} | {:.1} | {:.1} | {:.1} | {:.2} | {:.2}{} |\n",
                f.p0 * 1e-6,
                f.a * 1e-6,
                f.b * 1e-6,
                f.aspect,
                f.rms * 1e-6,
                if f.at_edge {
                    " (no centred ellipse fits: flatter is better, see the line)"
                } else {
                    ""
                }
            ),
            None => format!("| {name} | — | — | — | — | (fewer than 3 points, or no ellipse) |\n"),
        };
    }
    if let Some(l) = e.line_first_interior_compaction {
        s += &format!(
            "\nStraight line through the first interior compactions: q = {:.1} MPa − {:.2}·p, meeting the p axis at {:.1} MPa (rms {:.2} MPa).\n",
            l.q0 * 1e-6,
            l.m,
            l.p_end * 1e-6,
            l.rms * 1e-6
        );
    }
    for pt in e.points.iter().filter(|p| p.short_of_target()) {
        s += &format!(
            "\nσ3 = {:.1} MPa was never reached: the side walls held at most {:.2} MPa in {} compressive steps, so this test's yield points are not at its σ3 (give the servo more room: servo.max_move, servo.gain or servo.confine_steps).\n",
            pt.sigma3_target * 1e-6,
            pt.sigma3_reached * 1e-6,
            pt.steps
        );
    }
    let mc = &e.mohr_coulomb;
    s += &format!(
        "\nMohr–Coulomb line of the lattice's UCS {:.1} MPa and Tu {:.2} MPa: N = {:.1}, φ = {:.1}°.\n",
        mc.ucs * 1e-6,
        mc.tensile * 1e-6,
        mc.n,
        mc.friction_deg
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_exact_cap_is_recovered() {
        // (p − 16)²/11² + q²/33² = 1 in MPa, sampled on its right half.
        let (p0, a, b) = (16e6, 11e6, 33e6);
        let pq: Vec<(f64, f64)> = (0..8)
            .map(|i| {
                let t = i as f64 / 7.0 * 0.95;
                (p0 + a * t, b * (1.0 - t * t).sqrt())
            })
            .collect();
        let f = fit_cap(&pq).unwrap();
        // The centre grid's spacing (21 spans / 2000) bounds how close p0 lands: measured
        // 0.03 MPa off, 0.2 % in a and b.
        assert!((f.p0 - p0).abs() < 0.2e6, "{f:?}");
        assert!(
            (f.a / a - 1.0).abs() < 0.02 && (f.b / b - 1.0).abs() < 0.02,
            "{f:?}"
        );
        assert!(!f.at_edge && f.rms < 0.2e6, "{f:?}");
    }

    #[test]
    fn points_on_a_line_run_the_cap_to_the_grid_edge_and_fit_the_line() {
        let pq: Vec<(f64, f64)> = (0..6)
            .map(|i| {
                let p = 22e6 + i as f64 * 1e6;
                (p, 215e6 - 7.8 * p)
            })
            .collect();
        assert!(fit_cap(&pq).unwrap().at_edge);
        let l = fit_line(&pq).unwrap();
        assert!(
            (l.m - 7.8).abs() < 1e-9 && (l.q0 / 215e6 - 1.0).abs() < 1e-12,
            "{l:?}"
        );
        assert!(l.rms < 1e-6);
    }

    #[test]
    fn a_test_whose_walls_never_reach_sigma3_is_short_of_it() {
        let at = |target: f64, reached: f64| Point {
            sigma3_target: target,
            first_compaction: None,
            first_interior_compaction: None,
            first_drop: None,
            sigma3_reached: reached,
            steps: 100,
            wall_s: 0.0,
        };
        // Within the servo's 1 %: reached; below it, or any short of a positive target: not.
        assert!(!at(10e6, 9.95e6).short_of_target());
        assert!(at(10e6, 9.85e6).short_of_target());
        assert!(at(10e6, 0.0).short_of_target());
        assert!(!at(0.0, 0.0).short_of_target());
    }

    #[test]
    fn too_few_or_coincident_points_fit_nothing() {
        assert!(fit_cap(&[(1e6, 2e6), (2e6, 1e6)]).is_none());
        assert!(fit_cap(&[(1e6, 2e6); 4]).is_none());
        assert!(fit_line(&[(1e6, 2e6); 3]).is_none());
    }

    #[test]
    fn mohr_coulomb_passes_through_the_uniaxial_tests() {
        let mc = MohrCoulomb::new(114.5e6, 5.24e6);
        // Uniaxial compression: σ3 = 0, σ1 = UCS; uniaxial tension: σ3 = −Tu, σ1 = 0.
        assert_eq!(mc.at(0.0), (0.5 * 114.5e6, 114.5e6));
        let (p, q) = mc.at(-5.24e6);
        assert!((p + 0.5 * 5.24e6).abs() < 1e-6 && (q - 5.24e6).abs() < 1e-6);
        // N = (1 + sin φ)/(1 − sin φ).
        let s = mc.friction_deg.to_radians().sin();
        assert!(((1.0 + s) / (1.0 - s) / mc.n - 1.0).abs() < 1e-12);
    }

    #[test]
    fn bad_pressures_are_refused_naming_the_flag() {
        for bad in [vec![], vec![-1.0], vec![f64::NAN], vec![1e6, f64::INFINITY]] {
            let e = check_pressures(&bad).unwrap_err().to_string();
            assert!(e.contains("--envelope"), "{e}");
        }
        check_pressures(&[0.0, 1e7]).unwrap();
    }
}
