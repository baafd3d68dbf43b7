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

    /// Mean squared distance of the interior nodes of branch `b` from the line through its ends.
    fn off_line(&self, b: &[usize]) -> f64 {
        let (p, q) = (self.pos[b[0]], self.pos[b[b.len() - 1]]);
        let v = [q[0] - p[0], q[1] - p[1]];
        let len = (v[0] * v[0] + v[1] * v[1]).sqrt().max(1e-12);
        let inner = &b[1..b.len() - 1];
        inner
            .iter()
            .map(|&n| {
                let w = [self.pos[n][0] - p[0], self.pos[n][1] - p[1]];
                ((w[0] * v[1] - w[1] * v[0]) / len).powi(2)
            })
            .sum::<f64>()
            / inner.len().max(1) as f64
    }

    /// Merges the interior nodes of branch `b2` into those of `b1` (as many, between the same
    /// junctions), each pair at its weighted mean.
    fn overlay(&mut self, b1: &[usize], b2: &[usize]) {
        let b2: Vec<usize> = if b2[0] == b1[0] {
            b2.to_vec()
        } else {
            b2.iter().rev().copied().collect()
        };
        for (&n, &m) in b1.iter().zip(&b2).skip(1).take(b1.len() - 2) {
            let (wn, wm) = (self.elems[n].len() as f64, self.elems[m].len() as f64);
            let w = (wn + wm).max(1.0);
            self.pos[n] = [
                (self.pos[n][0] * wn + self.pos[m][0] * wm) / w,
                (self.pos[n][1] * wn + self.pos[m][1] * wm) / w,
            ];
            let (e, f) = (self.extent[n], self.extent[m]);
            self.extent[n] = [
                e[0].min(f[0]),
                e[1].min(f[1]),
                e[2].max(f[2]),
                e[3].max(f[3]),
            ];
            self.remove(m, n);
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

    fn junction(&self, n: usize) -> bool {
        self.deg(n) >= 3
    }

    /// One cleaning pass; whether anything changed. A pass does the first of contracting
    /// short branches, cutting spurs and popping bubbles that changes the graph, so that each
    /// is decided on the branches of the graph as it then stands.
    pub(super) fn clean(&mut self, d: f64) -> bool {
        let br = self.branches();
        self.contract_short_branches(&br, d) || self.cut_spurs(&br, d) || self.pop_bubbles(&br, d)
    }

    /// Branches between two distinct junctions shorter than a short branch, as `(length,
    /// index in br)`, shortest first.
    fn short_branches(&self, br: &[Vec<usize>], d: f64) -> Vec<(f64, usize)> {
        let mut short: Vec<(f64, usize)> = br
            .iter()
            .enumerate()
            .filter(|(_, b)| {
                let (a, z) = (b[0], *b.last().unwrap());
                b.len() >= 2 && a != z && self.junction(a) && self.junction(z)
            })
            .map(|(k, b)| (self.path_len(b), k))
            .filter(|&(len, _)| lt(len, SHORT_BRANCH * d))
            .collect();
        short.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        short
    }

    /// Contracts junctions joined by short branches; whether any were.
    fn contract_short_branches(&mut self, br: &[Vec<usize>], d: f64) -> bool {
        // Shortest first, and never into a cluster wider than a short branch (so a ladder of
        // bands with close rungs is not swallowed whole).
        let short = self.short_branches(br, d);
        let mut rep: Vec<usize> = (0..self.pos.len()).collect();
        let mut ext = self.extent.clone();
        let mut contracted = false;
        // Branches of one length (mirror images) contract together: each that fits, but none
        // whose cluster the others then widen too far, so that neither goes first.
        let mut x = 0;
        while x < short.len() {
            let len0 = short[x].0;
            let group: Vec<usize> = short[x..]
                .iter()
                .take_while(|s| s.0 <= len0 + TIE)
                .map(|s| s.1)
                .collect();
            x += group.len();
            let fit = |k: &usize| {
                let (mut rep, mut ext) = (rep.clone(), ext.clone());
                let r = join(&mut rep, &mut ext, &br[*k]);
                le(span(ext[r]), SHORT_BRANCH * d)
            };
            let fits: Vec<usize> = group.into_iter().filter(fit).collect();
            let (mut rep2, mut ext2) = (rep.clone(), ext.clone());
            for &k in &fits {
                join(&mut rep2, &mut ext2, &br[k]);
            }
            for k in fits {
                let r = find(&mut rep2, br[k][0]);
                if le(span(ext2[r]), SHORT_BRANCH * d) {
                    let b = &br[k];
                    contracted |= b.iter().any(|&n| find(&mut rep, n) != find(&mut rep, b[0]));
                    join(&mut rep, &mut ext, b);
                }
            }
        }
        if contracted {
            self.contract(&mut rep, &ext);
        }
        contracted
    }

    /// Merges each cluster of `rep` into its root, at the weighted mean of its nodes and with
    /// its extent from `ext`, and joins the roots as their members were joined.
    fn contract(&mut self, rep: &mut [usize], ext: &[[f64; 4]]) {
        let n = self.pos.len();
        let roots: Vec<usize> = (0..n).map(|i| find(rep, i)).collect();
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
    }

    /// Removes short branches from a junction to a free end, into the junction; whether any.
    fn cut_spurs(&mut self, br: &[Vec<usize>], d: f64) -> bool {
        let mut spurs = Vec::new();
        for b in br {
            let (a, z) = (b[0], *b.last().unwrap());
            if b.len() < 2 || !lt(self.path_len(b), SHORT_BRANCH * d) {
                continue;
            }
            if self.deg(a) == 1 && self.junction(z) {
                spurs.push((b[..b.len() - 1].to_vec(), z));
            } else if self.deg(z) == 1 && self.junction(a) {
                spurs.push((b[1..].to_vec(), a));
            }
        }
        if spurs.is_empty() {
            return false;
        }
        for (nodes, heir) in spurs {
            for n in nodes {
                if self.alive[n] && self.alive[heir] {
                    self.remove(n, heir);
                }
            }
        }
        true
    }

    /// Resolves bubbles (short branches between the same two junctions) and short loops to
    /// one branch each, or none for a loop; whether any.
    fn pop_bubbles(&mut self, br: &[Vec<usize>], d: f64) -> bool {
        let mut groups: BTreeMap<(usize, usize), Vec<usize>> = BTreeMap::new();
        for (k, b) in br.iter().enumerate() {
            let (a, z) = (b[0], *b.last().unwrap());
            if b.len() >= 2 && self.junction(a) && self.junction(z) {
                groups.entry((a.min(z), a.max(z))).or_default().push(k);
            }
        }
        // Every bubble is decided on the graph as it stands, before any changes: deciding one
        // after another has changed its neighbour would tell mirror images apart.
        let mut overlays = Vec::new();
        let mut cuts = Vec::new();
        let mut moves = Vec::new();
        for (&(a, z), ks) in &groups {
            let short = ks.iter().all(|&k| lt(self.path_len(&br[k]), BUBBLE * d));
            if !short || (a != z && ks.len() < 2) {
                continue;
            }
            // A loop back to one junction keeps no branch.
            let keep = if a == z {
                None
            } else {
                Some(self.kept_branch(br, ks, &mut overlays))
            };
            for &k in ks {
                if Some(k) == keep || overlays.iter().any(|o| o.1 == k) {
                    continue;
                }
                let b = &br[k];
                if b.len() == 2 {
                    cuts.push((a, z));
                }
                for &n in &b[1..b.len() - 1] {
                    let heir = keep.map_or(Some(a), |kk| self.heir_of(&br[kk], n));
                    moves.push((n, heir, a));
                }
            }
        }
        let changed = !(overlays.is_empty() && cuts.is_empty() && moves.is_empty());
        for (k1, k2) in overlays {
            self.overlay(&br[k1], &br[k2]);
        }
        for (a, z) in cuts {
            self.adj[a].remove(&z);
            self.adj[z].remove(&a);
        }
        for (n, heir, a) in moves {
            if heir.is_none() {
                self.elems[n].clear();
            }
            self.remove(n, heir.unwrap_or(a));
        }
        changed
    }

    /// The branch of bubble `ks` (between two distinct junctions) that stays: the one with
    /// most elements, of equals the nearest to the line between the junctions, then the
    /// shortest. Two still equal (mirror images of each other) merge node by node into their
    /// middle line: the pair goes to `overlays` and the first stays.
    fn kept_branch(
        &self,
        br: &[Vec<usize>],
        ks: &[usize],
        overlays: &mut Vec<(usize, usize)>,
    ) -> usize {
        let most = ks.iter().map(|&k| self.interior_elems(&br[k])).max();
        let mut best: Vec<usize> = ks
            .iter()
            .copied()
            .filter(|&k| Some(self.interior_elems(&br[k])) == most)
            .collect();
        let keys: [&dyn Fn(usize) -> f64; 2] =
            [&|k| self.off_line(&br[k]), &|k| self.path_len(&br[k])];
        for key in keys {
            let least = best.iter().map(|&k| key(k)).fold(f64::INFINITY, f64::min);
            best.retain(|&k| le(key(k), least));
        }
        if let [k1, k2] = best[..] {
            if br[k1].len() == br[k2].len() && br[k1].len() > 2 {
                overlays.push((k1, k2));
                best.retain(|&k| k != k2);
            }
        }
        best[0]
    }

    /// Which node of the kept branch `kept` node `n` of a popped one passes its elements to:
    /// the nearest (not all to one junction, which mirror images would not share); of equally
    /// near, a junction, else the one with more elements, else (on a mirror line between two
    /// mirror images) none.
    fn heir_of(&self, kept: &[usize], n: usize) -> Option<usize> {
        let near = |m: usize| dist(self.pos[m], self.pos[n]);
        let least = kept.iter().map(|&m| near(m)).fold(f64::INFINITY, f64::min);
        let key = |m: usize| (self.deg(m) >= 3, self.elems[m].len());
        let near: Vec<usize> = kept
            .iter()
            .copied()
            .filter(|&m| le(near(m), least))
            .collect();
        let best = near.iter().map(|&m| key(m)).max();
        let best: Vec<usize> = near.into_iter().filter(|&m| Some(key(m)) == best).collect();
        (best.len() == 1).then(|| best[0])
    }
}

/// The root of `x`'s cluster, halving the path on the way.
fn find(rep: &mut [usize], mut x: usize) -> usize {
    while rep[x] != x {
        rep[x] = rep[rep[x]];
        x = rep[x];
    }
    x
}

/// Joins `b`'s nodes into one cluster, of their clusters' joint extent; its root.
fn join(rep: &mut [usize], ext: &mut [[f64; 4]], b: &[usize]) -> usize {
    let mut e = ext[find(rep, b[0])];
    for &n in b {
        let f = ext[find(rep, n)];
        e = [
            e[0].min(f[0]),
            e[1].min(f[1]),
            e[2].max(f[2]),
            e[3].max(f[3]),
        ];
    }
    for &n in b {
        let (ra, rn) = (find(rep, b[0]), find(rep, n));
        if ra != rn {
            rep[rn.max(ra)] = rn.min(ra);
        }
    }
    let r = find(rep, b[0]);
    ext[r] = e;
    r
}

/// The diagonal of an extent.
fn span(e: [f64; 4]) -> f64 {
    ((e[2] - e[0]).powi(2) + (e[3] - e[1]).powi(2)).sqrt()
}

/// The skeleton column of the site at `[row, col]` of a lattice `columns` wide, numbered from
/// the centre column (0) outwards, negative to the left. In half diameters from the left wall a
/// site lies at h = 2·col + 1 (even rows) or 2·col + 2 (odd rows), the centre at h = columns.
/// Left of the centre column each column pairs an odd-row site with the even-row site ½ d to
/// its right, right of it the mirror image, so that mirrored sites lie in mirrored columns; the
/// centre column (the sites within d of the centre, ½ d for an odd number of columns) is its own
/// mirror image.
pub(super) fn column(columns: usize, [row, col]: [u32; 2]) -> i64 {
    let h = 2 * col as i64 + 1 + (row as i64 % 2);
    let c = columns as i64;
    let w = 2 - c % 2;
    if (h - c).abs() <= w {
        0
    } else if h < c {
        h / 2 - (c - w) / 2
    } else {
        (c - w) / 2 - (2 * c - h) / 2
    }
}

/// Skeleton graph of the band elements `members`; `pos` is every element's position (mm).
pub(super) fn skeleton(setup: &Setup, members: &[usize], pos: &[[f64; 2]]) -> Graph {
    let lat = &setup.lattice;
    let column = |i: usize| column(lat.columns, lat.row_col[i]);
    let mut by_col: BTreeMap<i64, Vec<(u32, usize)>> = BTreeMap::new();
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
