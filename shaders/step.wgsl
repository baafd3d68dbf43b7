// The two phases of a time step (src/step.rs): one invocation per bond, then one per element.

@compute @workgroup_size(WORKGROUP)
fn bond_phase(@builtin(global_invocation_id) gid: vec3<u32>) {
    let b = gid.x;
    if b >= params.n_bonds {
        return;
    }
    bond_forces(b);
    if break_check(b) {
        let s = bond_status[b] & STATE_MASK;
        let f = bond[b];
        push_event(Event(ctx.step, select(EVENT_BREAK_SHEAR, EVENT_BREAK_TENSION, s == BROKEN_TENSION), b, 0u, f.fn_, abs(f.fs), 0u, 0u));
    }
}

@compute @workgroup_size(WORKGROUP)
fn element_phase(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= params.n_elements {
        return;
    }
    wall_contacts(i);
    let compacts = yield_check(i);
    integrate(i);
    shrink(i);
    if compacts {
        let a = aux[i];
        push_event(Event(ctx.step, EVENT_COMPACTION, i, flags[i].compactions, a.ev_fn, a.ev_fs, flags[i].event, 0u));
    }
}
