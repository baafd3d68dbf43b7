// The two phases of a time step (src/step.rs): one invocation per bond, then one per element.
// Two paths run them: one dispatch per phase (`bond_phase`, `element_phase`), or one dispatch
// for all the time steps of a compressive step in a single workgroup (`fused_steps`).

fn bond_item(b: u32, c: StepCtx) {
    bond_forces(b);
    let broke = break_check(b);
    front_end(b);
    if broke {
        let s = bond_status[b] & STATE_MASK;
        let f = bond[b];
        push_event(Event(c.step, select(EVENT_BREAK_SHEAR, EVENT_BREAK_TENSION, s == BROKEN_TENSION), b, 0u, f.fn_, abs(f.fs), 0u, 0u, 0.0, 0u));
    }
}

fn element_item(i: u32, c: StepCtx) {
    wall_contacts(i, c);
    let compacts = yield_check(i, c);
    integrate(i, c);
    shrink(i);
    if compacts {
        let a = contacts[i];
        push_event(Event(c.step, EVENT_COMPACTION, i, flags[i].compactions, a.ev_fn, a.ev_fs, flags[i].event, flags[i].runner, a.runner_r, 0u));
    }
}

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
}
