// Structs, bindings and feature switches shared by every cbdem kernel, in both compositions:
// one scene (scene.wgsl: `params` a uniform, the step contexts at a dynamic offset) and an
// ensemble of scenes packed into the same buffers (ensemble.wgsl: `params` a private copy of
// the member's own, read from the member table). Bindings 1..=11 are the same in both.
//
// Each struct is the twin of a #[repr(C)] Pod struct in src/model/state.rs or
// src/gpu/layout.rs, of the same name except Params (Rust GpuParams), StepCtx (GpuStepCtx)
// and Event (GpuEvent); tests/shaders.rs checks sizes and offsets with naga, the constants
// below against their Rust twins, and the bindings against src/gpu/kernels.rs BINDINGS.
// The override constants are the switches of src/model/switches.rs, same names.

override SHEAR: bool = true;
override BREAKAGE: bool = true;
override CAP: bool = true;
override CAP_SHEAR: bool = true;
override PER_ELEMENT_K: bool = false;
override GRAVITY: bool = false;
override WALL_SPRINGS: bool = true;
override SHRINK_ONE_END: bool = false;
override CAP_ON_WALLS: bool = false;
override TENSION_LIMIT_FS0: bool = false;
override CAP_ONCE_PER_COMPRESSIVE_STEP: bool = false;
override REPEAT_AFTER_RELIEF: bool = false;
override SHRINK_FRONT_END: bool = false;
override INTACT_TRIGGER: bool = false;
override WORKGROUP: u32 = 64u;
override FUSED_WORKGROUP: u32 = 256u;

const INTACT: u32 = 0u;
const BROKEN_TENSION: u32 = 1u;
const BROKEN_SHEAR: u32 = 2u;
const STATE_MASK: u32 = 3u;
const BROKE_NOW: u32 = 4u;
const FRONT_I: u32 = 8u;
const FRONT_J: u32 = 16u;
const WALL_EVENT: u32 = 0x80000000u;
const EVENT_COMPACTION: u32 = 0u;
const EVENT_BREAK_TENSION: u32 = 1u;
const EVENT_BREAK_SHEAR: u32 = 2u;

struct Kin {
    u: vec2<f32>,
    u_comp: vec2<f32>,
    v: vec2<f32>,
    a: vec2<f32>,
}

struct StepContacts {
    wall: vec4<f32>,
    ev_fn: f32,
    ev_fs: f32,
    runner_r: f32,
    pad: f32,
}

struct ElemFlags {
    compactions: u32,
    armed: u32,
    event: u32,
    runner: u32,
}

struct BondForce {
    fn_: f32,
    fs: f32,
    n: vec2<f32>,
    xn: f32,
    ut: f32,
    slip: f32,
    // The elastic Fs before a slide: written by the CPU reference alone (an exploratory reading).
    fs_elastic: f32,
}

struct BondStatic {
    i: u32,
    j: u32,
    r0: vec2<f32>,
    l0: f32,
    overlap0: f32,
}

struct ElemStatic {
    gap: vec4<f32>,
    ff: f32,
    inv_k: f32,
    adj_start: u32,
    adj_end: u32,
    fixed: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

struct Params {
    kn: f32,
    ks: f32,
    fb: f32,
    fs0: f32,
    mu_p: f32,
    kw: f32,
    eta: f32,
    mass: f32,
    dt: f32,
    shrink: f32,
    gravity: f32,
    inv_k: f32,
    max_compactions: u32,
    n_elements: u32,
    n_bonds: u32,
    event_capacity: u32,
}

struct StepCtx {
    wall_disp: vec4<f32>,
    wall_disp_next: vec4<f32>,
    check_cap: u32,
    step: u32,
    row: u32,
    slot: u32,
}

struct Event {
    step: u32,
    kind: u32,
    index: u32,
    number: u32,
    fn_: f32,
    fs: f32,
    code: u32,
    runner: u32,
    runner_r: f32,
    pad: u32,
}

struct EventMeta {
    count: atomic<u32>,
    overflow: atomic<u32>,
    // Compressive steps `fused_steps` completed in the batch: lavapipe ends every loop of an
    // invocation after 65,535 iterations in all, without a word, so the host checks this.
    fused_rows: atomic<u32>,
}

struct Measure {
    wall: vec4<f32>,
    kinetic: f32,
    max_u: f32,
    max_v: f32,
    bad: u32,
}

@group(0) @binding(1) var<storage, read_write> kin: array<Kin>;
@group(0) @binding(2) var<storage, read_write> contacts: array<StepContacts>;
@group(0) @binding(3) var<storage, read_write> flags: array<ElemFlags>;
@group(0) @binding(4) var<storage, read_write> bond: array<BondForce>;
@group(0) @binding(5) var<storage, read_write> bond_status: array<u32>;
@group(0) @binding(6) var<storage, read> bond_static: array<BondStatic>;
@group(0) @binding(7) var<storage, read> elem_static: array<ElemStatic>;
@group(0) @binding(8) var<storage, read> adj: array<u32>;
@group(0) @binding(9) var<storage, read_write> events: array<Event>;
@group(0) @binding(10) var<storage, read_write> event_meta: EventMeta;
@group(0) @binding(11) var<storage, read_write> measures: array<Measure>;

fn radius_loss(compactions: u32) -> f32 {
    return f32(compactions) * params.shrink;
}

// Appends an event; past the capacity it only raises the overflow flag, which the host turns into an error.
fn push_event(e: Event) {
    let k = atomicAdd(&event_meta.count, 1u);
    if k < params.event_capacity {
        events[k] = e;
    } else {
        atomicStore(&event_meta.overflow, 1u);
    }
}
