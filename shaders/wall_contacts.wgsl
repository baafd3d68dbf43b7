// Twin of src/cpu/wall_contacts.rs: compression-only normal force of the four smooth walls.

fn wall_contacts(i: u32, c: StepCtx) {
    if !WALL_SPRINGS {
        return;
    }
    let gap = elem_static[i].gap;
    let dr = radius_loss(flags[i].compactions);
    let u = kin[i].u;
    let overlap = vec4<f32>(
        c.wall_disp.x - gap.x - dr - u.x,
        c.wall_disp.y - gap.y - dr + u.x,
        c.wall_disp.z - gap.z - dr - u.y,
        c.wall_disp.w - gap.w - dr + u.y,
    );
    contacts[i].wall = params.kw * max(overlap, vec4<f32>(0.0));
}
