// Twin of src/cpu/break_check.rs: tension and shear breakage of an intact bond, sliding of a broken one.

fn break_check(b: u32) -> bool {
    var f = bond[b];
    var state = bond_status[b] & STATE_MASK;
    var broke = false;
    if BREAKAGE && state == INTACT {
        if -f.fn_ > params.fb {
            state = BROKEN_TENSION;
            broke = true;
        } else if SHEAR {
            var limit = params.fs0 + params.mu_p * f.fn_;
            if TENSION_LIMIT_FS0 && f.fn_ < 0.0 {
                limit = params.fs0;
            }
            if abs(f.fs) > limit {
                state = BROKEN_SHEAR;
                broke = true;
            }
        }
    }
    if state != INTACT {
        f.fn_ = params.kn * max(f.xn, 0.0);
        if SHEAR {
            let limit = params.mu_p * f.fn_;
            if abs(f.fs) > limit {
                if f.fs > 0.0 {
                    f.fs = limit;
                } else {
                    f.fs = -limit;
                }
                f.slip = f.ut - f.fs / params.ks;
            }
        }
    }
    bond[b] = f;
    bond_status[b] = state | select(0u, BROKE_NOW, broke);
    return broke;
}
