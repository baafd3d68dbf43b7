//! The model in the fast layout, and the state converted from and to the twin's [`State`].

use super::numbering::Layout;
use super::soa::{Bonds, Elems};
use crate::base::real::Real;
use crate::cpu::radius_loss;
use crate::model::params::Params;
use crate::model::state::{BondForce, ElemFlags, Kin, Model, State, StepContacts};

/// What does not change during a run, in the fast layout.
#[derive(Debug, Clone)]
pub struct FastModel<T> {
    /// The twin's model (adjacency, per-element strengths).
    pub model: Model<T>,
    pub layout: Layout,
    /// Per fast bond: initial vector, initial length and initial overlap.
    pub r0x: Vec<T>,
    pub r0y: Vec<T>,
    pub l0: Vec<T>,
    pub ov0: Vec<T>,
    /// Per fast bond: its ends `[i, j]`.
    pub ends: Vec<[u32; 2]>,
    /// Per element: initial gap to each wall (left, right, bottom, top).
    pub gap: [Vec<T>; 4],
}

impl<T: Real> FastModel<T> {
    pub fn new(model: Model<T>) -> FastModel<T> {
        let layout = Layout::new(&model);
        let by = |f: &dyn Fn(usize) -> T| -> Vec<T> {
            layout.perm.iter().map(|&b| f(b as usize)).collect()
        };
        let r0x = by(&|b| model.bond_r0[b][0]);
        let r0y = by(&|b| model.bond_r0[b][1]);
        let l0 = by(&|b| model.bond_geo[b][0]);
        let ov0 = by(&|b| model.bond_geo[b][1]);
        let ends = layout
            .perm
            .iter()
            .map(|&b| model.bond_ends[b as usize])
            .collect();
        let gap = std::array::from_fn(|w| model.elem_gap.iter().map(|g| g[w]).collect());
        FastModel {
            model,
            layout,
            r0x,
            r0y,
            l0,
            ov0,
            ends,
            gap,
        }
    }

    pub fn params(&self) -> &Params<T> {
        &self.model.params
    }

    pub fn elements(&self) -> usize {
        self.model.elements()
    }

    pub fn bonds(&self) -> usize {
        self.model.bonds()
    }

    /// The twin's state as structure of arrays.
    pub fn from_state(&self, st: &State<T>) -> (Elems<T>, Bonds<T>) {
        let shrink = self.params().shrink;
        let mut e = Elems::zeroed(st.kin.len());
        for (i, ((k, a), f)) in st.kin.iter().zip(&st.contacts).zip(&st.flags).enumerate() {
            [e.ux[i], e.uy[i]] = k.u;
            [e.cx[i], e.cy[i]] = k.u_comp;
            [e.vx[i], e.vy[i]] = k.v;
            [e.ax[i], e.ay[i]] = k.a;
            [e.w0[i], e.w1[i], e.w2[i], e.w3[i]] = a.wall;
            (e.ev_fn[i], e.ev_fs[i], e.runner_r[i]) = (a.ev_fn, a.ev_fs, a.runner_r);
            e.compactions[i] = f.compactions;
            e.armed[i] = f.armed;
            e.event[i] = f.event;
            e.runner[i] = f.runner;
            e.dr[i] = radius_loss(f.compactions, shrink);
        }
        let mut b = Bonds::zeroed(st.bond.len());
        for (k, &tb) in self.layout.perm.iter().enumerate() {
            let f = st.bond[tb as usize];
            b.fn_[k] = f.fn_;
            b.fs[k] = f.fs;
            [b.nx[k], b.ny[k]] = f.n;
            b.xn[k] = f.xn;
            b.ut[k] = f.ut;
            b.slip[k] = f.slip;
            b.status[k] = st.bond_status[tb as usize];
            (b.fx[k], b.fy[k]) = super::soa::force_on_second(f.fn_, f.fs, f.n[0], f.n[1]);
        }
        (e, b)
    }

    /// The structure of arrays as the twin's state.
    pub fn to_state(&self, e: &Elems<T>, b: &Bonds<T>) -> State<T> {
        let n = e.len();
        let kin = (0..n)
            .map(|i| Kin {
                u: [e.ux[i], e.uy[i]],
                u_comp: [e.cx[i], e.cy[i]],
                v: [e.vx[i], e.vy[i]],
                a: [e.ax[i], e.ay[i]],
            })
            .collect();
        let contacts = (0..n)
            .map(|i| StepContacts {
                wall: [e.w0[i], e.w1[i], e.w2[i], e.w3[i]],
                ev_fn: e.ev_fn[i],
                ev_fs: e.ev_fs[i],
                runner_r: e.runner_r[i],
                _pad: T::ZERO,
            })
            .collect();
        let flags = (0..n)
            .map(|i| ElemFlags {
                compactions: e.compactions[i],
                armed: e.armed[i],
                event: e.event[i],
                runner: e.runner[i],
            })
            .collect();
        let mut bond = vec![BondForce::default(); b.len()];
        let mut bond_status = vec![0u32; b.len()];
        for (k, &tb) in self.layout.perm.iter().enumerate() {
            bond[tb as usize] = BondForce {
                fn_: b.fn_[k],
                fs: b.fs[k],
                n: [b.nx[k], b.ny[k]],
                xn: b.xn[k],
                ut: b.ut[k],
                slip: b.slip[k],
                fs_elastic: T::ZERO,
            };
            bond_status[tb as usize] = b.status[k];
        }
        State {
            kin,
            contacts,
            flags,
            bond,
            bond_status,
        }
    }
}
