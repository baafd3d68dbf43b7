//! The fast numbering of bonds and the runs the loops walk, derived from any bond list.
//!
//! Bonds are sorted by the index difference of their ends, then by their first end: in the
//! close-packed lattice that groups them by orientation, and a maximal stretch in which both
//! ends step by one element is a [`BondRun`] that reads contiguous slices of the element
//! arrays. Elements are grouped into [`ElemRun`]s of consecutive elements whose bonds, in the
//! twin's gathering order (`Model::adj`), sit at the same offsets in the fast numbering with
//! the same signs: the force sum of a run is then one slice per bond slot, in the twin's order.

use crate::model::state::Model;

/// Bonds `start..start + len` (fast numbering) join elements `i0 + k` and `j0 + k`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BondRun {
    pub start: usize,
    pub len: usize,
    pub i0: usize,
    pub j0: usize,
}

/// One bond of each element of an [`ElemRun`]: element `e` adds (`plus`: it is the bond's second
/// element) or subtracts the force of fast bond `e + offset`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Slot {
    pub offset: isize,
    pub plus: bool,
}

/// Elements `first..first + len`, each with the bonds `slots` (in the twin's gathering order).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ElemRun {
    pub first: usize,
    pub len: usize,
    pub slots: Vec<Slot>,
}

/// The fast numbering and its runs.
#[derive(Debug, Clone)]
pub struct Layout {
    /// `perm[k]`: the twin's index of fast bond `k`.
    pub perm: Vec<u32>,
    /// `inv[b]`: the fast index of the twin's bond `b`.
    pub inv: Vec<u32>,
    pub bond_runs: Vec<BondRun>,
    pub elem_runs: Vec<ElemRun>,
    /// `Model::adj` with fast bond indices: `fast << 1 | end`, in the same order.
    pub adj: Vec<u32>,
}

impl Layout {
    pub fn new<T>(model: &Model<T>) -> Layout {
        let ends = &model.bond_ends;
        let mut perm: Vec<u32> = (0..ends.len() as u32).collect();
        perm.sort_by_key(|&b| {
            let [i, j] = ends[b as usize];
            (j as i64 - i as i64, i)
        });
        let mut inv = vec![0u32; perm.len()];
        for (k, &b) in perm.iter().enumerate() {
            inv[b as usize] = k as u32;
        }
        let mut bond_runs: Vec<BondRun> = Vec::new();
        for (k, &b) in perm.iter().enumerate() {
            let [i, j] = ends[b as usize].map(|e| e as usize);
            match bond_runs.last_mut() {
                Some(r) if r.i0 + r.len == i && r.j0 + r.len == j => r.len += 1,
                _ => bond_runs.push(BondRun {
                    start: k,
                    len: 1,
                    i0: i,
                    j0: j,
                }),
            }
        }
        let adj: Vec<u32> = model
            .adj
            .iter()
            .map(|&e| (inv[(e >> 1) as usize] << 1) | (e & 1))
            .collect();
        let mut elem_runs: Vec<ElemRun> = Vec::new();
        for i in 0..model.elem_ff.len() {
            let (s, t) = (model.adj_start[i] as usize, model.adj_start[i + 1] as usize);
            let slots: Vec<Slot> = adj[s..t]
                .iter()
                .map(|&e| Slot {
                    offset: (e >> 1) as isize - i as isize,
                    plus: e & 1 == 1,
                })
                .collect();
            match elem_runs.last_mut() {
                Some(r) if r.slots == slots => r.len += 1,
                _ => elem_runs.push(ElemRun {
                    first: i,
                    len: 1,
                    slots,
                }),
            }
        }
        Layout {
            perm,
            inv,
            bond_runs,
            elem_runs,
            adj,
        }
    }

    /// The bond runs cut to fast bonds `start..start + n` (one thread's share).
    pub fn bond_runs_in(&self, start: usize, n: usize) -> Vec<BondRun> {
        let end = start + n;
        self.bond_runs
            .iter()
            .filter_map(|r| {
                let (a, b) = (r.start.max(start), (r.start + r.len).min(end));
                (a < b).then(|| BondRun {
                    start: a,
                    len: b - a,
                    i0: r.i0 + (a - r.start),
                    j0: r.j0 + (a - r.start),
                })
            })
            .collect()
    }

    /// The element runs cut to elements `start..start + n`.
    pub fn elem_runs_in(&self, start: usize, n: usize) -> Vec<ElemRun> {
        let end = start + n;
        self.elem_runs
            .iter()
            .filter_map(|r| {
                let (a, b) = (r.first.max(start), (r.first + r.len).min(end));
                (a < b).then(|| ElemRun {
                    first: a,
                    len: b - a,
                    slots: r.slots.clone(),
                })
            })
            .collect()
    }
}
