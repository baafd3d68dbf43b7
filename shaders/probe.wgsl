// One kernel alone over every bond or every element, from whatever state the buffers hold: the
// WGSL side of the per-kernel differential tests (src/gpu/probe.rs, tests/kernels.rs). Composed
// after the scene's bindings and the kernels, as step.wgsl is; never part of a run.

@compute @workgroup_size(WORKGROUP)
fn probe_bond_forces(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x < params.n_bonds {
        bond_forces(gid.x);
    }
}

@compute @workgroup_size(WORKGROUP)
fn probe_break_check(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x < params.n_bonds {
        _ = break_check(gid.x);
    }
}

@compute @workgroup_size(WORKGROUP)
fn probe_front_end(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x < params.n_bonds {
        front_end(gid.x);
    }
}

@compute @workgroup_size(WORKGROUP)
fn probe_wall_contacts(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x < params.n_elements {
        wall_contacts(gid.x, ctx);
    }
}

@compute @workgroup_size(WORKGROUP)
fn probe_yield_check(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x < params.n_elements {
        _ = yield_check(gid.x, ctx);
    }
}

@compute @workgroup_size(WORKGROUP)
fn probe_integrate(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x < params.n_elements {
        integrate(gid.x, ctx);
    }
}

@compute @workgroup_size(WORKGROUP)
fn probe_shrink(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x < params.n_elements {
        shrink(gid.x);
    }
}
