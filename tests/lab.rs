//! The virtual lab tests measure the lattice's own elasticity: a single hexagonal layer of Kn
//! and Ks springs has E = 2√3·Kn(Kn+Ks)/((3Kn+Ks)·d) and ν = (Kn−Ks)/(3Kn+Ks) (docs/model.md §9).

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
    // ν measures 0.0294 below the layer's on the 9 × 16 lattice (0.2315 against 0.2609; the
    // 13 × 48 lattice: 0.243, README), an edge effect like E's and deterministic, not noise: 10×
    // it would loosen the old ±0.05, so the bound is the measured deficit plus 20 %, one-sided.
    let deficit = r.layer_nu - r.nu;
    println!(
        "ν {:.4} against the layer's {:.4}: {deficit:.4} below",
        r.nu, r.layer_nu
    );
    assert!(
        deficit > 0.0 && deficit < 0.035,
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
