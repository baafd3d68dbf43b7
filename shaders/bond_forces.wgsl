// Twin of src/cpu/bond_forces.rs: normal and shear force of one bond from the current displacements.
// See the CPU twin for the stretch formula and the total shear displacement.

fn bond_forces(b: u32) {
    let s = bond_static[b];
    let du = kin[s.j].u - kin[s.i].u;
    let d = s.r0 + du;
    let len = sqrt(dot(d, d));
    let stretch = (2.0 * dot(s.r0, du) + dot(du, du)) / (len + s.l0);
    let shrunk = radius_loss(flags[s.i].compactions) + radius_loss(flags[s.j].compactions);
    let xn = s.overlap0 - shrunk - stretch;
    let n = vec2<f32>(d.x / len, d.y / len);
    let t = vec2<f32>(-n.y, n.x);
    let ut = dot(du, t);
    let intact = (bond_status[b] & STATE_MASK) == INTACT;
    var f = bond[b];
    if intact {
        f.fn_ = params.kn * xn;
    } else {
        f.fn_ = params.kn * max(xn, 0.0);
    }
    if SHEAR {
        f.fs = params.ks * (ut - f.slip);
    } else {
        f.fs = 0.0;
    }
    f.n = n;
    f.xn = xn;
    f.ut = ut;
    bond[b] = f;
}
