//! The virtual lab tests measure the lattice's own elasticity: a single hexagonal layer of Kn
//! and Ks springs has E = 2√3·Kn(Kn+Ks)/((3Kn+Ks)·d) and ν = (Kn−Ks)/(3Kn+Ks) (docs/model.md §9).

use cbdem::scene::Scene;
use cbdem::studies::lab;

#[test]
fn lab_tests_recover_the_hexagonal_layer_moduli_and_the_measured_strengths() {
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
    // The strengths are deterministic (bit-identical across thread counts, tests/determinism.rs);
    // each is read off a loading curve that rises by one compressive step's stress increment
    // at a time, so each is pinned to its measured value within 10 such increments.
    // Tension: measured 4.9956 MPa, the curve rising 27.6 kPa a step at its peak; 0.90 of
    // √3·Fb/d² (every inclined bond at Fb in a uniform layer: the edges carry more).
    let setup = cbdem::setup::Setup::new(scene.clone(), false).unwrap();
    let d2 = scene.material.d.powi(2);
    println!(
        "Tu {:.4} MPa = {:.3} of √3·Fb/d²; yield {:.4} MPa = {:.3} of Ff/d²; UCS {:.4} MPa",
        r.tensile * 1e-6,
        r.tensile / (3f64.sqrt() * setup.derived.fb / d2),
        r.yield_stress * 1e-6,
        r.yield_stress / (setup.derived.ff / d2),
        r.ucs * 1e-6
    );
    assert!(
        (r.tensile - 4.9956e6).abs() < 0.28e6,
        "Tu {} against the measured 4.9956 MPa",
        r.tensile
    );
    // Compression, sides free: measured 123.99 MPa at the peak of the contacts' curve long after
    // the first bond breaks (12.1 kPa a step there), not the first drop at about 12 MPa.
    assert!(
        (r.ucs - 123.99e6).abs() < 0.12e6,
        "UCS {} against the measured 123.99 MPa",
        r.ucs
    );
    // Yield, sides fixed, cap on: measured 24.982 MPa (21.2 kPa a step), 0.948 of Ff/d² (every
    // top-wall contact at the cap): the first compaction is a boundary element's at the top
    // wall, so the side walls barely matter (freed, it measures 24.88 MPa).
    assert!(
        (r.yield_stress - 24.982e6).abs() < 0.21e6,
        "yield {} against the measured 24.982 MPa",
        r.yield_stress
    );
}
