//! Pod structs and constants that exist only on the GPU side; each struct has a WGSL twin in
//! `shaders/common.wgsl`: [`GpuParams`] is WGSL `Params`, [`GpuStepCtx`] is `StepCtx`,
//! [`GpuEvent`] is `Event`, the others share their WGSL name.
//!
//! `tests/shaders.rs` checks every size and member offset against naga's layout, and every
//! constant here against the WGSL `const` of the same name.

use bytemuck::{Pod, Zeroable};

/// Uniform parameters (WGSL `Params`), the f32 record of [`crate::model::params::Params`] with the buffer sizes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuParams {
    /// Normal stiffness Kn (N/m).
    pub kn: f32,
    /// Shear stiffness Ks (N/m).
    pub ks: f32,
    /// Tensile breaking force Fb (N).
    pub fb: f32,
    /// Initial shear resistance Fs0 (N).
    pub fs0: f32,
    /// Interelement friction μp.
    pub mu_p: f32,
    /// Wall stiffness Kw (N/m).
    pub kw: f32,
    /// Viscous damping η (N·s/m).
    pub eta: f32,
    /// Element mass (kg).
    pub mass: f32,
    /// Time step (s).
    pub dt: f32,
    /// Radius lost per compaction ε·R0 (m).
    pub shrink: f32,
    /// Gravitational acceleration (m/s², −y).
    pub gravity: f32,
    /// Uniform 1/k (0 for k = ∞).
    pub inv_k: f32,
    /// Most compactions per element.
    pub max_compactions: u32,
    /// Number of elements.
    pub n_elements: u32,
    /// Number of bonds.
    pub n_bonds: u32,
    /// Capacity of the event buffer.
    pub event_capacity: u32,
}

/// Static data of one bond (WGSL `BondStatic`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct BondStatic {
    /// First element.
    pub i: u32,
    /// Second element.
    pub j: u32,
    /// Initial bond vector x_j − x_i (m).
    pub r0: [f32; 2],
    /// Initial length (m).
    pub l0: f32,
    /// Initial overlap R0i + R0j − L0 (m).
    pub overlap0: f32,
}

/// Static data of one element (WGSL `ElemStatic`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct ElemStatic {
    /// Initial gap to each wall (left, right, bottom, top) (m).
    pub gap: [f32; 4],
    /// Failure force Ff (N).
    pub ff: f32,
    /// 1/k (0 for k = ∞).
    pub inv_k: f32,
    /// First entry of the element's bond list in `adj`.
    pub adj_start: u32,
    /// One past its last entry.
    pub adj_end: u32,
    /// Walls that drive the element (boundary-layer reading), one bit each.
    pub fixed: u32,
    /// Padding to the WGSL struct's 16-byte alignment.
    pub pad0: u32,
    /// Padding.
    pub pad1: u32,
    /// Padding.
    pub pad2: u32,
}

/// Context of one time step, at a 256-byte stride in a dynamic uniform buffer (WGSL `StepCtx`):
/// [`crate::model::state::StepCtx`] with the step number and where it lives in the buffers.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuStepCtx {
    /// Inward displacement of each wall in this step (m).
    pub wall_disp: [f32; 4],
    /// The same in the next step (m).
    pub wall_disp_next: [f32; 4],
    /// 1 when the cap is checked in this step.
    pub check_cap: u32,
    /// Global time-step number (from 1), written into events.
    pub step: u32,
    /// Row of the `measures` buffer this compressive step writes (slots of one compressive step share it).
    pub row: u32,
    /// This entry's own slot index (where a fused dispatch starts reading `step_slots`).
    pub slot: u32,
}

/// One event in the append buffer (WGSL `Event`); [`super::readback`] decodes it into a
/// [`crate::model::records::Event`].
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct GpuEvent {
    /// Time step (from 1).
    pub step: u32,
    /// [`EVENT_COMPACTION`], [`EVENT_BREAK_TENSION`] or [`EVENT_BREAK_SHEAR`].
    pub kind: u32,
    /// Element or bond.
    pub index: u32,
    /// Compaction number (0 for breaks).
    pub number: u32,
    /// Fn of the contact (N).
    pub fn_: f32,
    /// |Fs| of the contact (N).
    pub fs: f32,
    /// For a compaction, the element's `event` code: the triggering contact, `1 + bond` or
    /// `WALL_EVENT | wall` (0 for breaks).
    pub code: u32,
    /// The runner-up contact, coded the same way (0: none).
    pub runner: u32,
    /// Its cap ratio r.
    pub runner_r: f32,
    /// Padding.
    pub pad: u32,
}

/// One scene of an ensemble (WGSL `Member`): its parameters, where its elements, bonds, time
/// steps and measure rows sit in the packed buffers, and how many compressive steps it runs in
/// the batch at hand.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuMember {
    /// The member's parameters (`n_elements`, `n_bonds` its own; `event_capacity` the pack's).
    pub params: GpuParams,
    /// Its first packed element.
    pub e0: u32,
    /// Its first packed bond.
    pub b0: u32,
    /// Its first time step in the batch's step contexts.
    pub slot0: u32,
    /// Time steps per compressive step.
    pub substeps: u32,
    /// Compressive steps it runs in this batch (0: none).
    pub rows: u32,
    /// Its first row of the `measures` buffer.
    pub row0: u32,
    /// Padding.
    pub pad0: u32,
    /// Padding.
    pub pad1: u32,
}

/// Reductions of one compressive step (WGSL `Measure`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct Measure {
    /// Sum of wall forces on each wall (N).
    pub wall: [f32; 4],
    /// Kinetic energy (J).
    pub kinetic: f32,
    /// Largest |u| (m).
    pub max_u: f32,
    /// Largest |v| (m/s).
    pub max_v: f32,
    /// 1 if any displacement or velocity is not finite.
    pub bad: u32,
}

/// [`GpuEvent::kind`] of a compaction (WGSL `EVENT_COMPACTION`).
pub const EVENT_COMPACTION: u32 = 0;
/// [`GpuEvent::kind`] of a tension break (WGSL `EVENT_BREAK_TENSION`).
pub const EVENT_BREAK_TENSION: u32 = 1;
/// [`GpuEvent::kind`] of a shear break (WGSL `EVENT_BREAK_SHEAR`).
pub const EVENT_BREAK_SHEAR: u32 = 2;

/// Byte stride of [`GpuStepCtx`] entries (the minimum uniform dynamic-offset alignment); WGSL `StepSlot` is one.
pub const CTX_STRIDE: u64 = 256;

/// How the time steps of a compressive step are dispatched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GpuPath {
    /// Two dispatches per time step (`bond_phase`, `element_phase`), many workgroups.
    Dispatches,
    /// One dispatch per compressive step, one workgroup looping over its time steps (`fused_steps`).
    Fused,
}
