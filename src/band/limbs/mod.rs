//! The band's skeleton cut into straight limbs: a zigzag gives its limbs, a thick straight band one.
//!
//! 1. Skeleton nodes by lattice column. Each column holds an even-row and an odd-row site ½ d
//!    apart, so consecutive rows of one column are lattice neighbours: left of the centre the
//!    odd-row site at x = b·d with the even-row site to its right, right of the centre the mirror
//!    image, and between them a centre column of the sites within d of the centre (½ d for an
//!    odd number of columns). In each column the band elements split into runs of consecutive
//!    rows; each run is one node at the mean (current) position of its elements.
//!    A thick band thus gives one node per column on its centre line, and so does any band not
//!    steeper than about 70° from the horizontal (a 45° band advances one column per row); a
//!    nearly vertical stretch (γ below about 20°) collapses into a few tall nodes.
//! 2. Graph: two nodes are linked when any of their elements are lattice neighbours (they lie in
//!    neighbouring columns). The graph is then cleaned, repeatedly until nothing changes:
//!    junctions (degree ≥ 3) joined by a branch shorter than 3.5 d are contracted into one,
//!    shortest branch first and only while the contracted nodes span no more than 3.5 d (so an
//!    X has one junction of degree 4 at its crossing, even about a seed cluster); spurs
//!    shorter than 3.5 d from a junction to an end are removed (bumps of a thick band's edge); of
//!    branches joining the same two junctions, all shorter than 5 d (a bubble), only the one with
//!    most elements stays (of equals the nearest to the line between the junctions, then the
//!    shortest), the others' nodes passing their elements to its nearest node, and a loop
//!    shorter than 5 d back to one junction goes.
//! 3. Branches run between nodes of degree ≠ 2 (ends, junctions). At each junction branches are
//!    paired greedily, straightest first, when the path through them turns by less than 30°
//!    and their ports (below) lie within 1.5 d of one line (directions taken from the port to the
//!    node 4 d along each branch), and paired branches are chained into paths: an X gives two
//!    straight paths through its centre, a ladder of parallel bands with rungs its bands; a
//!    branch that would continue as well (within 10°) along two others continues along none. A
//!    junction node may span many rows (where a fork of thick bands shares columns): a branch
//!    enters it at its port, the mean position of the junction's elements beside the branch's
//!    next node, and a path through a junction passes the mean of its two ports.
//! 4. Each path (its node positions) is split into pieces by Douglas–Peucker with a tolerance of
//!    1 d; then, until nothing changes, the shortest piece, if shorter than 2 d, is dissolved
//!    into its neighbours and two consecutive pieces merge when their principal directions
//!    differ by less than 15° or their union still lies within 1 d of its principal axis (the
//!    most nearly parallel first); last, each corner moves by up to three nodes to where the two
//!    pieces beside it fit their lines best (least squares), twice over. Each piece is a limb:
//!    the principal axis of the elements of its nodes (junction nodes left out: there several
//!    limbs share columns, so they lie on none; where those elements lie less than twice as long
//!    as wide, the principal axis of its nodes), its ends the projections of its end nodes, its
//!    elements those of its nodes (a corner node counted in the limb whose axis passes nearer
//!    it, a junction in none). Paths shorter than 1.5 d give no limb.
//! 5. A turn is where consecutive limbs of a path meet: the intersection of their axes (the shared
//!    node when that lies over 3 d away), the turn angle between their directions along the path
//!    (0° = straight on), and whether it lies within 2.5 d of the bottom or top wall (its centre
//!    at most the third row from the wall).
//!
//! Mirror images (left–right or up–down about the model's centre) give mirror-image limbs, so
//! that a symmetric band is measured alike on both halves. Nothing may depend on the order in
//! which nodes, branches or a path's nodes come (left to right, bottom to top), nor on rounding:
//! - A column pairing one way throughout (odd-row site left) would be its own mirror image only
//!   shifted by ½ d: the skeleton of a band's mirror image would have other nodes.
//! - Choices among equals are made by geometry (nearest, shortest, most elements) or for all of
//!   them at once: branches of one length contract together (none whose cluster the others then
//!   widen too far), pieces of one length dissolve together and pairs equally parallel merge
//!   together, bubbles are all decided on the graph before any changes, and two bubble branches
//!   still equal merge node by node into their middle line. A node equally near two heirs (on a
//!   mirror line) passes its elements to none; a corner equally near two axes counts in both.
//!   Values within 10⁻⁹ (mm, mm², °; two angles within 10⁻⁶°) count as equal, a threshold
//!   included: rounding tells mirror images apart, and lattice distances fall on thresholds
//!   (a spur of 3.5 d).
//! - Every step along a path reads the same from either end: Douglas–Peucker splits at the
//!   farthest point nearest the chord's middle (at both of two equally near), a dissolved
//!   piece's middle node rounds towards the path's middle, corners move from both ends inwards
//!   (two beside one piece together, each within its half), a corner stays where two equally
//!   good places lie either side. Where a principal direction is undefined (three nodes in a
//!   triangle) the chord stands in for it; two ports are in line about the line through both.
//! - A path runs from the end whose distances from the centre, read along it, are the lesser
//!   sequence; a ring opens where that sequence is least, except that a ring that is its own
//!   mirror image opens where the mirror line crosses it, and one that a mirror turns half round
//!   (loops chained through junctions), which no opening splits alike, is cut into its halves.
//!
//! Limits: a path whose ends are equally far (such sequences equal) keeps its direction, which
//! changes only the order of its limbs' ends.

mod geometry;
mod graph;
mod paths;

use geometry::*;
use graph::*;
use paths::*;

use serde::Serialize;

use super::arms::{axis, gamma_deg, slope_deg, Axis};
use crate::model::setup::Setup;

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Limb {
    /// Ends along the limb's axis, in the order of its path (mm).
    pub start: [f64; 2],
    pub end: [f64; 2],
    /// Angle to σ1 (the y axis), 0–90°.
    pub gamma_deg: f64,
    /// Signed direction from +x, in (−90°, 90°].
    pub slope_deg: f64,
    pub length_mm: f64,
    /// Band elements in the limb's skeleton nodes (a junction's in none of its limbs).
    pub elements: usize,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Turn {
    /// Where the two limbs meet (mm).
    pub at: [f64; 2],
    /// Angle between the limbs' directions along the path: 0° straight on, 90° a right angle.
    pub angle_deg: f64,
    /// Within 2.5 d of the bottom or top wall.
    pub at_wall: bool,
}

#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct Limbs {
    pub limbs: Vec<Limb>,
    pub turns: Vec<Turn>,
    /// Skeleton junctions (degree ≥ 3) left after cleaning (mm).
    pub junctions: Vec<[f64; 2]>,
    /// Length-weighted mean γ of the limbs.
    pub mean_gamma_deg: Option<f64>,
    pub longest_mm: f64,
}

const TOL: f64 = 1.0;
const SHORT_BRANCH: f64 = 3.5;
const BUBBLE: f64 = 5.0;
const PAIR_TURN: f64 = 30.0;
const LEAVE: f64 = 4.0;
const PAIR_OFFSET: f64 = 1.5;
const AMBIGUOUS: f64 = 10.0;
const MERGE_DEG: f64 = 15.0;
const SHORT_PIECE: f64 = 2.0;
const MIN_LIMB: f64 = 1.5;
const WALL_REACH: f64 = 2.5;
/// Lengths, offsets and costs (mm, mm²) closer than this are equal: mirror images differ by
/// rounding only.
const TIE: f64 = 1e-9;
/// Angles (°) closer than this are equal (near 0° an angle from a cosine keeps fewer digits).
const TIE_DEG: f64 = 1e-6;

/// `x < t`, and below `x ≤ t`, where values within `TIE` of the threshold count as on it: the
/// lattice's distances fall on thresholds (a spur of 3.5 d), where rounding alone would tell
/// mirror images apart.
fn lt(x: f64, t: f64) -> bool {
    x < t - TIE
}

fn le(x: f64, t: f64) -> bool {
    x <= t + TIE
}

/// Limbs of the band `members` (element indices) at positions `pos` (mm, every element),
/// with the walls at `walls_mm` (left, right, bottom, top).
pub fn limbs(setup: &Setup, members: &[usize], pos: &[[f64; 2]], walls_mm: [f64; 4]) -> Limbs {
    let d = setup.lattice.d * 1e3;
    let mut g = skeleton(setup, members, pos);
    for _ in 0..50 {
        if !g.clean(d) {
            break;
        }
    }
    let br = g.branches();
    let mut out = Limbs {
        junctions: (0..g.pos.len())
            .filter(|&n| g.alive[n] && g.deg(n) >= 3)
            .map(|n| g.pos[n])
            .collect(),
        ..Limbs::default()
    };
    let ports = Ports::new(setup, &g, pos);
    let centre = [
        0.5 * (walls_mm[0] + walls_mm[1]),
        0.5 * (walls_mm[2] + walls_mm[3]),
    ];
    let runs = paths(&g, &ports, &br, d);
    for path in runs.into_iter().flat_map(|p| canonical(&g, p, centre)) {
        if path.len() < 2 {
            continue;
        }
        let closed = path.len() > 2 && path[0] == *path.last().unwrap();
        let pts = ports.along(&g, &path);
        let bp = pieces(&pts, d);
        let mut fitted: Vec<Option<Fitted>> = Vec::new();
        for k in 0..bp.len() - 1 {
            let (a, b) = (bp[k], bp[k + 1]);
            // A junction is where limbs meet, on none of them: left out of the fit where the
            // piece has two other nodes.
            let elems = |keep: &dyn Fn(usize) -> bool| -> Vec<[f64; 2]> {
                (a..=b)
                    .filter(|&k| keep(path[k]))
                    .flat_map(|k| g.elems[path[k]].iter().map(|&i| pos[i]))
                    .collect()
            };
            let mut fit = elems(&|n| g.deg(n) < 3);
            if fit.len() < 3 {
                fit = elems(&|_| true);
            }
            // A piece as thick as it is long (a short stretch of a thick band) takes the line
            // of its nodes (the skeleton) instead.
            let Some(ax) = axis(&fit)
                .filter(|e| le(e.lmin, 0.25 * e.lmax))
                .or_else(|| line_axis(&pts[a..=b]))
            else {
                fitted.push(None);
                continue;
            };
            let chord = [pts[b][0] - pts[a][0], pts[b][1] - pts[a][1]];
            let mut u = ax.u;
            if u[0] * chord[0] + u[1] * chord[1] < 0.0 {
                u = [-u[0], -u[1]];
            }
            let proj = |p: [f64; 2]| {
                let t = (p[0] - ax.c[0]) * u[0] + (p[1] - ax.c[1]) * u[1];
                [ax.c[0] + t * u[0], ax.c[1] + t * u[1]]
            };
            let (start, end) = (proj(pts[a]), proj(pts[b]));
            fitted.push(Some((
                Limb {
                    start,
                    end,
                    gamma_deg: gamma_deg(u),
                    slope_deg: slope_deg(u),
                    length_mm: dist(start, end),
                    elements: 0,
                },
                ax.c,
                u,
            )));
        }
        // A corner node's elements count in the limb whose axis passes nearer it, in both where
        // they pass equally near (as at a corner on a mirror line): counting it in the first
        // along the path would count mirror images differently.
        let np = fitted.len();
        let off = |k: usize, p: [f64; 2]| {
            fitted[k].as_ref().map_or(f64::INFINITY, |(_, c, u)| {
                ((p[0] - c[0]) * u[1] - (p[1] - c[1]) * u[0]).abs()
            })
        };
        // Whether the node `x` (an end of piece `k`) counts in piece `k`.
        let counts = |x: usize, k: usize| {
            let at_start = x == bp[k];
            let other = if at_start {
                (k > 0 || closed).then(|| (k + np - 1) % np)
            } else {
                (k + 1 < np || closed).then(|| (k + 1) % np)
            };
            match other {
                None => true,
                Some(o) if o == k => at_start,
                Some(o) => off(k, pts[x]) <= off(o, pts[x]) + TIE,
            }
        };
        let mut lims: Vec<(Limb, [f64; 2], [f64; 2])> = Vec::new();
        for k in 0..np {
            let Some((mut limb, c, _)) = fitted[k].clone() else {
                continue;
            };
            let (a, b) = (bp[k], bp[k + 1]);
            let ends = [a, b].into_iter().filter(|&x| counts(x, k));
            limb.elements = (a + 1..b)
                .chain(ends)
                .map(|x| path[x])
                .filter(|&n| g.deg(n) < 3)
                .map(|n| g.elems[n].len())
                .sum();
            lims.push((limb, c, pts[b]));
        }
        if lims.len() == 1 && lt(lims[0].0.length_mm, MIN_LIMB * d) {
            continue;
        }
        for w in lims.windows(2) {
            let (l1, c1, joint) = (&w[0].0, w[0].1, w[0].2);
            let (l2, c2) = (&w[1].0, w[1].1);
            let u1 = unit(l1);
            let u2 = unit(l2);
            let at = intersect(c1, u1, c2, u2)
                .filter(|x| le(dist(*x, joint), 3.0 * d))
                .unwrap_or(joint);
            let angle = (u1[0] * u2[0] + u1[1] * u2[1])
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees();
            let at_wall =
                lt(at[1] - walls_mm[2], WALL_REACH * d) || lt(walls_mm[3] - at[1], WALL_REACH * d);
            out.turns.push(Turn {
                at,
                angle_deg: angle,
                at_wall,
            });
        }
        out.limbs.extend(lims.into_iter().map(|l| l.0));
    }
    let total: f64 = out.limbs.iter().map(|l| l.length_mm).sum();
    if total > 0.0 {
        out.mean_gamma_deg = Some(
            out.limbs
                .iter()
                .map(|l| l.gamma_deg * l.length_mm)
                .sum::<f64>()
                / total,
        );
    }
    out.longest_mm = out.limbs.iter().map(|l| l.length_mm).fold(0.0, f64::max);
    out
}

/// `path` run from the model's `centre` outwards, so that mirror images run alike: of its two
/// ways, the one whose nodes' distances from the centre, in order, are the lesser sequence. A
/// ring opens likewise where that sequence is least, but a ring that is its own mirror image
/// (about a line through the centre) where it reads as mirror images both ways round (where
/// the mirror line crosses it), so that it splits alike either way. A ring that a mirror maps
/// onto itself turned half round (loops from junctions, chained through them) no opening
/// splits alike: it is cut into its two halves, mirror images of each other.
fn canonical(g: &Graph, mut path: Vec<usize>, centre: [f64; 2]) -> Vec<Vec<usize>> {
    let far = |n: usize| dist(g.pos[n], centre);
    // Whether the path read as `a` comes before the path read as `b` (distances within TIE
    // count as equal).
    let before = |a: &[usize], b: &[usize]| {
        for (&x, &y) in a.iter().zip(b) {
            let (dx, dy) = (far(x), far(y));
            if lt(dx, dy) {
                return true;
            }
            if lt(dy, dx) {
                return false;
            }
        }
        false
    };
    let reversed = |p: &[usize]| -> Vec<usize> { p.iter().rev().copied().collect() };
    let n = path.len();
    if n < 3 || path[0] != path[n - 1] {
        if before(&reversed(&path), &path) {
            path.reverse();
        }
        return vec![path];
    }
    path.pop();
    let n = n - 1;
    // Whether nodes `a` and `b` are mirror images about the vertical (axis 0) or horizontal (1)
    // line through the centre: mirrored, of as many elements and links.
    let mirrors = |a: usize, b: usize, axis: usize| {
        let mut m = g.pos[a];
        m[axis] = 2.0 * centre[axis] - m[axis];
        le(dist(g.pos[b], m), 0.0) && g.elems[a].len() == g.elems[b].len() && g.deg(a) == g.deg(b)
    };
    let at = |k: usize| path[k % n];
    // Read both ways round from node k, mirror images.
    let reflected =
        |k: usize, axis: usize| (0..=n / 2).all(|i| mirrors(at(k + i), at(k + n - i), axis));
    // Read from node k and from the node half round, mirror images.
    let turned = |k: usize, axis: usize| {
        n.is_multiple_of(2) && (0..n / 2).all(|i| mirrors(at(k + i), at(k + n / 2 + i), axis))
    };
    let starts = |test: &dyn Fn(usize, usize) -> bool| {
        [0, 1]
            .into_iter()
            .map(|axis| (0..n).filter(|&k| test(k, axis)).collect::<Vec<_>>())
            .find(|ks| !ks.is_empty())
    };
    let (starts, halves) = match starts(&reflected) {
        Some(ks) => (ks, false),
        None => match starts(&turned) {
            Some(ks) => (ks, true),
            None => ((0..n).collect(), false),
        },
    };
    let mut best: Option<Vec<usize>> = None;
    for k in starts {
        let mut fwd = path.clone();
        fwd.rotate_left(k);
        let mut bwd = reversed(&fwd);
        bwd.rotate_right(1);
        for cand in [fwd, bwd] {
            if best.as_ref().is_none_or(|b| before(&cand, b)) {
                best = Some(cand);
            }
        }
    }
    let mut ring = best.unwrap();
    ring.push(ring[0]);
    if halves {
        let (a, b) = (ring[..=n / 2].to_vec(), ring[n / 2..].to_vec());
        return [a, b]
            .into_iter()
            .flat_map(|h| canonical(g, h, centre))
            .collect();
    }
    vec![ring]
}

/// A piece's limb (its elements counted later) and axis (centre, direction).
type Fitted = (Limb, [f64; 2], [f64; 2]);

fn unit(l: &Limb) -> [f64; 2] {
    let v = [l.end[0] - l.start[0], l.end[1] - l.start[1]];
    let len = (v[0] * v[0] + v[1] * v[1]).sqrt();
    if len > 0.0 {
        [v[0] / len, v[1] / len]
    } else {
        let s = l.slope_deg.to_radians();
        [s.cos(), s.sin()]
    }
}
