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

use std::collections::{BTreeMap, BTreeSet};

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

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

struct Graph {
    pos: Vec<[f64; 2]>,
    elems: Vec<Vec<usize>>,
    adj: Vec<BTreeSet<usize>>,
    alive: Vec<bool>,
    /// Bounding box (x0, y0, x1, y1) of the positions of the nodes contracted into each node.
    extent: Vec<[f64; 4]>,
}

impl Graph {
    fn deg(&self, n: usize) -> usize {
        self.adj[n].len()
    }

    fn remove(&mut self, n: usize, heir: usize) {
        let nbrs: Vec<usize> = self.adj[n].iter().copied().collect();
        for m in nbrs {
            self.adj[m].remove(&n);
        }
        self.adj[n].clear();
        self.alive[n] = false;
        let e = std::mem::take(&mut self.elems[n]);
        self.elems[heir].extend(e);
    }

    fn path_len(&self, b: &[usize]) -> f64 {
        b.windows(2)
            .map(|w| dist(self.pos[w[0]], self.pos[w[1]]))
            .sum()
    }

    fn interior_elems(&self, b: &[usize]) -> usize {
        if b.len() <= 2 {
            0
        } else {
            b[1..b.len() - 1].iter().map(|&n| self.elems[n].len()).sum()
        }
    }

    /// Maximal paths between nodes of degree ≠ 2, then the pure cycles (first node repeated last).
    fn branches(&self) -> Vec<Vec<usize>> {
        let key = |a: usize, b: usize| (a.min(b), a.max(b));
        let mut used: BTreeSet<(usize, usize)> = BTreeSet::new();
        let mut visited = vec![false; self.pos.len()];
        let mut out = Vec::new();
        for n in 0..self.pos.len() {
            if !self.alive[n] || self.deg(n) == 2 {
                continue;
            }
            visited[n] = true;
            if self.deg(n) == 0 {
                out.push(vec![n]);
                continue;
            }
            for &m in &self.adj[n] {
                if used.contains(&key(n, m)) {
                    continue;
                }
                used.insert(key(n, m));
                let mut path = vec![n, m];
                let (mut prev, mut cur) = (n, m);
                while self.deg(cur) == 2 {
                    visited[cur] = true;
                    let next = *self.adj[cur].iter().find(|&&x| x != prev).unwrap();
                    if used.contains(&key(cur, next)) {
                        break;
                    }
                    used.insert(key(cur, next));
                    path.push(next);
                    prev = cur;
                    cur = next;
                }
                out.push(path);
            }
        }
        for s in 0..self.pos.len() {
            if !self.alive[s] || visited[s] {
                continue;
            }
            // All of this component has degree 2: a ring.
            let mut path = vec![s];
            visited[s] = true;
            let (mut prev, mut cur) = (s, *self.adj[s].iter().next().unwrap());
            while cur != s {
                visited[cur] = true;
                path.push(cur);
                let next = *self.adj[cur].iter().find(|&&x| x != prev).unwrap();
                prev = cur;
                cur = next;
            }
            path.push(s);
            out.push(path);
        }
        out
    }

    /// One cleaning pass; whether anything changed.
    fn clean(&mut self, d: f64) -> bool {
        let br = self.branches();
        let junction = |g: &Graph, n: usize| g.deg(n) >= 3;
        // Contract junctions joined by short branches.
        let mut rep: Vec<usize> = (0..self.pos.len()).collect();
        fn find(rep: &mut [usize], mut x: usize) -> usize {
            while rep[x] != x {
                rep[x] = rep[rep[x]];
                x = rep[x];
            }
            x
        }
        // Shortest first, and never into a cluster wider than a short branch (so a ladder of
        // bands with close rungs is not swallowed whole).
        let mut short: Vec<(f64, usize)> = br
            .iter()
            .enumerate()
            .filter(|(_, b)| {
                let (a, z) = (b[0], *b.last().unwrap());
                b.len() >= 2 && a != z && junction(self, a) && junction(self, z)
            })
            .map(|(k, b)| (self.path_len(b), k))
            .filter(|&(len, _)| len < SHORT_BRANCH * d)
            .collect();
        short.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let mut ext = self.extent.clone();
        let mut contracted = false;
        for (_, k) in short {
            let b = &br[k];
            let mut e = ext[find(&mut rep, b[0])];
            for &n in b {
                let f = ext[find(&mut rep, n)];
                e = [
                    e[0].min(f[0]),
                    e[1].min(f[1]),
                    e[2].max(f[2]),
                    e[3].max(f[3]),
                ];
            }
            if ((e[2] - e[0]).powi(2) + (e[3] - e[1]).powi(2)).sqrt() > SHORT_BRANCH * d {
                continue;
            }
            for &n in b {
                let (ra, rn) = (find(&mut rep, b[0]), find(&mut rep, n));
                if ra != rn {
                    rep[rn.max(ra)] = rn.min(ra);
                    contracted = true;
                }
            }
            let r = find(&mut rep, b[0]);
            ext[r] = e;
        }
        if contracted {
            let n = self.pos.len();
            let roots: Vec<usize> = (0..n).map(|i| find(&mut rep, i)).collect();
            let mut groups: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
            for (i, &r) in roots.iter().enumerate() {
                if self.alive[i] && r != i {
                    groups.entry(r).or_default().push(i);
                }
            }
            for (&r, members) in &groups {
                let mut all = vec![r];
                all.extend(members);
                let w: Vec<f64> = all
                    .iter()
                    .map(|&k| self.elems[k].len().max(1) as f64)
                    .collect();
                let total: f64 = w.iter().sum();
                let mut p = [0.0, 0.0];
                for (k, &m) in all.iter().enumerate() {
                    p[0] += self.pos[m][0] * w[k] / total;
                    p[1] += self.pos[m][1] * w[k] / total;
                }
                self.pos[r] = p;
                self.extent[r] = ext[r];
                for &m in members {
                    let e = std::mem::take(&mut self.elems[m]);
                    self.elems[r].extend(e);
                    self.alive[m] = false;
                }
            }
            let old = std::mem::take(&mut self.adj);
            self.adj = vec![BTreeSet::new(); n];
            for (i, set) in old.iter().enumerate() {
                for &j in set {
                    let (ri, rj) = (roots[i], roots[j]);
                    if ri != rj {
                        self.adj[ri].insert(rj);
                        self.adj[rj].insert(ri);
                    }
                }
            }
            return true;
        }
        // Spurs.
        let mut spurs = Vec::new();
        for b in &br {
            let (a, z) = (b[0], *b.last().unwrap());
            if b.len() < 2 || self.path_len(b) >= SHORT_BRANCH * d {
                continue;
            }
            if self.deg(a) == 1 && junction(self, z) {
                spurs.push((b[..b.len() - 1].to_vec(), z));
            } else if self.deg(z) == 1 && junction(self, a) {
                spurs.push((b[1..].to_vec(), a));
            }
        }
        if !spurs.is_empty() {
            for (nodes, heir) in spurs {
                for n in nodes {
                    if self.alive[n] && self.alive[heir] {
                        self.remove(n, heir);
                    }
                }
            }
            return true;
        }
        // Bubbles and short loops.
        let mut groups: BTreeMap<(usize, usize), Vec<usize>> = BTreeMap::new();
        for (k, b) in br.iter().enumerate() {
            let (a, z) = (b[0], *b.last().unwrap());
            if b.len() >= 2 && junction(self, a) && junction(self, z) {
                groups.entry((a.min(z), a.max(z))).or_default().push(k);
            }
        }
        let mut changed = false;
        for (&(a, z), ks) in &groups {
            let short = ks.iter().all(|&k| self.path_len(&br[k]) < BUBBLE * d);
            if !short || (a != z && ks.len() < 2) {
                continue;
            }
            // Keep the branch with most elements (a loop back to one junction keeps none).
            let keep = if a == z {
                None
            } else {
                ks.iter()
                    .copied()
                    .max_by_key(|&k| (self.interior_elems(&br[k]), usize::MAX - k))
            };
            for &k in ks {
                if Some(k) == keep {
                    continue;
                }
                let b = &br[k];
                if b.len() == 2 {
                    self.adj[a].remove(&z);
                    self.adj[z].remove(&a);
                } else {
                    for &n in &b[1..b.len() - 1] {
                        if self.alive[n] {
                            self.remove(n, a);
                        }
                    }
                }
                changed = true;
            }
        }
        changed
    }
}

/// Skeleton graph of the band elements `members`; `pos` is every element's position (mm).
fn skeleton(setup: &Setup, members: &[usize], pos: &[[f64; 2]]) -> Graph {
    let lat = &setup.lattice;
    let column = |i: usize| {
        let [r, c] = lat.row_col[i];
        c as usize + (r as usize % 2)
    };
    let mut by_col: BTreeMap<usize, Vec<(u32, usize)>> = BTreeMap::new();
    for &i in members {
        by_col
            .entry(column(i))
            .or_default()
            .push((lat.row_col[i][0], i));
    }
    let mut node_of = vec![usize::MAX; lat.len()];
    let mut elems: Vec<Vec<usize>> = Vec::new();
    for (_, mut list) in by_col {
        list.sort();
        let mut last_row: Option<u32> = None;
        for (row, i) in list {
            if last_row.is_none_or(|r| row > r + 1) {
                elems.push(Vec::new());
            }
            node_of[i] = elems.len() - 1;
            elems.last_mut().unwrap().push(i);
            last_row = Some(row);
        }
    }
    let pos_n: Vec<[f64; 2]> = elems
        .iter()
        .map(|e| {
            let n = e.len() as f64;
            [
                e.iter().map(|&i| pos[i][0]).sum::<f64>() / n,
                e.iter().map(|&i| pos[i][1]).sum::<f64>() / n,
            ]
        })
        .collect();
    let mut adj = vec![BTreeSet::new(); elems.len()];
    let (start, entries) = lat.adjacency();
    for &i in members {
        for &e in &entries[start[i] as usize..start[i + 1] as usize] {
            let [a, b] = lat.bonds[(e >> 1) as usize];
            let j = if a as usize == i { b } else { a } as usize;
            let (ni, nj) = (node_of[i], node_of[j]);
            if nj != usize::MAX && ni != nj {
                adj[ni].insert(nj);
                adj[nj].insert(ni);
            }
        }
    }
    let alive = vec![true; elems.len()];
    Graph {
        extent: pos_n.iter().map(|p| [p[0], p[1], p[0], p[1]]).collect(),
        pos: pos_n,
        elems,
        adj,
        alive,
    }
}

/// Unit direction leaving `p0` (the first node's port) along `nodes` (to the node `LEAVE` d away).
fn leaving(g: &Graph, p0: [f64; 2], nodes: &[usize], d: f64) -> [f64; 2] {
    let mut target = g.pos[*nodes.last().unwrap()];
    for &n in &nodes[1..] {
        if dist(g.pos[n], p0) >= LEAVE * d {
            target = g.pos[n];
            break;
        }
    }
    let v = [target[0] - p0[0], target[1] - p0[1]];
    let len = (v[0] * v[0] + v[1] * v[1]).sqrt();
    if len > 0.0 {
        [v[0] / len, v[1] / len]
    } else {
        [1.0, 0.0]
    }
}

/// Where branches enter junctions. A junction node may span many rows (a fork of thick bands
/// shares columns); a branch enters it at its port: the mean position of the junction's
/// elements beside the branch's next node.
struct Ports<'a> {
    node_of: Vec<usize>,
    start: Vec<u32>,
    entries: Vec<u32>,
    bonds: &'a [[u32; 2]],
    pos: &'a [[f64; 2]],
}

impl<'a> Ports<'a> {
    fn new(setup: &'a Setup, g: &Graph, pos: &'a [[f64; 2]]) -> Ports<'a> {
        let mut node_of = vec![usize::MAX; setup.lattice.len()];
        for (n, e) in g.elems.iter().enumerate() {
            if g.alive[n] {
                for &i in e {
                    node_of[i] = n;
                }
            }
        }
        let (start, entries) = setup.lattice.adjacency();
        Ports {
            node_of,
            start,
            entries,
            bonds: &setup.lattice.bonds,
            pos,
        }
    }

    fn port(&self, g: &Graph, j: usize, next: usize) -> [f64; 2] {
        let (mut sum, mut n) = ([0.0, 0.0], 0usize);
        for &i in &g.elems[j] {
            let beside = self.entries[self.start[i] as usize..self.start[i + 1] as usize]
                .iter()
                .any(|&e| {
                    let [a, b] = self.bonds[(e >> 1) as usize];
                    let k = if a as usize == i { b } else { a } as usize;
                    self.node_of[k] == next
                });
            if beside {
                sum[0] += self.pos[i][0];
                sum[1] += self.pos[i][1];
                n += 1;
            }
        }
        if n == 0 {
            g.pos[j]
        } else {
            [sum[0] / n as f64, sum[1] / n as f64]
        }
    }

    /// Positions along a path: junctions at the mean of their ports on either side.
    fn along(&self, g: &Graph, path: &[usize]) -> Vec<[f64; 2]> {
        (0..path.len())
            .map(|k| {
                let n = path[k];
                if g.deg(n) < 3 || path.len() < 2 {
                    return g.pos[n];
                }
                let mut sides = Vec::new();
                if k > 0 {
                    sides.push(self.port(g, n, path[k - 1]));
                }
                if k + 1 < path.len() {
                    sides.push(self.port(g, n, path[k + 1]));
                }
                let m = sides.len() as f64;
                [
                    sides.iter().map(|p| p[0]).sum::<f64>() / m,
                    sides.iter().map(|p| p[1]).sum::<f64>() / m,
                ]
            })
            .collect()
    }
}

/// Chains the branches into paths through the junctions where they continue straight.
fn paths(g: &Graph, ports: &Ports, br: &[Vec<usize>], d: f64) -> Vec<Vec<usize>> {
    // Branch ends at junctions: (junction, branch, end) with end 0 = first node.
    type End = (usize, usize, ([f64; 2], [f64; 2]));
    let mut at: BTreeMap<usize, Vec<End>> = BTreeMap::new();
    for (k, b) in br.iter().enumerate() {
        if b.len() < 2 {
            continue;
        }
        for end in 0..2 {
            let nodes: Vec<usize> = if end == 0 {
                b.clone()
            } else {
                b.iter().rev().copied().collect()
            };
            if g.deg(nodes[0]) >= 3 {
                at.entry(nodes[0]).or_default().push((k, end, {
                    let p = ports.port(g, nodes[0], nodes[1]);
                    (leaving(g, p, &nodes, d), p)
                }));
            }
        }
    }
    let mut partner: BTreeMap<(usize, usize), (usize, usize)> = BTreeMap::new();
    for ends in at.values() {
        let mut pairs = Vec::new();
        for (x, a) in ends.iter().enumerate() {
            for b in &ends[x + 1..] {
                if a.0 == b.0 {
                    continue;
                }
                let ((ua, pa), (ub, pb)) = (a.2, b.2);
                let c = -(ua[0] * ub[0] + ua[1] * ub[1]);
                let turn = c.clamp(-1.0, 1.0).acos().to_degrees();
                // Two parallel bands entering one thick junction at different heights do not
                // continue each other: the ports must lie on one line.
                let offset = ((pb[0] - pa[0]) * ua[1] - (pb[1] - pa[1]) * ua[0]).abs();
                if turn < PAIR_TURN && offset <= PAIR_OFFSET * d {
                    pairs.push((turn, (a.0, a.1), (b.0, b.1)));
                }
            }
        }
        pairs.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.cmp(&q.1)).then(p.2.cmp(&q.2)));
        for (x, &(turn, a, b)) in pairs.iter().enumerate() {
            let free = |e: &(usize, usize)| !partner.contains_key(e);
            if !free(&a) || !free(&b) {
                continue;
            }
            // A fork that continues equally well along two branches continues along neither.
            let rival = pairs.iter().enumerate().any(|(y, &(t2, c, e))| {
                y != x
                    && t2 - turn < AMBIGUOUS
                    && free(&c)
                    && free(&e)
                    && (c == a || c == b || e == a || e == b)
            });
            if !rival {
                partner.insert(a, b);
                partner.insert(b, a);
            }
        }
    }
    let oriented = |k: usize, end: usize| -> Vec<usize> {
        if end == 0 {
            br[k].clone()
        } else {
            br[k].iter().rev().copied().collect()
        }
    };
    let mut done = vec![false; br.len()];
    let mut out = Vec::new();
    let walk = |k0: usize, e0: usize, done: &mut Vec<bool>| -> Vec<usize> {
        let mut path = oriented(k0, e0);
        let (mut k, mut e) = (k0, e0);
        done[k] = true;
        while let Some(&(k2, e2)) = partner.get(&(k, 1 - e)) {
            if done[k2] {
                break;
            }
            done[k2] = true;
            path.extend(oriented(k2, e2).into_iter().skip(1));
            (k, e) = (k2, e2);
        }
        path
    };
    for k in 0..br.len() {
        if done[k] {
            continue;
        }
        if !partner.contains_key(&(k, 0)) {
            out.push(walk(k, 0, &mut done));
        } else if !partner.contains_key(&(k, 1)) {
            out.push(walk(k, 1, &mut done));
        }
    }
    for k in 0..br.len() {
        if !done[k] {
            out.push(walk(k, 0, &mut done));
        }
    }
    out
}

/// Douglas–Peucker breakpoints (indices into `pts`, first and last included).
fn split(pts: &[[f64; 2]], tol: f64) -> Vec<usize> {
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
fn line_angle(u: [f64; 2], v: [f64; 2]) -> f64 {
    (u[0] * v[0] + u[1] * v[1])
        .abs()
        .clamp(0.0, 1.0)
        .acos()
        .to_degrees()
}

fn max_offset(pts: &[[f64; 2]]) -> f64 {
    match axis(pts) {
        Some(a) => pts
            .iter()
            .map(|p| ((p[0] - a.c[0]) * a.u[1] - (p[1] - a.c[1]) * a.u[0]).abs())
            .fold(0.0, f64::max),
        None => 0.0,
    }
}

fn direction(pts: &[[f64; 2]]) -> [f64; 2] {
    axis(pts).map_or([1.0, 0.0], |a| a.u)
}

/// Breakpoints of a path after splitting and merging.
fn pieces(pts: &[[f64; 2]], d: f64) -> Vec<usize> {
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

fn intersect(p: [f64; 2], u: [f64; 2], q: [f64; 2], v: [f64; 2]) -> Option<[f64; 2]> {
    let den = u[0] * v[1] - u[1] * v[0];
    if den.abs() < 1e-9 {
        return None;
    }
    let r = [q[0] - p[0], q[1] - p[1]];
    let s = (r[0] * v[1] - r[1] * v[0]) / den;
    Some([p[0] + s * u[0], p[1] + s * u[1]])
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
