// Twin of src/cpu/integrate.rs: gathers an element's forces in bond order and advances it by velocity Verlet.

fn integrate(i: u32, c: StepCtx) {
    let e = elem_static[i];
    var f = vec2<f32>(0.0);
    for (var k = e.adj_start; k < e.adj_end; k++) {
        let entry = adj[k];
        let bf = bond[entry >> 1u];
        let fx = bf.fn_ * bf.n.x + bf.fs * bf.n.y;
        let fy = bf.fn_ * bf.n.y - bf.fs * bf.n.x;
        if (entry & 1u) == 1u {
            f.x += fx;
            f.y += fy;
        } else {
            f.x -= fx;
            f.y -= fy;
        }
    }
    var fixed = 0u;
    if !WALL_SPRINGS {
        fixed = e.fixed;
    }
    if fixed != 0u {
        let r = vec4<f32>(-f.x, f.x, -f.y, f.y);
        var wall = vec4<f32>(0.0);
        for (var w = 0u; w < 4u; w++) {
            if (fixed & (1u << w)) != 0u {
                wall[w] = r[w];
            }
        }
        contacts[i].wall = wall;
    }
    if WALL_SPRINGS {
        let wall = contacts[i].wall;
        f.x += wall.x - wall.y;
        f.y += wall.z - wall.w;
    }
    var k = kin[i];
    f.x -= params.eta * k.v.x;
    f.y -= params.eta * k.v.y;
    if GRAVITY {
        f.y -= params.mass * params.gravity;
    }
    let half_dt = 0.5 * params.dt;
    for (var c = 0u; c < 2u; c++) {
        let a_new = f[c] / params.mass;
        k.v[c] += half_dt * (k.a[c] + a_new);
        k.a[c] = a_new;
        let inc = k.v[c] * params.dt + half_dt * params.dt * a_new;
        // Kahan summation of u. Mesa's NIR (lavapipe) folds (u + y) − u to y, as its inexact
        // float rules allow, so there the compensation is always 0 (tests/kernels.rs
        // integrate_wgsl_equals_twin measures it); keeping it changes the GPU's runs and is
        // left for its own change (docs/architecture.md).
        let y = inc - k.u_comp[c];
        let sum = k.u[c] + y;
        k.u_comp[c] = (sum - k.u[c]) - y;
        k.u[c] = sum;
    }
    if fixed != 0u {
        let next = c.wall_disp_next;
        let prescribed = vec4<f32>(next.x, -next.y, next.z, -next.w);
        for (var w = 0u; w < 4u; w++) {
            if (fixed & (1u << w)) != 0u {
                let c = w / 2u;
                k.u[c] = prescribed[w];
                k.u_comp[c] = 0.0;
                k.v[c] = 0.0;
                k.a[c] = 0.0;
            }
        }
    }
    kin[i] = k;
}
