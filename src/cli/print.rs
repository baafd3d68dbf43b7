//! What the command line prints: the end-of-run summary, a scene's check, the adapters.

use std::path::Path;

use cbdem::model::setup::Setup;
use cbdem::run::folder::RunOutput;

/// `n` and its noun, singular for one and plural (an s added) otherwise: "1 frame",
/// "2 frames", "0 turns".
pub fn counted(n: u64, noun: &str) -> String {
    format!("{n} {noun}{}", if n == 1 { "" } else { "s" })
}

pub fn summary(out: &RunOutput, dir: &Path) {
    let s = &out.summary;
    println!(
        "{} on {}: {}, {}",
        s.scene,
        s.backend,
        counted(s.compressive_steps, "compressive step"),
        counted(s.time_steps, "time step")
    );
    println!(
        "  {} ({}), bond breaks {} tension + {} shear",
        counted(s.compactions, "compaction"),
        counted(s.compacted_elements as u64, "element"),
        s.breaks_tension,
        s.breaks_shear
    );
    println!(
        "  peak σyy {:.2} MPa at εyy {:.4} %",
        s.peak_sigma_yy / 1e6,
        s.peak_eps_yy * 100.0
    );
    match (s.onset_sigma_yy, s.onset_time_step) {
        (Some(sig), Some(step)) => println!(
            "  first non-seed compaction (boundary elements included) σyy {:.2} MPa at time step {step}",
            sig / 1e6
        ),
        _ => println!("  no non-seed element compacted"),
    }
    if let Some(b) = &s.band {
        if b.band.segments.is_empty() {
            println!("  no band segment of 5 or more elements");
        } else {
            let segs: Vec<String> = b
                .band
                .segments
                .iter()
                .map(|g| format!("γ {:.0}° over {:.1} mm", g.gamma_deg, g.length_mm))
                .collect();
            println!(
                "  band: {}, {} (mean thickness {:.1} elements), {}",
                counted(b.band_elements as u64, "element"),
                segs.join("; "),
                b.band.mean_thickness,
                counted(b.band.turns.len() as u64, "turn")
            );
        }
        let deg = |g: Option<f64>| g.map_or("—".to_string(), |g| format!("{g:.0}°"));
        let l = &b.limbs;
        println!(
            "  band angle γ (90° = perpendicular to σ1): arms of the first 48 compactions {}, limbs {} ({}, {}, {} at a wall)",
            deg(b.arms.first_48.arm_gamma_deg),
            deg(l.mean_gamma_deg),
            counted(l.limbs.len() as u64, "limb"),
            counted(l.turns.len() as u64, "turn"),
            l.turns.iter().filter(|t| t.at_wall).count()
        );
        let c = &b.central_onset;
        if let Some(sig) = c.sigma_yy {
            println!(
                "  central onset (band leaves the seeds) σyy {:.2} MPa at εyy {:.4} %; {} before it{}",
                sig * 1e-6,
                c.eps_yy.unwrap_or(f64::NAN) * 100.0,
                counted(c.boundary_compactions as u64, "boundary compaction"),
                if c.boundary_first { " (boundary first)" } else { "" }
            );
        }
    }
    if let Some(c) = &s.error_check {
        println!(
            "  error check, first {} (start-up, where dt matters most): σyy {:.1e} from CPU f64 at this dt, {:.1e} at dt/2 ({:.2} s)",
            counted(c.compressive_steps, "compressive step"),
            c.precision_rel_l2, c.sigma_yy_rel_l2, c.seconds
        );
    }
    println!(
        "  wall time {:.2} s, {:.3e} element-steps/s (simulation alone)",
        s.wall_time_s, s.element_steps_per_s
    );
    if let Some([one, team]) = s.thread_steps {
        let all = (one + team).max(1) as f64;
        println!(
            "  threads picked by measuring (--threads 0): one thread ran {:.0} % of the compressive steps, the team {:.0} %",
            100.0 * one as f64 / all,
            100.0 * team as f64 / all
        );
    }
    println!("  outputs in {}", dir.display());
}

/// `cbdem check`: the scene's derived values and the kernel features it switches on.
pub fn check(setup: &Setup) {
    let d = &setup.derived;
    println!(
        "scene {} is valid: {}, {}",
        setup.scene.name,
        counted(d.elements as u64, "element"),
        counted(d.bonds as u64, "bond")
    );
    println!(
        "  Kn = {:.4e} N/m   Ks = {:.4e} N/m   Kw = {:.4e} N/m",
        d.kn, d.ks, d.kw
    );
    println!(
        "  Fb = {:.4} N   Fs0 = {:.4} N   mu_p = {:.4}   Ff = {:.4} N   Xb = {:.4e} m",
        d.fb, d.fs0, d.mu_p, d.ff, d.xb
    );
    println!(
        "  m = {:.4e} kg   R0 = {:.4e} m   shrink per compaction = {:.4e} m",
        d.mass, d.radius, d.shrink
    );
    println!(
        "  dt = {:.3e} s = {:.3} of the critical step {:.3e} s",
        setup.scene.loading.dt, d.dt_fraction, d.dt_crit
    );
    let on: Vec<&str> = setup
        .switches
        .list()
        .iter()
        .filter(|s| s.1)
        .map(|s| s.0)
        .collect();
    println!("  kernel features on: {}", on.join(", "));
    if let Some(r) = setup.scene.readings.twin_only() {
        println!("  {r}: a reading under exploration, in the CPU reference only (--backend cpu-reference)");
    }
}

/// `cbdem info`: every adapter wgpu finds, with the limits that bound a scene.
pub fn adapters() {
    let all = cbdem::base::device::adapters();
    if all.is_empty() {
        println!("no GPU adapters (install a Vulkan driver, e.g. mesa-vulkan-drivers)");
    }
    for (info, limits, features) in all {
        println!(
            "{} ({:?}, {:?}, driver {})",
            info.name, info.backend, info.device_type, info.driver_info
        );
        println!(
            "  max storage buffer binding {} B, max buffer {} B, {} storage buffers per stage, {} workgroups per dimension, {} invocations per workgroup",
            limits.max_storage_buffer_binding_size,
            limits.max_buffer_size,
            limits.max_storage_buffers_per_shader_stage,
            limits.max_compute_workgroups_per_dimension,
            limits.max_compute_invocations_per_workgroup
        );
        println!(
            "  f64 in shaders: {}",
            features.contains(wgpu::Features::SHADER_F64)
        );
    }
}
