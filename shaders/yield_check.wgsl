// Twin of src/cpu/yield_check.rs: has one of the element's compressive contacts reached its own cap?

fn element_inv_k(i: u32) -> f32 {
    if PER_ELEMENT_K {
        return elem_static[i].inv_k;
    }
    return params.inv_k;
}

fn compressive_load(i: u32) -> f32 {
    let e = elem_static[i];
    var load = 0.0;
    for (var k = e.adj_start; k < e.adj_end; k++) {
        load += max(bond[adj[k] >> 1u].fn_, 0.0);
    }
    return load;
}

fn more_loaded(i: u32, entry: u32, q_i: f32, ff2_i: f32) -> bool {
    let b = entry >> 1u;
    let s = bond_static[b];
    let j = select(s.i, s.j, (entry & 1u) == 0u);
    let f = bond[b];
    let ff_j = elem_static[j].ff;
    var sh = 0.0;
    if CAP_SHEAR {
        sh = f.fs * element_inv_k(j);
    }
    let q_j = f.fn_ * f.fn_ + sh * sh;
    let lhs = q_i * (ff_j * ff_j);
    let rhs = q_j * ff2_i;
    if lhs != rhs {
        return lhs > rhs;
    }
    return compressive_load(i) >= compressive_load(j);
}

fn yield_check(i: u32, c: StepCtx) -> bool {
    if !CAP {
        return false;
    }
    var fl = flags[i];
    fl.event = 0u;
    let e = elem_static[i];
    let ff2 = e.ff * e.ff;
    let inv_k = element_inv_k(i);
    var best_q = 0.0;
    var best = 0u;
    var best_fn = 0.0;
    var best_fs = 0.0;
    var at_cap = false;
    for (var k = e.adj_start; k < e.adj_end; k++) {
        let entry = adj[k];
        let b = entry >> 1u;
        let f = bond[b];
        if f.fn_ > 0.0 {
            var sh = 0.0;
            if CAP_SHEAR {
                sh = f.fs * inv_k;
            }
            let q = f.fn_ * f.fn_ + sh * sh;
            if q >= ff2 {
                at_cap = true;
                if q > best_q && (!SHRINK_ONE_END || more_loaded(i, entry, q, ff2)) {
                    best_q = q;
                    best = 1u + b;
                    best_fn = f.fn_;
                    best_fs = abs(f.fs);
                }
            }
        }
    }
    if CAP_ON_WALLS {
        let wall = aux[i].wall;
        for (var w = 0u; w < 4u; w++) {
            let fw = wall[w];
            let q = fw * fw;
            if q >= ff2 {
                at_cap = true;
                if q > best_q {
                    best_q = q;
                    best = WALL_EVENT | w;
                    best_fn = fw;
                    best_fs = 0.0;
                }
            }
        }
    }
    if REPEAT_AFTER_RELIEF && !at_cap {
        fl.armed = 1u;
    }
    let allowed = c.check_cap != 0u && fl.compactions < params.max_compactions
        && (!REPEAT_AFTER_RELIEF || fl.armed == 1u);
    var compacts = false;
    if allowed && best != 0u {
        fl.event = best;
        aux[i].ev_fn = best_fn;
        aux[i].ev_fs = best_fs;
        if REPEAT_AFTER_RELIEF {
            fl.armed = 0u;
        }
        compacts = true;
    }
    flags[i] = fl;
    return compacts;
}
