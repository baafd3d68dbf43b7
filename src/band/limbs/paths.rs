//! Paths through the skeleton's junctions: a branch continues through the port that keeps its line.

use std::collections::BTreeMap;

use super::*;
use graph::Graph;

/// Unit direction leaving `p0` (the first node's port) along `nodes`: to the node `LEAVE` d
/// away, else to the farthest (a loop's last node is its first), else none (no default that a
/// mirror image would not share).
pub(super) fn leaving(g: &Graph, p0: [f64; 2], nodes: &[usize], d: f64) -> [f64; 2] {
    let away = |n: usize| dist(g.pos[n], p0);
    let far = nodes.iter().map(|&n| away(n)).fold(0.0, f64::max);
    let target = nodes[1..]
        .iter()
        .find(|&&n| !lt(away(n), LEAVE * d))
        .or_else(|| nodes.iter().find(|&&n| le(far, away(n))))
        .map_or(p0, |&n| g.pos[n]);
    let v = [target[0] - p0[0], target[1] - p0[1]];
    let len = (v[0] * v[0] + v[1] * v[1]).sqrt();
    if len > 0.0 {
        [v[0] / len, v[1] / len]
    } else {
        [0.0, 0.0]
    }
}

/// Where branches enter junctions. A junction node may span many rows (a fork of thick bands
/// shares columns); a branch enters it at its port: the mean position of the junction's
/// elements beside the branch's next node.
pub(super) struct Ports<'a> {
    pub(super) node_of: Vec<usize>,
    pub(super) start: Vec<u32>,
    pub(super) entries: Vec<u32>,
    pub(super) bonds: &'a [[u32; 2]],
    pub(super) pos: &'a [[f64; 2]],
}

impl<'a> Ports<'a> {
    pub(super) fn new(setup: &'a Setup, g: &Graph, pos: &'a [[f64; 2]]) -> Ports<'a> {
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

    pub(super) fn port(&self, g: &Graph, j: usize, next: usize) -> [f64; 2] {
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
    pub(super) fn along(&self, g: &Graph, path: &[usize]) -> Vec<[f64; 2]> {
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
pub(super) fn paths(g: &Graph, ports: &Ports, br: &[Vec<usize>], d: f64) -> Vec<Vec<usize>> {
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
                // continue each other: the ports must lie on one line, the line through the
                // junction along both (not along the first of the two, which would make the
                // pair's order, and so a mirror image, matter).
                let w = [ua[0] - ub[0], ua[1] - ub[1]];
                let wl = (w[0] * w[0] + w[1] * w[1]).sqrt().max(1e-12);
                let offset = ((pb[0] - pa[0]) * w[1] - (pb[1] - pa[1]) * w[0]).abs() / wl;
                if lt(turn, PAIR_TURN) && le(offset, PAIR_OFFSET * d) {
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
                    && lt(t2 - turn, AMBIGUOUS)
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
