//! Arm directions about the seeds: where the first compactions went, quadrant by quadrant.
//!
//! The seed centre is the mean initial position of the seed elements (the lattice centre when
//! the scene has none). The points are the initial positions of non-seed elements at their first
//! compaction (events of kind Compaction with number 1, in event order, which is time order and
//! deterministic within a time step), leaving out elements touching a wall at the start,
//! compactions through a wall contact, and elements whose centre lies within 1.5 d of an existing
//! wall's initial position. Three sets are taken: the first 24 and the first 48 such points over
//! the whole lattice, and all of them within 10 mm of the seed centre.
//!
//! Each set is split into quadrants about the seed centre (a point within d/4 of a dividing line
//! goes to both quadrants beside it, so a horizontal band from the seed feeds the upper and the
//! lower quadrant alike). A quadrant's direction is the principal axis of its points together with
//! the seed centre (an arm leaves the seed), given for two points or more: γ (0–90°, the angle to
//! σ1 = y), the signed slope from +x in (−90°, 90°], the anisotropy 1 − λmin/λmax of the scatter
//! and its spread √λmin in d (the RMS distance of the points from the axis: about 0.3–0.5 for an
//! arm one or two elements thick, several d for scatter). The set's arm γ is the count-weighted
//! mean γ of the quadrants with at least three points.

use serde::Serialize;

use crate::model::records::{Event, EventKind};
use crate::model::setup::Setup;

/// Centroid, unit principal direction and the scatter's eigenvalues (per point, mm²).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Axis {
    pub c: [f64; 2],
    pub u: [f64; 2],
    pub lmax: f64,
    pub lmin: f64,
}

/// Principal axis of at least two distinct points.
pub(crate) fn axis(points: &[[f64; 2]]) -> Option<Axis> {
    if points.len() < 2 {
        return None;
    }
    let n = points.len() as f64;
    let (c, sxx, sxy, syy) = super::segments::scatter(points);
    let (sxx, sxy, syy) = (sxx / n, sxy / n, syy / n);
    let half = 0.5 * (sxx + syy);
    let disc = (0.25 * (sxx - syy).powi(2) + sxy * sxy).sqrt();
    let lmax = half + disc;
    if lmax.is_nan() || lmax <= 0.0 {
        return None;
    }
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    Some(Axis {
        c,
        u: [theta.cos(), theta.sin()],
        lmax,
        lmin: (half - disc).max(0.0),
    })
}

/// Angle between a direction and σ1 (the y axis), 0–90°.
pub(crate) fn gamma_deg(u: [f64; 2]) -> f64 {
    let len = (u[0] * u[0] + u[1] * u[1]).sqrt();
    (u[1].abs() / len).clamp(0.0, 1.0).acos().to_degrees()
}

/// Signed direction angle of a line from +x, in (−90°, 90°] (positive: rising to the right).
pub(crate) fn slope_deg(u: [f64; 2]) -> f64 {
    let s = u[1].atan2(u[0]).to_degrees();
    if s > 90.0 {
        s - 180.0
    } else if s <= -90.0 {
        s + 180.0
    } else {
        s
    }
}

#[derive(Debug, Clone, Serialize, Default, PartialEq)]
pub struct Quadrant {
    /// Points in the quadrant (the seed centre not counted).
    pub count: usize,
    /// Principal direction of the points and the seed centre (two points or more).
    pub gamma_deg: Option<f64>,
    pub slope_deg: Option<f64>,
    /// 1 − λmin/λmax: 1 for points on a line, 0 for an isotropic cloud.
    pub anisotropy: Option<f64>,
    /// RMS distance from the axis (√λmin) in element diameters.
    pub spread_d: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Default, PartialEq)]
pub struct ArmSet {
    /// Points taken (fewer than asked when the run compacted fewer).
    pub elements: usize,
    pub upper_left: Quadrant,
    pub upper_right: Quadrant,
    pub lower_left: Quadrant,
    pub lower_right: Quadrant,
    /// Count-weighted mean γ of the quadrants with three points or more.
    pub arm_gamma_deg: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Default, PartialEq)]
pub struct Arms {
    /// Seed centre (mm, initial positions).
    pub centre_mm: [f64; 2],
    pub first_24: ArmSet,
    pub first_48: ArmSet,
    /// Every first compaction within 10 mm of the seed centre.
    pub within_10mm: ArmSet,
}

/// Non-seed elements in the order of their first compaction, away from the walls.
pub fn first_compactions(setup: &Setup, events: &[Event]) -> Vec<usize> {
    let lat = &setup.lattice;
    let gaps = lat.wall_gaps();
    // 1.5 diameters, less a hair so that an element exactly 1.5·d from a wall is not near it.
    let near_wall = |i: usize| setup.near_wall(i, 1.5 * (1.0 - 1e-9));
    let mut seen = vec![false; lat.len()];
    let mut out = Vec::new();
    for e in events {
        if e.kind != EventKind::Compaction || e.number != 1 || e.index >= lat.len() {
            continue;
        }
        let i = e.index;
        if seen[i] {
            continue;
        }
        seen[i] = true;
        if e.wall.is_some() || setup.seeds[i] || gaps[i].contains(&0.0) || near_wall(i) {
            continue;
        }
        out.push(i);
    }
    out
}

/// Mean initial position of the seeds (mm); the lattice centre without seeds.
pub fn seed_centre(setup: &Setup) -> [f64; 2] {
    let lat = &setup.lattice;
    let seeds: Vec<[f64; 2]> = (0..lat.len())
        .filter(|&i| setup.seeds[i])
        .map(|i| lat.pos[i])
        .collect();
    if seeds.is_empty() {
        return [lat.width * 0.5e3, lat.height * 0.5e3];
    }
    let n = seeds.len() as f64;
    [
        seeds.iter().map(|p| p[0]).sum::<f64>() / n * 1e3,
        seeds.iter().map(|p| p[1]).sum::<f64>() / n * 1e3,
    ]
}

fn quadrant(points: &[[f64; 2]], centre: [f64; 2], d: f64) -> Quadrant {
    let count = points.len();
    if count < 2 {
        return Quadrant {
            count,
            ..Quadrant::default()
        };
    }
    let mut all = points.to_vec();
    all.push(centre);
    match axis(&all) {
        Some(a) => Quadrant {
            count,
            gamma_deg: Some(gamma_deg(a.u)),
            slope_deg: Some(slope_deg(a.u)),
            anisotropy: Some(1.0 - a.lmin / a.lmax),
            spread_d: Some(a.lmin.sqrt() / d),
        },
        None => Quadrant {
            count,
            ..Quadrant::default()
        },
    }
}

/// Quadrants of points (mm) about `centre`; `d` in mm.
pub fn arm_set(points: &[[f64; 2]], centre: [f64; 2], d: f64) -> ArmSet {
    let tol = 0.25 * d;
    let pick = |left: bool, upper: bool| -> Vec<[f64; 2]> {
        points
            .iter()
            .copied()
            .filter(|p| {
                let (dx, dy) = (p[0] - centre[0], p[1] - centre[1]);
                let side = if left { dx < tol } else { dx > -tol };
                let level = if upper { dy > -tol } else { dy < tol };
                side && level
            })
            .collect()
    };
    let upper_left = quadrant(&pick(true, true), centre, d);
    let upper_right = quadrant(&pick(false, true), centre, d);
    let lower_left = quadrant(&pick(true, false), centre, d);
    let lower_right = quadrant(&pick(false, false), centre, d);
    let (mut sum, mut weight) = (0.0, 0usize);
    for q in [&upper_left, &upper_right, &lower_left, &lower_right] {
        if let (true, Some(g)) = (q.count >= 3, q.gamma_deg) {
            sum += g * q.count as f64;
            weight += q.count;
        }
    }
    ArmSet {
        elements: points.len(),
        upper_left,
        upper_right,
        lower_left,
        lower_right,
        arm_gamma_deg: (weight > 0).then(|| sum / weight as f64),
    }
}

/// Arm directions of a run from its events.
pub fn arms(setup: &Setup, events: &[Event]) -> Arms {
    let d = setup.lattice.d * 1e3;
    let centre = seed_centre(setup);
    let pts: Vec<[f64; 2]> = first_compactions(setup, events)
        .into_iter()
        .map(|i| setup.lattice.pos[i].map(|v| v * 1e3))
        .collect();
    let near: Vec<[f64; 2]> = pts
        .iter()
        .copied()
        .filter(|p| ((p[0] - centre[0]).powi(2) + (p[1] - centre[1]).powi(2)).sqrt() <= 10.0)
        .collect();
    Arms {
        centre_mm: centre,
        first_24: arm_set(&pts[..pts.len().min(24)], centre, d),
        first_48: arm_set(&pts[..pts.len().min(48)], centre, d),
        within_10mm: arm_set(&near, centre, d),
    }
}
