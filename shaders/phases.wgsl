// The two phases of a time step, in the order of the pass table (src/engine/passes.rs): what one invocation does for a bond, then for
// an element. Bond and element indices are those of the bound buffers: a scene's own, or in an
// ensemble the packed ones (every member's statics carry offset indices, see src/gpu/ensemble).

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
