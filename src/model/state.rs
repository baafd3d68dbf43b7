//! The state as arrays of Pod structs, the CPU reference twin's and the GPU buffers' layout (the
//! fast path converts it to structure of arrays, `fast::state`); every Pod struct here has a
//! WGSL twin in `shaders/common.wgsl`.
//!
//! Positions are never stored absolutely (docs/model.md §8): an element's state is its
//! displacement `u` from its initial lattice site, and a bond's geometry is its
//! initial vector `r0` plus `u_j − u_i`. All stored quantities are then small
//! numbers that float32 resolves.

use bytemuck::{Pod, Zeroable};

use crate::base::real::Real;
use crate::model::lattice::Lattice;
use crate::model::params::{Derived, Params};
use crate::scene::Scene;

/// Kinematics of one element.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Kin<T> {
    /// Displacement from the initial lattice site (m).
    pub u: [T; 2],
    /// Kahan compensation of `u`: the low-order part lost by the last additions.
    pub u_comp: [T; 2],
    /// Velocity (m/s).
    pub v: [T; 2],
    /// Acceleration of the last time step (m/s²).
    pub a: [T; 2],
}

/// Per-element contact results of a time step that measurements and the tip record read: the
/// wall forces, and the forces of the contact that triggered this step's compaction.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepContacts<T> {
    /// Normal force between the element and each wall (left, right, bottom, top), ≥ 0 (N).
    pub wall: [T; 4],
    /// Fn of the contact that triggered this step's compaction (N).
    pub ev_fn: T,
    /// |Fs| of that contact (N).
    pub ev_fs: T,
    /// Cap ratio r = (Fn² + (|Fs|/k)²)/Ff² of the runner-up contact of this step's compaction:
    /// the element's compressive contact with the largest r after the trigger (0: none). The
    /// tip record (`cbdem tip`) reads it; no kernel does.
    pub runner_r: T,
    /// Padding to 8 scalars.
    pub _pad: T,
}

/// Per-element integer state.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct ElemFlags {
    /// Compactions so far (radius = R0 − compactions·ε·R0).
    pub compactions: u32,
    /// 1 while the element may compact (reading `repeat_compaction = after_relief`).
    pub armed: u32,
    /// This step's compaction: 0 none, `1 + bond` through a bond, `WALL_EVENT | wall` through a wall.
    pub event: u32,
    /// The runner-up contact of this step's compaction, coded as `event` (0: none).
    pub runner: u32,
}

/// Marks a compaction caused by a wall contact in [`ElemFlags::event`].
pub const WALL_EVENT: u32 = 0x8000_0000;

/// Force state of one bond (contact) after this step's bond kernels.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BondForce<T> {
    /// Normal force, compression positive (N).
    pub fn_: T,
    /// Signed shear force along the tangent `t = (−n_y, n_x)` (N).
    pub fs: T,
    /// Unit normal from the first element to the second.
    pub n: [T; 2],
    /// Overlap Ri + Rj − |xj − xi|, compression positive (m).
    pub xn: T,
    /// Tangential component of the relative displacement u_j − u_i (m).
    pub ut: T,
    /// Slip offset: the shear displacement is `ut − slip` (changes only while the contact slides) (m).
    pub slip: T,
    /// The elastic Fs of this time step before a shear break or slide scales it back (N); written
    /// only under the reading `cap_shear_force = "before_slide"` (CPU reference only), else 0.
    /// It also pads the struct to 8 scalars.
    pub fs_elastic: T,
}

// SAFETY: each struct is repr(C) and made only of `T` (f32 or f64), so it has
// no padding and every bit pattern is valid.
unsafe impl<T: Real> Zeroable for Kin<T> {}
unsafe impl<T: Real> Pod for Kin<T> {}
unsafe impl<T: Real> Zeroable for StepContacts<T> {}
unsafe impl<T: Real> Pod for StepContacts<T> {}
unsafe impl<T: Real> Zeroable for BondForce<T> {}
unsafe impl<T: Real> Pod for BondForce<T> {}

/// Bond status values (low two bits) and the "broke this step" bit.
pub mod status {
    pub const INTACT: u32 = 0;
    pub const BROKEN_TENSION: u32 = 1;
    pub const BROKEN_SHEAR: u32 = 2;
    pub const STATE_MASK: u32 = 3;
    pub const BROKE_NOW: u32 = 4;
    /// Reading `shrink = front_end`: the first end of the bond (i) is its front end this step.
    pub const FRONT_I: u32 = 8;
    /// The same for the second end (j); both bits: a tie.
    pub const FRONT_J: u32 = 16;
}

/// Per-time-step inputs from the host.
#[derive(Clone, Copy, Debug)]
pub struct StepCtx<T> {
    /// Inward displacement of each wall (left, right, bottom, top) in this time step (m).
    pub wall_disp: [T; 4],
    /// The same for the next time step (a boundary layer is placed there at the end of this one).
    pub wall_disp_next: [T; 4],
    /// Whether the cap is checked in this time step.
    pub check_cap: bool,
}

/// What does not change during a run: topology, initial geometry, per-element strengths.
#[derive(Clone, Debug)]
pub struct Model<T> {
    pub params: Params<T>,
    /// `[i, j]` of each bond, i < j.
    pub bond_ends: Vec<[u32; 2]>,
    /// Initial bond vector x_j − x_i (m).
    pub bond_r0: Vec<[T; 2]>,
    /// Initial length |r0| and initial overlap R0i + R0j − |r0| of each bond (m).
    pub bond_geo: Vec<[T; 2]>,
    /// Compressed bond lists of the elements (see [`Lattice::adjacency`]).
    pub adj_start: Vec<u32>,
    pub adj: Vec<u32>,
    /// Failure force Ff of each element (N).
    pub elem_ff: Vec<T>,
    /// 1/k of each element (0 for k = ∞); read only with `per_element_k`.
    pub elem_inv_k: Vec<T>,
    /// Initial gap to each wall (left, right, bottom, top), exactly 0 where touching (m).
    pub elem_gap: Vec<[T; 4]>,
    /// Bit w set: the element is driven by wall w (boundary-layer reading only).
    pub elem_fixed: Vec<u32>,
    /// Per element and wall, its geometry against the wall's two nearest wall elements
    /// (reading `wall_stiffness = "wall_elements"` only, else empty; see
    /// [`crate::model::lattice::wall_elements::geometry`]).
    pub wall_elems: Vec<[[T; 5]; 4]>,
    /// The element diameter d (m), for the wall elements' contacts.
    pub wall_elem_d: T,
}

/// The state that evolves.
#[derive(Clone, Debug, PartialEq)]
pub struct State<T> {
    pub kin: Vec<Kin<T>>,
    pub contacts: Vec<StepContacts<T>>,
    pub flags: Vec<ElemFlags>,
    pub bond: Vec<BondForce<T>>,
    pub bond_status: Vec<u32>,
}

fn inv(k: f64) -> f64 {
    if k.is_finite() {
        1.0 / k
    } else {
        0.0
    }
}

impl<T: Real> Model<T> {
    /// Builds the model in precision `T`; geometry is computed in float64 first.
    pub fn new(scene: &Scene, lattice: &Lattice, derived: &Derived, seeds: &[bool]) -> Model<T> {
        let (adj_start, adj) = lattice.adjacency();
        let r = derived.radius;
        let bond_r0: Vec<[f64; 2]> = lattice
            .bonds
            .iter()
            .map(|&[i, j]| {
                let (a, b) = (lattice.pos[i as usize], lattice.pos[j as usize]);
                [b[0] - a[0], b[1] - a[1]]
            })
            .collect();
        let bond_geo = bond_r0
            .iter()
            .map(|v| {
                let l0 = (v[0] * v[0] + v[1] * v[1]).sqrt();
                [T::of(l0), T::of(2.0 * r - l0)]
            })
            .collect();
        let k = scene.cap.resolved_k();
        let elem_inv_k = (0..lattice.len())
            .map(|i| T::of(inv(k.of_strip(lattice.strip(i, k.values().len())))))
            .collect();
        let elem_ff = seeds
            .iter()
            .map(|&s| {
                T::of(if s {
                    derived.ff * scene.seeds.factor
                } else {
                    derived.ff
                })
            })
            .collect();
        // A missing wall is one no element can reach.
        let gaps: Vec<[f64; 4]> = lattice
            .wall_gaps()
            .into_iter()
            .map(|g| std::array::from_fn(|w| if scene.wall_exists(w) { g[w] } else { 1.0 }))
            .collect();
        let boundary = derived.kw == 0.0;
        let elem_fixed = gaps
            .iter()
            .map(|g| {
                if boundary {
                    (0..4).filter(|&w| g[w] == 0.0).fold(0, |m, w| m | (1 << w))
                } else {
                    0
                }
            })
            .collect();
        let wall_elems = if scene.readings.wall_stiffness
            == crate::scene::readings::WallStiffness::WallElements
        {
            crate::model::lattice::wall_elements::geometry(
                &lattice.pos,
                &lattice.wall_gaps(),
                [lattice.width, lattice.height],
                lattice.d,
                std::array::from_fn(|w| scene.wall_exists(w)),
            )
            .into_iter()
            .map(|e| e.map(|g| g.map(T::of)))
            .collect()
        } else {
            Vec::new()
        };
        Model {
            wall_elems,
            wall_elem_d: T::of(lattice.d),
            params: Params::resolve(scene, derived).map(T::of),
            bond_ends: lattice.bonds.clone(),
            bond_r0: bond_r0.iter().map(|v| [T::of(v[0]), T::of(v[1])]).collect(),
            bond_geo,
            adj_start,
            adj,
            elem_ff,
            elem_inv_k,
            elem_gap: gaps.iter().map(|g| g.map(T::of)).collect(),
            elem_fixed,
        }
    }

    pub fn elements(&self) -> usize {
        self.elem_ff.len()
    }

    pub fn bonds(&self) -> usize {
        self.bond_ends.len()
    }
}

impl<T: Real> State<T> {
    /// The unloaded lattice at rest: every bond intact, every element armed.
    pub fn new(model: &Model<T>) -> State<T> {
        let n = model.elements();
        State {
            kin: vec![Kin::default(); n],
            contacts: vec![StepContacts::default(); n],
            flags: vec![
                ElemFlags {
                    armed: 1,
                    ..Default::default()
                };
                n
            ],
            bond: vec![BondForce::default(); model.bonds()],
            bond_status: vec![status::INTACT; model.bonds()],
        }
    }
}
