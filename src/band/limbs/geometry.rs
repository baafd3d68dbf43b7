//! Polyline geometry: splitting a path into straight pieces, their angles and crossings.

use std::collections::BTreeSet;

use super::*;

/// Douglas–Peucker breakpoints (indices into `pts`, first and last included). Of points
/// equally far from a chord (within rounding: mirror images) the one nearest its middle splits
/// it, two equally near split it together, so that the reversed path splits alike.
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
        let off = |r: [f64; 2]| {
            let w = [r[0] - p[0], r[1] - p[1]];
            if len > 1e-12 {
                (w[0] * v[1] - w[1] * v[0]).abs() / len
            } else {
                (w[0] * w[0] + w[1] * w[1]).sqrt()
            }
        };
        let most = (a + 1..b).map(|k| off(pts[k])).fold(0.0, f64::max);
        if le(most, tol) {
            continue;
        }
        let from_middle = |k: usize| (2 * k).abs_diff(a + b);
        let far: Vec<usize> = (a + 1..b).filter(|&k| off(pts[k]) >= most - TIE).collect();
        let nearest = far.iter().map(|&k| from_middle(k)).min().unwrap();
        let mut cuts = vec![a];
        cuts.extend(far.into_iter().filter(|&k| from_middle(k) == nearest));
        cuts.push(b);
        for w in cuts.windows(2) {
            keep.insert(w[0]);
            stack.push((w[0], w[1]));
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

/// The principal axis of `pts` (in path order). Where their scatter has no principal
/// direction (three lattice sites in a triangle), the line from the first to the last point:
/// the direction rounding would pick there would tell mirror images apart.
pub(super) fn line_axis(pts: &[[f64; 2]]) -> Option<Axis> {
    let mut a = axis(pts)?;
    if a.lmax - a.lmin <= 1e-9 * a.lmax {
        let (p, q) = (pts[0], pts[pts.len() - 1]);
        let v = [q[0] - p[0], q[1] - p[1]];
        let len = (v[0] * v[0] + v[1] * v[1]).sqrt();
        a.u = if len > 0.0 {
            [v[0] / len, v[1] / len]
        } else {
            [0.0, 0.0]
        };
    }
    Some(a)
}

pub(super) fn max_offset(pts: &[[f64; 2]]) -> f64 {
    match line_axis(pts) {
        Some(a) => pts
            .iter()
            .map(|p| ((p[0] - a.c[0]) * a.u[1] - (p[1] - a.c[1]) * a.u[0]).abs())
            .fold(0.0, f64::max),
        None => 0.0,
    }
}

/// The principal direction of `pts`, none (zero) where they all coincide.
pub(super) fn direction(pts: &[[f64; 2]]) -> [f64; 2] {
    line_axis(pts).map_or([0.0, 0.0], |a| a.u)
}

/// Breakpoints of a path after splitting and merging. The path's reversal gives the reversed
/// breakpoints (but for rounding): every choice below is made alike from either end.
pub(super) fn pieces(pts: &[[f64; 2]], d: f64) -> Vec<usize> {
    let n = pts.len();
    let mut bp = split(pts, TOL * d);
    // The middle node of a piece, rounded towards the path's middle (so from either end alike).
    let middle = |a: usize, b: usize| {
        if a + b < n - 1 {
            (a + b).div_ceil(2)
        } else {
            (a + b) / 2
        }
    };
    loop {
        let np = bp.len() - 1;
        // The shortest piece dissolves into its neighbours (mirror images of it at once).
        if np > 1 {
            let len = |k: usize| dist(pts[bp[k]], pts[bp[k + 1]]);
            let shortest = (0..np).map(len).fold(f64::INFINITY, f64::min);
            if lt(shortest, SHORT_PIECE * d) {
                let (mut drop, mut add) = (BTreeSet::new(), BTreeSet::new());
                for k in (0..np).filter(|&k| len(k) <= shortest + TIE) {
                    if k == 0 {
                        drop.insert(bp[1]);
                    } else if k == np - 1 {
                        drop.insert(bp[k]);
                    } else {
                        drop.extend([bp[k], bp[k + 1]]);
                        add.insert(middle(bp[k], bp[k + 1]));
                    }
                }
                let kept: BTreeSet<usize> =
                    bp.iter().copied().filter(|b| !drop.contains(b)).collect();
                bp = kept.union(&add).copied().collect();
                continue;
            }
        }
        // Merge the most nearly parallel pair that qualifies, mirror images of it at once; where
        // two such pairs share a piece, the three merge only when they qualify as one.
        let dir = |a: usize, b: usize| direction(&pts[bp[a]..=bp[b]]);
        let qualifies = |a: usize, b: usize| {
            let angle = line_angle(dir(a, a + 1), dir(b - 1, b));
            let fits = le(max_offset(&pts[bp[a]..=bp[b]]), TOL * d);
            (lt(angle, MERGE_DEG) || fits).then_some(angle)
        };
        let mut pairs: Vec<(f64, usize)> = (1..np)
            .filter_map(|k| qualifies(k - 1, k + 1).map(|angle| (angle, k)))
            .collect();
        pairs.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let mut merged = BTreeSet::new();
        let mut x = 0;
        while x < pairs.len() && merged.is_empty() {
            let group: BTreeSet<usize> = pairs[x..]
                .iter()
                .take_while(|p| p.0 <= pairs[x].0 + TIE_DEG)
                .map(|p| p.1)
                .collect();
            x += group.len();
            let group: Vec<usize> = group.into_iter().collect();
            for run in group.chunk_by(|a, b| b == &(a + 1)) {
                let (first, last) = (run[0], run[run.len() - 1]);
                if run.len() == 1 || qualifies(first - 1, last + 1).is_some() {
                    merged.extend(run.iter().map(|&k| bp[k]));
                }
            }
        }
        if merged.is_empty() {
            break;
        }
        bp.retain(|b| !merged.contains(b));
    }
    // Each corner moves (up to 3 nodes) to where the two pieces beside it fit their lines best,
    // the outermost corners first and from both ends at once; two corners beside one piece move
    // together, each within its half of it.
    let sse = |s: &[[f64; 2]]| axis(s).map_or(0.0, |a| a.lmin * s.len() as f64);
    let best = |bp: &[usize], k: usize, lo: usize, hi: usize| {
        let from = bp[k].saturating_sub(3).max(lo);
        let to = (bp[k] + 3).min(hi);
        let cost = |j: usize| sse(&pts[bp[k - 1]..=j]) + sse(&pts[j..=bp[k + 1]]);
        let least = (from..=to).map(cost).fold(f64::INFINITY, f64::min);
        // Of equally good places the nearest; it stays where two lie equally near.
        let good: Vec<usize> = (from..=to).filter(|&j| cost(j) <= least + TIE).collect();
        let near = good.iter().map(|&j| j.abs_diff(bp[k])).min().unwrap();
        let nearest: Vec<usize> = good
            .into_iter()
            .filter(|&j| j.abs_diff(bp[k]) == near)
            .collect();
        if nearest.len() == 1 {
            nearest[0]
        } else {
            bp[k]
        }
    };
    for _ in 0..2 {
        let m = bp.len() - 2;
        for i in 1..=m.div_ceil(2) {
            let (k, k2) = (i, m + 1 - i);
            if k == k2 {
                bp[k] = best(&bp, k, bp[k - 1] + 1, bp[k + 1] - 1);
            } else if k2 == k + 1 {
                let half = (bp[k2] - bp[k] - 1) / 2;
                let a = best(&bp, k, bp[k - 1] + 1, bp[k] + half);
                let b = best(&bp, k2, bp[k2] - half, bp[k2 + 1] - 1);
                (bp[k], bp[k2]) = (a, b);
            } else {
                bp[k] = best(&bp, k, bp[k - 1] + 1, bp[k + 1] - 1);
                bp[k2] = best(&bp, k2, bp[k2 - 1] + 1, bp[k2 + 1] - 1);
            }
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
