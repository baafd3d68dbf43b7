//! The band skeleton: the compacted elements as a graph, contracted to junctions and branches.

use std::collections::{BTreeMap, BTreeSet};

use super::*;

pub(super) fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

pub(super) struct Graph {
    pub(super) pos: Vec<[f64; 2]>,
    pub(super) elems: Vec<Vec<usize>>,
    pub(super) adj: Vec<BTreeSet<usize>>,
    pub(super) alive: Vec<bool>,
    /// Bounding box (x0, y0, x1, y1) of the positions of the nodes contracted into each node.
    pub(super) extent: Vec<[f64; 4]>,
}

impl Graph {
    pub(super) fn deg(&self, n: usize) -> usize {
        self.adj[n].len()
    }

    pub(super) fn remove(&mut self, n: usize, heir: usize) {
        let nbrs: Vec<usize> = self.adj[n].iter().copied().collect();
        for m in nbrs {
            self.adj[m].remove(&n);
        }
        self.adj[n].clear();
        self.alive[n] = false;
        let e = std::mem::take(&mut self.elems[n]);
        self.elems[heir].extend(e);
    }

    pub(super) fn path_len(&self, b: &[usize]) -> f64 {
        b.windows(2)
            .map(|w| dist(self.pos[w[0]], self.pos[w[1]]))
            .sum()
    }

    pub(super) fn interior_elems(&self, b: &[usize]) -> usize {
        if b.len() <= 2 {
            0
        } else {
            b[1..b.len() - 1].iter().map(|&n| self.elems[n].len()).sum()
        }
    }

    /// Maximal paths between nodes of degree ≠ 2, then the pure cycles (first node repeated last).
    pub(super) fn branches(&self) -> Vec<Vec<usize>> {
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
    pub(super) fn clean(&mut self, d: f64) -> bool {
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
pub(super) fn skeleton(setup: &Setup, members: &[usize], pos: &[[f64; 2]]) -> Graph {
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
