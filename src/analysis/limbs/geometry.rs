//! Polyline geometry: splitting a path into straight pieces, their angles and crossings.

use std::collections::BTreeSet;

use super::*;

/// Douglas–Peucker breakpoints (indices into `pts`, first and last included).
pub(super) fn split(pts: &[[f64; 2]], tol: f64) -> Vec<usize> {
    let n = pts.len();
    let mut keep = BTreeSet::from([0, n - 1]);
    let mut stack = vec![(0, n - 1)];
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let (p, q) = (pts[a], pts[b]);
        let v = [q[0] - p[0], q[1] - p[1]];
        let len = (v[0] * v[0] + v[1] * v[1]).sqrt();
        let mut best = (0.0, a);
        for (k, r) in pts.iter().enumerate().take(b).skip(a + 1) {
            let w = [r[0] - p[0], r[1] - p[1]];
            let off = if len > 1e-12 {
                (w[0] * v[1] - w[1] * v[0]).abs() / len
            } else {
                (w[0] * w[0] + w[1] * w[1]).sqrt()
            };
            if off > best.0 {
                best = (off, k);
            }
        }
        if best.0 > tol {
            keep.insert(best.1);
            stack.push((a, best.1));
            stack.push((best.1, b));
        }
    }
    keep.into_iter().collect()
}

/// Undirected angle between two line directions, 0–90°.
pub(super) fn line_angle(u: [f64; 2], v: [f64; 2]) -> f64 {
    (u[0] * v[0] + u[1] * v[1])
        .abs()
        .clamp(0.0, 1.0)
        .acos()
        .to_degrees()
}

pub(super) fn max_offset(pts: &[[f64; 2]]) -> f64 {
    match axis(pts) {
        Some(a) => pts
            .iter()
            .map(|p| ((p[0] - a.c[0]) * a.u[1] - (p[1] - a.c[1]) * a.u[0]).abs())
            .fold(0.0, f64::max),
        None => 0.0,
    }
}

pub(super) fn direction(pts: &[[f64; 2]]) -> [f64; 2] {
    axis(pts).map_or([1.0, 0.0], |a| a.u)
}

/// Breakpoints of a path after splitting and merging.
pub(super) fn pieces(pts: &[[f64; 2]], d: f64) -> Vec<usize> {
    let mut bp = split(pts, TOL * d);
    loop {
        let np = bp.len() - 1;
        // A short piece dissolves into its neighbours.
        if np > 1 {
            let short = (0..np).find(|&k| dist(pts[bp[k]], pts[bp[k + 1]]) < SHORT_PIECE * d);
            if let Some(k) = short {
                if k == 0 {
                    bp.remove(1);
                } else if k == np - 1 {
                    bp.remove(k);
                } else {
                    let mid = (bp[k] + bp[k + 1]) / 2;
                    bp[k] = mid;
                    bp.remove(k + 1);
                }
                bp.dedup();
                continue;
            }
        }
        // Merge the most nearly parallel pair that qualifies.
        let mut best: Option<(f64, usize)> = None;
        for k in 1..np {
            let a = direction(&pts[bp[k - 1]..=bp[k]]);
            let b = direction(&pts[bp[k]..=bp[k + 1]]);
            let angle = line_angle(a, b);
            let fits = max_offset(&pts[bp[k - 1]..=bp[k + 1]]) <= TOL * d;
            if (angle < MERGE_DEG || fits) && best.is_none_or(|(x, _)| angle < x) {
                best = Some((angle, k));
            }
        }
        match best {
            Some((_, k)) => {
                bp.remove(k);
            }
            None => break,
        }
    }
    // Each corner moves (up to 3 nodes) to where the two pieces beside it fit their lines best.
    let sse = |s: &[[f64; 2]]| axis(s).map_or(0.0, |a| a.lmin * s.len() as f64);
    for _ in 0..2 {
        for k in 1..bp.len() - 1 {
            let (lo, hi) = (bp[k - 1] + 1, bp[k + 1] - 1);
            let from = bp[k].saturating_sub(3).max(lo);
            let to = (bp[k] + 3).min(hi);
            let mut best = (f64::INFINITY, bp[k]);
            for j in from..=to {
                let cost = sse(&pts[bp[k - 1]..=j]) + sse(&pts[j..=bp[k + 1]]);
                if cost < best.0 - 1e-12 {
                    best = (cost, j);
                }
            }
            bp[k] = best.1;
        }
    }
    bp
}

pub(super) fn intersect(p: [f64; 2], u: [f64; 2], q: [f64; 2], v: [f64; 2]) -> Option<[f64; 2]> {
    let den = u[0] * v[1] - u[1] * v[0];
    if den.abs() < 1e-9 {
        return None;
    }
    let r = [q[0] - p[0], q[1] - p[1]];
    let s = (r[0] * v[1] - r[1] * v[0]) / den;
    Some([p[0] + s * u[0], p[1] + s * u[1]])
}
