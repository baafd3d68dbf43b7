//! Band segments of a set of compacted element centres, and each segment's failure angle γ to σ1.
//!
//! Lines are found greedily, deterministically: every pair of points 2–12 d apart proposes a
//! line; the one with most points within 0.6 d of it wins (ties: smallest squared residual,
//! then first pair). Its points are split into runs at gaps over 1.6 d; about the longest run
//! the band's body is grown outward row by row while each row adds a quarter of the run (so a
//! crossing band stays out), and its principal axis is refitted, four times over — a first
//! chord across a thick band so turns to the band's own direction. The body is reported as a
//! segment and removed; this repeats while a run of at least 5 elements remains. σ1 is
//! vertical (y): γ = 90° is a band perpendicular to σ1.

use serde::Serialize;

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Segment {
    /// Ends of the segment along its axis (mm).
    pub start: [f64; 2],
    pub end: [f64; 2],
    /// Angle between the segment and σ1 (the y axis), 0–90°.
    pub gamma_deg: f64,
    /// Signed direction angle from +x, in (−90°, 90°] (positive: rising to the right).
    pub slope_deg: f64,
    pub length_mm: f64,
    /// Mean thickness in elements across.
    pub thickness: f64,
    pub elements: usize,
}

#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct Band {
    /// Segments ordered by the x of their centres.
    pub segments: Vec<Segment>,
    /// Where consecutive segments meet (mm).
    pub turns: Vec<[f64; 2]>,
    pub length_mm: f64,
    pub mean_thickness: f64,
    pub elements: usize,
}

const MIN_RUN: usize = 5;

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// Centroid of points and the sums of their squared offsets from it: Σx², Σxy, Σy².
pub(crate) fn scatter(points: &[[f64; 2]]) -> ([f64; 2], f64, f64, f64) {
    let n = points.len() as f64;
    let c = [
        points.iter().map(|p| p[0]).sum::<f64>() / n,
        points.iter().map(|p| p[1]).sum::<f64>() / n,
    ];
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in points {
        let q = sub(*p, c);
        sxx += q[0] * q[0];
        sxy += q[0] * q[1];
        syy += q[1] * q[1];
    }
    (c, sxx, sxy, syy)
}

/// Centroid and principal direction (unit) of points.
fn principal(points: &[[f64; 2]]) -> ([f64; 2], [f64; 2]) {
    let (c, sxx, sxy, syy) = scatter(points);
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    (c, [theta.cos(), theta.sin()])
}

/// Splits points (given with their coordinate t along a line) into runs at gaps over `gap`.
fn runs(mut items: Vec<(f64, usize)>, gap: f64) -> Vec<Vec<usize>> {
    items.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut out: Vec<Vec<usize>> = Vec::new();
    let mut last = f64::NEG_INFINITY;
    for (t, i) in items {
        if t - last > gap || out.is_empty() {
            out.push(Vec::new());
        }
        out.last_mut().unwrap().push(i);
        last = t;
    }
    out
}

/// Finds the band segments of `points` (mm) for elements of diameter `d` (mm).
pub fn segments(points: &[[f64; 2]], d: f64) -> Band {
    let w = 0.6 * d;
    let mut alive: Vec<usize> = (0..points.len()).collect();
    let mut segs = Vec::new();
    loop {
        if alive.len() < MIN_RUN {
            break;
        }
        // Best line through a pair.
        let mut best: Option<(usize, f64, [f64; 2], [f64; 2])> = None;
        for (a, &i) in alive.iter().enumerate() {
            for &j in &alive[a + 1..] {
                let v = sub(points[j], points[i]);
                let len = dot(v, v).sqrt();
                if !(2.0 * d..=12.0 * d).contains(&len) {
                    continue;
                }
                let u = [v[0] / len, v[1] / len];
                let nrm = [-u[1], u[0]];
                let (mut count, mut res) = (0usize, 0.0);
                for &k in &alive {
                    let off = dot(sub(points[k], points[i]), nrm);
                    if off.abs() <= w {
                        count += 1;
                        res += off * off;
                    }
                }
                let better = match best {
                    None => true,
                    Some((c, r, _, _)) => count > c || (count == c && res < r - 1e-12),
                };
                if better {
                    best = Some((count, res, points[i], u));
                }
            }
        }
        let Some((_, _, p0, u)) = best else { break };
        let nrm = [-u[1], u[0]];
        let on_line: Vec<(f64, usize)> = alive
            .iter()
            .filter(|&&k| dot(sub(points[k], p0), nrm).abs() <= w)
            .map(|&k| (dot(sub(points[k], p0), u), k))
            .collect();
        let run = runs(on_line, 1.6 * d)
            .into_iter()
            .max_by_key(|r| r.len())
            .unwrap_or_default();
        if run.len() < MIN_RUN {
            break;
        }
        // Refine: grow the band's body about the axis, refit its principal axis, repeat. A chord
        // that first cut across a thick band thus turns to the band's own direction.
        let mut body: Vec<usize> = run.clone();
        let (mut c2, mut u2) = principal(&run.iter().map(|&k| points[k]).collect::<Vec<_>>());
        for _ in 0..4 {
            body = grow(points, &alive, &body, c2, u2, run.len(), d);
            let pts: Vec<[f64; 2]> = body.iter().map(|&k| points[k]).collect();
            (c2, u2) = principal(&pts);
        }
        // The run always belongs to its own body, so every pass removes points and the loop ends.
        for &k in &run {
            if !body.contains(&k) {
                body.push(k);
            }
        }
        let body_pts: Vec<[f64; 2]> = body.iter().map(|&k| points[k]).collect();
        if u2[0] < 0.0 || (u2[0] == 0.0 && u2[1] < 0.0) {
            u2 = [-u2[0], -u2[1]];
        }
        let ts2: Vec<f64> = body_pts.iter().map(|p| dot(sub(*p, c2), u2)).collect();
        let (a, b) = ts2
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| {
                (a.min(t), b.max(t))
            });
        let slope = u2[1].atan2(u2[0]).to_degrees();
        segs.push(Segment {
            start: [c2[0] + a * u2[0], c2[1] + a * u2[1]],
            end: [c2[0] + b * u2[0], c2[1] + b * u2[1]],
            gamma_deg: u2[1].abs().clamp(0.0, 1.0).acos().to_degrees(),
            slope_deg: if slope <= -90.0 { slope + 180.0 } else { slope },
            length_mm: b - a,
            // Elements per diameter of length: a single row of touching elements has 1.
            thickness: body.len() as f64 / ((b - a) / d + 1.0),
            elements: body.len(),
        });
        alive.retain(|k| !body.contains(k));
    }
    segs.sort_by(|a, b| (a.start[0] + a.end[0]).total_cmp(&(b.start[0] + b.end[0])));
    let mut turns = Vec::new();
    for p in segs.windows(2) {
        if let Some(x) = meeting(&p[0], &p[1], 2.5 * d) {
            turns.push(x);
        }
    }
    let elements = segs.iter().map(|s| s.elements).sum();
    let length_mm: f64 = segs.iter().map(|s| s.length_mm).sum();
    let mean_thickness = if elements > 0 {
        segs.iter()
            .map(|s| s.thickness * s.length_mm.max(d))
            .sum::<f64>()
            / segs.iter().map(|s| s.length_mm.max(d)).sum::<f64>()
    } else {
        0.0
    };
    Band {
        segments: segs,
        turns,
        length_mm,
        mean_thickness,
        elements,
    }
}

/// The band about an axis through `c` along `u`: the points of `alive` within the extent of
/// `core` along the axis whose perpendicular offset lies in a slab grown outward from ±w in
/// steps of 0.9 d while each step adds at least a quarter of `run_len` points (so a crossing band,
/// which adds a few points per step, stays out).
fn grow(
    points: &[[f64; 2]],
    alive: &[usize],
    core: &[usize],
    c: [f64; 2],
    u: [f64; 2],
    run_len: usize,
    d: f64,
) -> Vec<usize> {
    let nrm = [-u[1], u[0]];
    let ts: Vec<f64> = core.iter().map(|&k| dot(sub(points[k], c), u)).collect();
    let (tmin, tmax) = ts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| {
            (a.min(t), b.max(t))
        });
    let beside: Vec<(f64, usize)> = alive
        .iter()
        .filter(|&&k| {
            let t = dot(sub(points[k], c), u);
            t >= tmin - 0.5 * d && t <= tmax + 0.5 * d
        })
        .map(|&k| (dot(sub(points[k], c), nrm), k))
        .collect();
    // One lattice row (0.87 d) fits in each step.
    let step = 0.9 * d;
    let need = (run_len as f64 * 0.25).max(2.0);
    let count = |a: f64, b: f64| beside.iter().filter(|x| x.0 > a && x.0 <= b).count() as f64;
    let (mut lo, mut hi) = (-0.6 * d, 0.6 * d);
    while count(hi, hi + step) >= need {
        hi += step;
    }
    while count(lo - step, lo) >= need {
        lo -= step;
    }
    // Half a row beyond the last step, so a slightly tilted first axis still takes whole rows
    // and the next fit straightens it.
    let margin = 0.45 * d;
    beside
        .iter()
        .filter(|x| x.0 >= lo - margin && x.0 <= hi + margin)
        .map(|x| x.1)
        .collect()
}

/// Intersection of two segments' lines if it lies within `reach` of an end of each.
fn meeting(a: &Segment, b: &Segment, reach: f64) -> Option<[f64; 2]> {
    let da = sub(a.end, a.start);
    let db = sub(b.end, b.start);
    let den = da[0] * db[1] - da[1] * db[0];
    if den.abs() < 1e-9 * (dot(da, da) * dot(db, db)).sqrt().max(1e-30)
        || (a.gamma_deg - b.gamma_deg).abs() < 5.0 && (a.slope_deg - b.slope_deg).abs() < 5.0
    {
        return None;
    }
    let r = sub(b.start, a.start);
    let s = (r[0] * db[1] - r[1] * db[0]) / den;
    let x = [a.start[0] + s * da[0], a.start[1] + s * da[1]];
    let near = |seg: &Segment| {
        let e1 = sub(x, seg.start);
        let e2 = sub(x, seg.end);
        dot(e1, e1).sqrt().min(dot(e2, e2).sqrt()) <= reach
    };
    (near(a) && near(b)).then_some(x)
}
