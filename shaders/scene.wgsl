// The bindings of one scene's buffers (src/gpu/state.rs): its parameters as a uniform, and its
// step contexts one per 256-byte slot, viewed both as the dynamic uniform `ctx` (the dispatch
// path: one slot per dispatch) and as the array `step_slots` (the fused path walks it).

struct StepSlot {
    c: StepCtx,
    pad: array<vec4<u32>, 13>,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(12) var<storage, read> step_slots: array<StepSlot>;
@group(1) @binding(0) var<uniform> ctx: StepCtx;
