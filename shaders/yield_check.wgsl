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

// The left side of an element's cap on a contact: Fn² + (|Fs|·(1/k))², or Fn² alone where the
// scene compiles the shear term out. The one place the WGSL writes the cap's formula (the
// twin's is `cpu::yield_check::cap_q`).
fn cap_q(fn_: f32, fs: f32, inv_k: f32) -> f32 {
    var sh = 0.0;
    if CAP_SHEAR {
        sh = fs * inv_k;
    }
    return fn_ * fn_ + sh * sh;
}

fn more_loaded(i: u32, entry: u32, q_i: f32, ff2_i: f32) -> bool {
    let b = entry >> 1u;
    let s = bond_static[b];
    let j = select(s.i, s.j, (entry & 1u) == 0u);
    let f = bond[b];
    let ff_j = elem_static[j].ff;
    let q_j = cap_q(f.fn_, f.fs, element_inv_k(j));
    let lhs = q_i * (ff_j * ff_j);
    let rhs = q_j * ff2_i;
    if abs(lhs - rhs) > TIE * max(lhs, rhs) {
        return lhs > rhs;
    }
    let load_i = compressive_load(i);
    let load_j = compressive_load(j);
    if abs(load_i - load_j) > TIE * max(load_i, load_j) {
        return load_i > load_j;
    }
    return true;
}

// Relative difference below which two ends count as tied (see TIE in src/cpu/yield_check.rs).
const TIE: f32 = 1e-5;

fn may_shrink(i: u32, entry: u32, q_i: f32, ff2_i: f32) -> bool {
    if SHRINK_FRONT_END {
        let st = bond_status[entry >> 1u];
        let mine = FRONT_I << (entry & 1u);
        let both = FRONT_I | FRONT_J;
        if (st & mine) == 0u {
            return false;
        }
        if (st & both) != both {
            return true;
        }
        return more_loaded(i, entry, q_i, ff2_i);
    }
    return !SHRINK_ONE_END || more_loaded(i, entry, q_i, ff2_i);
}

struct Top2 {
    q: vec2<f32>,
    code: vec2<u32>,
}

fn rank(t: Top2, q: f32, code: u32) -> Top2 {
    var r = t;
    if q > t.q.x {
        r.q = vec2<f32>(q, t.q.x);
        r.code = vec2<u32>(code, t.code.x);
    } else if q > t.q.y {
        r.q.y = q;
        r.code.y = code;
    }
    return r;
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
    var top = Top2(vec2<f32>(0.0, 0.0), vec2<u32>(0u, 0u));
    var at_cap = false;
    for (var k = e.adj_start; k < e.adj_end; k++) {
        let entry = adj[k];
        let b = entry >> 1u;
        let f = bond[b];
        let intact = (bond_status[b] & STATE_MASK) == INTACT;
        if f.fn_ > 0.0 && (!INTACT_TRIGGER || intact) {
            let q = cap_q(f.fn_, f.fs, inv_k);
            top = rank(top, q, 1u + b);
            if q >= ff2 {
                at_cap = true;
                if q > best_q && may_shrink(i, entry, q, ff2) {
                    best_q = q;
                    best = 1u + b;
                    best_fn = f.fn_;
                    best_fs = abs(f.fs);
                }
            }
        }
    }
    if CAP_ON_WALLS {
        let wall = contacts[i].wall;
        for (var w = 0u; w < 4u; w++) {
            let fw = wall[w];
            let q = fw * fw;
            if fw > 0.0 {
                top = rank(top, q, WALL_EVENT | w);
            }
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
        contacts[i].ev_fn = best_fn;
        contacts[i].ev_fs = best_fs;
        let r = select(0u, 1u, top.code.x == best);
        fl.runner = top.code[r];
        contacts[i].runner_r = top.q[r] / ff2;
        if REPEAT_AFTER_RELIEF {
            fl.armed = 0u;
        }
        compacts = true;
    }
    flags[i] = fl;
    return compacts;
}
