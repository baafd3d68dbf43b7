//! The WGSL sources, one kernel per file, composed into one module; and the override constants of a scene.

use crate::switches::Switches;

/// Every shader file in the order they are composed; `common` first (structs, bindings, switches).
pub const FILES: [(&str, &str); 10] = [
    ("common", include_str!("../../shaders/common.wgsl")),
    (
        "bond_forces",
        include_str!("../../shaders/bond_forces.wgsl"),
    ),
    (
        "break_check",
        include_str!("../../shaders/break_check.wgsl"),
    ),
    ("front_end", include_str!("../../shaders/front_end.wgsl")),
    (
        "wall_contacts",
        include_str!("../../shaders/wall_contacts.wgsl"),
    ),
    (
        "yield_check",
        include_str!("../../shaders/yield_check.wgsl"),
    ),
    ("integrate", include_str!("../../shaders/integrate.wgsl")),
    ("shrink", include_str!("../../shaders/shrink.wgsl")),
    ("step", include_str!("../../shaders/step.wgsl")),
    ("measure", include_str!("../../shaders/measure.wgsl")),
];

/// Entry points of the composed module.
pub const ENTRY_POINTS: [&str; 4] = ["bond_phase", "element_phase", "fused_steps", "measure"];

/// Threads per workgroup of the two phases.
pub const WORKGROUP: u32 = 64;

/// Threads of the single workgroup of the fused path.
pub const FUSED_WORKGROUP: u32 = 256;

/// The composed module source.
pub fn source() -> String {
    FILES.iter().map(|(_, s)| *s).collect::<Vec<_>>().join("\n")
}

/// Values of the pipeline-overridable constants for a scene's switches.
pub fn constants(sw: &Switches) -> Vec<(&'static str, f64)> {
    let mut c: Vec<(&'static str, f64)> = sw
        .list()
        .iter()
        .map(|&(name, on)| (name, if on { 1.0 } else { 0.0 }))
        .collect();
    c.push(("WORKGROUP", WORKGROUP as f64));
    c.push(("FUSED_WORKGROUP", FUSED_WORKGROUP as f64));
    c
}
