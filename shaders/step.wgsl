// The entry points of one scene (scene.wgsl). Two paths run a time step's two phases: one
// dispatch per phase (`bond_phase`, `element_phase`), or one dispatch for all the time steps of
// a compressive step in a single workgroup (`fused_steps`); `measure` then reduces its row.

@compute @workgroup_size(WORKGROUP)
fn bond_phase(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x < params.n_bonds {
        bond_item(gid.x, ctx);
    }
}

@compute @workgroup_size(WORKGROUP)
fn element_phase(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x < params.n_elements {
        element_item(gid.x, ctx);
    }
}

// One workgroup runs every time step of the compressive step whose first slot `ctx` is: the
// slots that follow with the same row. Each invocation takes a fixed stride of bonds, then of
// elements; barriers stand where the two dispatches of the other path end.
@compute @workgroup_size(FUSED_WORKGROUP)
fn fused_steps(@builtin(local_invocation_index) t: u32) {
    let slots = arrayLength(&step_slots);
    for (var s = ctx.slot; s < slots; s++) {
        let c = step_slots[s].c;
        if c.row != ctx.row {
            break;
        }
        for (var b = t; b < params.n_bonds; b += FUSED_WORKGROUP) {
            bond_item(b, c);
        }
        storageBarrier();
        workgroupBarrier();
        for (var i = t; i < params.n_elements; i += FUSED_WORKGROUP) {
            element_item(i, c);
        }
        storageBarrier();
        workgroupBarrier();
    }
    if t == 0u {
        atomicAdd(&event_meta.fused_rows, 1u);
    }
}

@compute @workgroup_size(MEASURE_THREADS)
fn measure(@builtin(local_invocation_index) t: u32) {
    measure_into(t, 0u, params.n_elements, ctx.row);
}
