//! Macroscopic measurements (docs/model.md §6): wall stresses, strains, energy, counts, Love–Weber element stress.

use crate::base::real::Real;
use crate::model::setup::Setup;
use crate::model::state::{status, State};

pub use crate::model::records::Row;

/// Wall stresses (σyy, σxx) from the wall forces of the last time step; sums run in element order.
pub fn wall_stress<T: Real>(setup: &Setup, state: &State<T>, disp: [f64; 4]) -> (f64, f64) {
    let mut f = [0.0f64; 4];
    for a in &state.contacts {
        for (w, fw) in f.iter_mut().enumerate() {
            *fw += a.wall[w].to_f64();
        }
    }
    stress_from_wall_forces(setup, f, disp)
}

/// (σyy, σxx) from the total force on each wall (left, right, bottom, top) and the walls' displacements.
pub fn stress_from_wall_forces(setup: &Setup, f: [f64; 4], disp: [f64; 4]) -> (f64, f64) {
    let d = setup.lattice.d;
    let width = setup.lattice.width - disp[0] - disp[1];
    let height = setup.lattice.height - disp[2] - disp[3];
    (
        0.5 * (f[2] + f[3]) / (width * d),
        0.5 * (f[0] + f[1]) / (height * d),
    )
}

/// Vertical and horizontal strain (εyy, εxx; shortening positive) for the walls' inward displacements.
pub fn strains(setup: &Setup, disp: [f64; 4]) -> (f64, f64) {
    (
        (disp[2] + disp[3]) / setup.lattice.height,
        (disp[0] + disp[1]) / setup.lattice.width,
    )
}

/// Measures the state after `compressive_step` compressive steps.
pub fn measure<T: Real>(setup: &Setup, state: &State<T>, compressive_step: u64) -> Row {
    let disp = setup.wall_disp(compressive_step);
    let (sigma_yy, sigma_xx) = wall_stress(setup, state, disp);
    let (eps_yy, eps_xx) = strains(setup, disp);
    let m = setup.derived.mass;
    let kinetic = state
        .kin
        .iter()
        .map(|k| 0.5 * m * (k.v[0].to_f64().powi(2) + k.v[1].to_f64().powi(2)))
        .sum();
    Row {
        compressive_step,
        eps_yy,
        eps_xx,
        sigma_yy,
        sigma_xx,
        compacted: state.flags.iter().filter(|f| f.compactions > 0).count(),
        compactions: state.flags.iter().map(|f| f.compactions as u64).sum(),
        broken_bonds: state
            .bond_status
            .iter()
            .filter(|&&s| s & status::STATE_MASK != status::INTACT)
            .count(),
        kinetic,
    }
}

/// Love–Weber stress of every element, σ = −(1/(Ae·d)) Σ_c r_c ⊗ f_c over its
/// bonds and walls (compression positive), as `[σxx, σyy, σxy]` (Pa).
pub fn element_stress<T: Real>(setup: &Setup, state: &State<T>) -> Vec<[f64; 3]> {
    let (start, adj) = setup.lattice.adjacency();
    let vol = setup.derived.area * setup.lattice.d;
    let r0 = setup.derived.radius;
    (0..setup.lattice.len())
        .map(|i| {
            let radius = r0 - state.flags[i].compactions as f64 * setup.derived.shrink;
            let mut s = [0.0f64; 3];
            let mut add = |r: [f64; 2], f: [f64; 2]| {
                s[0] -= r[0] * f[0];
                s[1] -= r[1] * f[1];
                s[2] -= 0.5 * (r[0] * f[1] + r[1] * f[0]);
            };
            for &e in &adj[start[i] as usize..start[i + 1] as usize] {
                let b = state.bond[(e >> 1) as usize];
                let (n, fn_, fs) = (
                    [b.n[0].to_f64(), b.n[1].to_f64()],
                    b.fn_.to_f64(),
                    b.fs.to_f64(),
                );
                // Force on the second element Fn·n − Fs·t; its contact point lies along −n.
                let f2 = [fn_ * n[0] + fs * n[1], fn_ * n[1] - fs * n[0]];
                if e & 1 == 1 {
                    add([-radius * n[0], -radius * n[1]], f2);
                } else {
                    add([radius * n[0], radius * n[1]], [-f2[0], -f2[1]]);
                }
            }
            let w = state.contacts[i].wall.map(|x| x.to_f64());
            add([-radius, 0.0], [w[0], 0.0]);
            add([radius, 0.0], [-w[1], 0.0]);
            add([0.0, -radius], [0.0, w[2]]);
            add([0.0, radius], [0.0, -w[3]]);
            s.map(|x| x / vol)
        })
        .collect()
}
