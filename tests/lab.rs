//! The virtual lab tests measure the lattice's own elasticity: a single hexagonal layer of Kn
//! and Ks springs has E = 2√3·Kn(Kn+Ks)/((3Kn+Ks)·d) and ν = (Kn−Ks)/(3Kn+Ks) (MODEL §9).

use cbdem::analysis::lab;
use cbdem::scene::Scene;

#[test]
fn lab_tests_recover_the_hexagonal_layer_moduli_and_finite_strengths() {
    let scene = Scene::parse(
        "[lattice]\nrows = 9\ncolumns = 16\n[loading]\ncompressive_steps = 1\n",
        "lab",
    )
    .unwrap();
    let r = lab::run(&scene).unwrap();
    println!(
        "E {:.3e} (layer {:.3e}), ν {:.3} (layer {:.3}), Tu {:.2e}, UCS {:.2e}, yield {:.2e}",
        r.young, r.layer_young, r.nu, r.layer_nu, r.tensile, r.ucs, r.yield_stress
    );
    // A 9 × 16 lattice has many edge elements with fewer bonds: it measures 7 % soft
    // (the 13 × 48 lattice: 2 %).
    assert!(
        ((r.young - r.layer_young) / r.layer_young).abs() < 0.1,
        "E {} against {}",
        r.young,
        r.layer_young
    );
    assert!(
        (r.nu - r.layer_nu).abs() < 0.05,
        "ν {} against {}",
        r.nu,
        r.layer_nu
    );
    assert!(
        r.tensile > 0.0 && r.tensile < r.ucs,
        "Tu {} below UCS {}",
        r.tensile,
        r.ucs
    );
    assert!(r.yield_stress.is_finite() && r.yield_stress > 0.0);
}
