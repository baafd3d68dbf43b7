//! The band's skeleton cut into straight limbs: a zigzag gives its limbs, a thick straight band one.
//!
//! 1. Skeleton nodes by lattice column. Column b holds the even-row site at x = (b + ½) d and
//!    the odd-row site at x = b·d, so consecutive rows of one column are lattice neighbours. In
//!    each column the band elements split into runs of consecutive rows; each run is one node at
//!    the mean (current) position of its elements.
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
//!    most elements stays, and a loop shorter than 5 d back to one junction goes.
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
//!    1 d; then, until nothing changes, a piece shorter than 2 d is dissolved into its neighbours
//!    and two consecutive pieces merge when their principal directions differ by less than 15° or
//!    their union still lies within 1 d of its principal axis; last, each corner moves by up to
//!    three nodes to where the two pieces beside it fit their lines best (least squares), twice
//!    over. Each piece is a limb: the principal axis of the elements of its nodes (junction nodes
//!    left out: there several limbs share columns, so they lie on none; where those elements lie
//!    less than twice as long as wide, the principal axis of its nodes), its ends the projections
//!    of its end nodes, its elements those of its nodes (a corner node counted in the first of
//!    its limbs, a junction in none). Paths shorter than 1.5 d give no limb; a ring without
//!    junctions is opened at its first node.
//! 5. A turn is where consecutive limbs of a path meet: the intersection of their axes (the shared
//!    node when that lies over 3 d away), the turn angle between their directions along the path
//!    (0° = straight on), and whether it lies within 2.5 d of the bottom or top wall (its centre
//!    at most the third row from the wall).

mod geometry;
mod graph;
mod paths;

use geometry::*;
use graph::*;
use paths::*;

use serde::Serialize;

use super::arms::{axis, gamma_deg, slope_deg};
use crate::setup::Setup;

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
    for path in paths(&g, &ports, &br, d) {
        if path.len() < 2 {
            continue;
        }
        let closed = path.len() > 2 && path[0] == *path.last().unwrap();
        let pts = ports.along(&g, &path);
        let bp = pieces(&pts, d);
        let mut lims: Vec<(Limb, [f64; 2], [f64; 2])> = Vec::new();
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
                .filter(|e| e.lmin <= 0.25 * e.lmax)
                .or_else(|| axis(&pts[a..=b]))
            else {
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
            let last = k + 2 == bp.len();
            let upto = if last && !closed { b + 1 } else { b };
            let elements = path[a..upto]
                .iter()
                .filter(|&&n| g.deg(n) < 3)
                .map(|&n| g.elems[n].len())
                .sum();
            lims.push((
                Limb {
                    start,
                    end,
                    gamma_deg: gamma_deg(u),
                    slope_deg: slope_deg(u),
                    length_mm: dist(start, end),
                    elements,
                },
                ax.c,
                pts[b],
            ));
        }
        if lims.len() == 1 && lims[0].0.length_mm < MIN_LIMB * d {
            continue;
        }
        for w in lims.windows(2) {
            let (l1, c1, joint) = (&w[0].0, w[0].1, w[0].2);
            let (l2, c2) = (&w[1].0, w[1].1);
            let u1 = unit(l1);
            let u2 = unit(l2);
            let at = intersect(c1, u1, c2, u2)
                .filter(|x| dist(*x, joint) <= 3.0 * d)
                .unwrap_or(joint);
            let angle = (u1[0] * u2[0] + u1[1] * u2[1])
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees();
            let at_wall =
                at[1] - walls_mm[2] < WALL_REACH * d || walls_mm[3] - at[1] < WALL_REACH * d;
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
