//! The WGSL sources, one kernel per file, composed into two modules: one scene's and an
//! ensemble's (many scenes in one set of buffers); and the override constants of a scene.

use crate::engine::passes::PASSES;
use crate::model::switches::Switches;

/// Every compute shader file, by name; `common` first (structs, the shared bindings, switches).
pub const FILES: [(&str, &str); 14] = [
    ("common", include_str!("../../shaders/common.wgsl")),
    ("scene", include_str!("../../shaders/scene.wgsl")),
    ("ensemble", include_str!("../../shaders/ensemble.wgsl")),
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
    ("phases", include_str!("../../shaders/phases.wgsl")),
    ("measure", include_str!("../../shaders/measure.wgsl")),
    ("step", include_str!("../../shaders/step.wgsl")),
    ("probe", include_str!("../../shaders/probe.wgsl")),
];

/// What both modules compose after the pass table's kernels: the phases that call them
/// (`shaders/phases.wgsl`) and the measurement.
const AFTER_KERNELS: [&str; 2] = ["phases", "measure"];

/// Entry points of the one-scene module.
pub const ENTRY_POINTS: [&str; 4] = ["bond_phase", "element_phase", "fused_steps", "measure"];

/// Entry points of the ensemble module.
pub const ENSEMBLE_ENTRY_POINTS: [&str; 1] = ["ensemble_steps"];

/// Threads per workgroup of the two phases.
pub const WORKGROUP: u32 = 64;

/// Threads of the single workgroup of the fused path.
pub const FUSED_WORKGROUP: u32 = 256;

/// Elements one workgroup takes on: the fused path's reach (as [`crate::gpu::GpuEngine::choose_path`]).
pub const FUSED_REACH: usize = 8192;
/// Threads of a member's workgroup in an ensemble (WGSL `MEASURE_THREADS`).
pub const ENSEMBLE_WORKGROUP: u32 = 256;

fn file(name: &str) -> &'static str {
    FILES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, s)| *s)
        .unwrap_or_else(|| panic!("no shader file {name}"))
}

/// `first`, then the kernels of the pass table in its order (each its own file,
/// `shaders/<name>.wgsl`: a kernel added to the table without its file panics here, at the
/// first module built), then `last`.
fn compose(first: &[&str], last: &[&str]) -> String {
    let kernels = PASSES.iter().flat_map(|p| p.iter()).map(|k| k.name());
    first
        .iter()
        .copied()
        .chain(kernels)
        .chain(AFTER_KERNELS)
        .chain(last.iter().copied())
        .map(file)
        .collect::<Vec<_>>()
        .join("\n")
}

/// The one-scene module source.
pub fn source() -> String {
    compose(&["common", "scene"], &["step"])
}

/// The probe module's source: the scene's bindings and kernels with one entry point per kernel
/// (`probe_<kernel>`), for the per-kernel tests ([`crate::gpu::probe`]).
pub fn probe_source() -> String {
    compose(&["common", "scene"], &["probe"])
}

/// The ensemble module source.
pub fn ensemble_source() -> String {
    compose(&["common", "ensemble"], &[])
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
