//! Without a GPU: every shader and every variant parses and validates with naga, and every
//! struct shared with WGSL has the size and member offsets naga lays out.

use std::mem::{offset_of, size_of};

use cbdem::gpu::kernels::{self, Access, Binding, BINDINGS, ENSEMBLE_BINDINGS};
use cbdem::gpu::{layout, shaders};
use cbdem::model::state::{BondForce, ElemFlags, Kin, StepContacts};

/// The two compositions: the one-scene module and the ensemble module, each with its entry
/// points and binding table.
fn compositions() -> [(
    &'static str,
    String,
    &'static [&'static str],
    &'static [Binding],
); 2] {
    [
        (
            "scene",
            shaders::source(),
            &shaders::ENTRY_POINTS,
            &BINDINGS,
        ),
        (
            "ensemble",
            shaders::ensemble_source(),
            &shaders::ENSEMBLE_ENTRY_POINTS,
            &ENSEMBLE_BINDINGS,
        ),
    ]
}

fn module() -> (naga::Module, naga::valid::ModuleInfo) {
    parse_and_validate(&shaders::source())
}

fn parse_and_validate(src: &str) -> (naga::Module, naga::valid::ModuleInfo) {
    let module =
        naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)));
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)));
    (module, info)
}

#[test]
fn every_shader_file_parses_on_its_own_with_common() {
    let scene = shaders::FILES[1];
    assert_eq!(scene.0, "scene");
    for (name, src) in shaders::FILES.iter().skip(1) {
        // Kernels call each other only through phases.wgsl and the entry-point files; each
        // kernel file with common.wgsl and one scene's bindings must parse.
        if ["scene", "phases", "step", "ensemble", "probe"].contains(name) {
            continue;
        }
        let text = format!("{}\n{}\n{}", shaders::FILES[0].1, scene.1, src);
        naga::front::wgsl::parse_str(&text)
            .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(&text)));
    }
}

#[test]
fn every_variant_validates_for_every_entry_point() {
    let names: Vec<&str> = cbdem::model::switches::Switches::list(&all(false))
        .iter()
        .map(|s| s.0)
        .collect();
    let mut variants: Vec<naga::back::PipelineConstants> = Vec::new();
    for base in [0.0, 1.0] {
        variants.push(names.iter().map(|n| (n.to_string(), base)).collect());
        for flip in &names {
            variants.push(
                names
                    .iter()
                    .map(|n| (n.to_string(), if n == flip { 1.0 - base } else { base }))
                    .collect(),
            );
        }
    }
    for (_, src, entry_points, _) in compositions() {
        let (module, info) = parse_and_validate(&src);
        for v in &variants {
            for entry in entry_points {
                let (m, i) = naga::back::pipeline_constants::process_overrides(
                    &module,
                    &info,
                    Some((naga::ShaderStage::Compute, entry)),
                    v,
                )
                .unwrap_or_else(|e| panic!("{entry} with {v:?}: {e}"));
                // The specialised module still validates, and compiles to SPIR-V.
                naga::back::spv::write_vec(&m, &i, &Default::default(), None)
                    .unwrap_or_else(|e| panic!("{entry}: {e}"));
            }
        }
    }
    assert_eq!(variants.len(), 2 * (names.len() + 1));
}

fn all(on: bool) -> cbdem::model::switches::Switches {
    cbdem::model::switches::Switches {
        shear: on,
        breakage: on,
        cap: on,
        cap_shear: on,
        per_element_k: on,
        gravity: on,
        wall_springs: on,
        shrink_one_end: on,
        cap_on_walls: on,
        tension_limit_fs0: on,
        cap_once_per_compressive_step: on,
        repeat_after_relief: on,
        shrink_front_end: on,
        intact_trigger: on,
        cap_quasi_static: on,
        wall_elements: on,
        cap_weaker_end: on,
        cap_pre_slide: on,
    }
}

#[test]
fn every_switch_is_an_override_constant_in_the_shaders() {
    let (module, _) = module();
    let overrides: Vec<String> = module
        .overrides
        .iter()
        .filter_map(|(_, o)| o.name.clone())
        .collect();
    for (name, _) in all(true).list() {
        assert!(
            overrides.iter().any(|o| o == name),
            "switch {name} has no WGSL override"
        );
    }
}

/// (size, [(member, offset)]) of a WGSL struct.
fn wgsl_layout(module: &naga::Module, name: &str) -> (usize, Vec<(String, usize)>) {
    for (_, ty) in module.types.iter() {
        if ty.name.as_deref() == Some(name) {
            if let naga::TypeInner::Struct { members, span } = &ty.inner {
                return (
                    *span as usize,
                    members
                        .iter()
                        .map(|m| (m.name.clone().unwrap(), m.offset as usize))
                        .collect(),
                );
            }
        }
    }
    panic!("no WGSL struct {name}");
}

macro_rules! check_layout {
    ($module:expr, $wgsl:literal, $rust:ty, [$($field:ident => $member:literal),* $(,)?]) => {{
        let (size, members) = wgsl_layout(&$module, $wgsl);
        assert_eq!(size, size_of::<$rust>(), "size of {}", $wgsl);
        let rust: Vec<(&str, usize)> = vec![$(($member, offset_of!($rust, $field))),*];
        assert_eq!(rust.len(), members.len(), "member count of {}", $wgsl);
        for ((name, offset), (wname, woffset)) in rust.iter().zip(&members) {
            assert_eq!(name, wname, "member order of {}", $wgsl);
            assert_eq!(offset, woffset, "offset of {}.{}", $wgsl, name);
        }
    }};
}

#[test]
fn rust_structs_match_the_wgsl_layout() {
    let (m, _) = module();
    check_layout!(m, "Kin", Kin<f32>, [u => "u", u_comp => "u_comp", v => "v", a => "a"]);
    check_layout!(m, "StepContacts", StepContacts<f32>, [wall => "wall", ev_fn => "ev_fn", ev_fs => "ev_fs", runner_r => "runner_r", _pad => "pad"]);
    check_layout!(m, "ElemFlags", ElemFlags, [compactions => "compactions", armed => "armed", event => "event", runner => "runner"]);
    check_layout!(m, "BondForce", BondForce<f32>, [fn_ => "fn_", fs => "fs", n => "n", xn => "xn", ut => "ut", slip => "slip", fs_elastic => "fs_elastic"]);
    check_layout!(m, "BondStatic", layout::BondStatic, [i => "i", j => "j", r0 => "r0", l0 => "l0", overlap0 => "overlap0"]);
    check_layout!(m, "ElemStatic", layout::ElemStatic, [gap => "gap", ff => "ff", inv_k => "inv_k", adj_start => "adj_start", adj_end => "adj_end", fixed => "fixed", pad0 => "pad0", pad1 => "pad1", pad2 => "pad2"]);
    check_layout!(m, "Params", layout::GpuParams, [kn => "kn", ks => "ks", fb => "fb", fs0 => "fs0", mu_p => "mu_p", kw => "kw", eta => "eta", mass => "mass", dt => "dt", shrink => "shrink", gravity => "gravity", inv_k => "inv_k", max_compactions => "max_compactions", n_elements => "n_elements", n_bonds => "n_bonds", event_capacity => "event_capacity"]);
    check_layout!(m, "StepCtx", layout::GpuStepCtx, [wall_disp => "wall_disp", wall_disp_next => "wall_disp_next", check_cap => "check_cap", step => "step", row => "row", slot => "slot"]);
    assert_eq!(wgsl_layout(&m, "StepSlot").0 as u64, layout::CTX_STRIDE);
    let (e, _) = parse_and_validate(&shaders::ensemble_source());
    check_layout!(e, "Member", layout::GpuMember, [params => "params", e0 => "e0", b0 => "b0", slot0 => "slot0", substeps => "substeps", rows => "rows", row0 => "row0", pad0 => "pad0", pad1 => "pad1"]);
    check_layout!(m, "Event", layout::GpuEvent, [step => "step", kind => "kind", index => "index", number => "number", fn_ => "fn_", fs => "fs", code => "code", runner => "runner", runner_r => "runner_r", pad => "pad"]);
    check_layout!(m, "Measure", layout::Measure, [wall => "wall", kinetic => "kinetic", max_u => "max_u", max_v => "max_v", bad => "bad"]);
    assert!(size_of::<layout::GpuStepCtx>() as u64 <= layout::CTX_STRIDE);
}

fn bindings_of(module: &naga::Module) -> Vec<(&naga::GlobalVariable, naga::ResourceBinding)> {
    module
        .global_variables
        .iter()
        .filter_map(|(_, g)| g.binding.map(|b| (g, b)))
        .collect()
}

/// The table's access of a WGSL global: `Uniform` for `var<uniform>`, `ReadOnly` or `ReadWrite` for storage.
fn declared_access(g: &naga::GlobalVariable) -> Access {
    match g.space {
        naga::AddressSpace::Uniform => Access::Uniform,
        naga::AddressSpace::Storage { access } if access.contains(naga::StorageAccess::STORE) => {
            Access::ReadWrite
        }
        naga::AddressSpace::Storage { .. } => Access::ReadOnly,
        other => panic!("{:?} is bound in address space {other:?}", g.name),
    }
}

fn table_entry(table: &'static [Binding], group: u32, binding: u32) -> Option<&'static Binding> {
    table
        .iter()
        .find(|b| b.group == group && b.binding == binding)
}

#[test]
fn the_binding_tables_are_what_the_shaders_declare() {
    for (what, src, _, table) in compositions() {
        let (module, _) = parse_and_validate(&src);
        let declared = bindings_of(&module);
        for (g, rb) in &declared {
            let name = g.name.as_deref().unwrap();
            let entry = table_entry(table, rb.group, rb.binding).unwrap_or_else(|| {
                panic!(
                    "{what}: WGSL {name} (group {} binding {}) is not in its binding table",
                    rb.group, rb.binding
                )
            });
            assert_eq!(
                entry.name, name,
                "{what}: group {} binding {}",
                rb.group, rb.binding
            );
            let access = match entry.access {
                Access::DynamicUniform => Access::Uniform,
                a => a,
            };
            assert_eq!(access, declared_access(g), "{what}: access of {name}");
        }
        assert_eq!(
            declared.len(),
            table.len(),
            "{what}: the table lists a binding the WGSL lacks"
        );
        let mut keys: Vec<(u32, u32)> = table.iter().map(|b| (b.group, b.binding)).collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), table.len(), "{what}: a binding listed twice");
        // The one binding at a dynamic offset is the step context, the only one of its group.
        for b in table {
            assert_eq!(
                b.access == Access::DynamicUniform,
                b.group == kernels::STEP_CTX_GROUP,
                "{what}: {}",
                b.name
            );
        }
    }
    // The ensemble binds the state buffers where a scene does, and differs only in how it
    // binds parameters and step contexts.
    for s in BINDINGS
        .iter()
        .filter(|b| !["params", "step_slots", "ctx"].contains(&b.name))
    {
        assert_eq!(
            Some(s),
            table_entry(&ENSEMBLE_BINDINGS, s.group, s.binding),
            "the ensemble binds {} elsewhere",
            s.name
        );
    }
}

#[test]
fn every_entry_point_uses_the_bindings_as_its_table_says() {
    for (what, src, entry_points, table) in compositions() {
        let (module, info) = parse_and_validate(&src);
        let names: Vec<&str> = module
            .entry_points
            .iter()
            .map(|e| e.name.as_str())
            .collect();
        assert_eq!(names, entry_points, "{what}: entry points of the module");
        let mut written = std::collections::BTreeSet::new();
        for (k, ep) in module.entry_points.iter().enumerate() {
            let uses = info.get_entry_point(k);
            for (h, g) in module.global_variables.iter() {
                let Some(rb) = g.binding else { continue };
                let used = uses[h];
                if used.is_empty() {
                    continue;
                }
                let name = g.name.as_deref().unwrap();
                let entry = table_entry(table, rb.group, rb.binding)
                    .unwrap_or_else(|| panic!("{}: {name} is not in its table", ep.name));
                assert_eq!(entry.name, name, "{}", ep.name);
                let writes =
                    used.intersects(naga::valid::GlobalUse::WRITE | naga::valid::GlobalUse::ATOMIC);
                if writes {
                    assert_eq!(
                        entry.access,
                        Access::ReadWrite,
                        "{} writes {name}, which its table binds read-only",
                        ep.name
                    );
                    written.insert(name);
                }
            }
        }
        // And what the table binds read_write, some entry point writes.
        for b in table.iter().filter(|b| b.access == Access::ReadWrite) {
            assert!(
                written.contains(b.name),
                "{what}: {} is bound read_write but no entry point writes it",
                b.name
            );
        }
    }
}

/// The value of a WGSL `const` or an `override`'s default.
fn wgsl_value(module: &naga::Module, name: &str) -> naga::Literal {
    let init = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .map(|(_, c)| c.init)
        .or_else(|| {
            module
                .overrides
                .iter()
                .find(|(_, o)| o.name.as_deref() == Some(name))
                .and_then(|(_, o)| o.init)
        })
        .unwrap_or_else(|| panic!("no WGSL const or override {name} with a value"));
    match module.global_expressions[init] {
        naga::Expression::Literal(l) => l,
        ref e => panic!("{name} is not a literal: {e:?}"),
    }
}

#[test]
fn shared_constants_match_the_wgsl() {
    use cbdem::model::state::{status, WALL_EVENT};
    let (m, _) = module();
    let u32s = [
        ("INTACT", status::INTACT),
        ("BROKEN_TENSION", status::BROKEN_TENSION),
        ("BROKEN_SHEAR", status::BROKEN_SHEAR),
        ("STATE_MASK", status::STATE_MASK),
        ("BROKE_NOW", status::BROKE_NOW),
        ("FRONT_I", status::FRONT_I),
        ("FRONT_J", status::FRONT_J),
        ("WALL_EVENT", WALL_EVENT),
        ("EVENT_COMPACTION", layout::EVENT_COMPACTION),
        ("EVENT_BREAK_TENSION", layout::EVENT_BREAK_TENSION),
        ("EVENT_BREAK_SHEAR", layout::EVENT_BREAK_SHEAR),
        // Override defaults: what a pipeline gets unless shaders::constants says otherwise.
        ("WORKGROUP", shaders::WORKGROUP),
        ("FUSED_WORKGROUP", shaders::FUSED_WORKGROUP),
        // The ensemble's workgroup is the measure's, so that its reduction is a scene's.
        ("MEASURE_THREADS", shaders::ENSEMBLE_WORKGROUP),
    ];
    for (name, rust) in u32s {
        assert_eq!(wgsl_value(&m, name), naga::Literal::U32(rust), "{name}");
    }
    let tie = cbdem::cpu::yield_check::TIE as f32;
    assert_eq!(wgsl_value(&m, "TIE"), naga::Literal::F32(tie), "TIE");
    // Every WGSL const is checked above or has no Rust twin; a new shared one must be added here.
    let wgsl_only: [&str; 0] = [];
    for (_, c) in m.constants.iter() {
        let Some(name) = c.name.as_deref() else {
            continue;
        };
        assert!(
            u32s.iter().any(|(n, _)| *n == name) || name == "TIE" || wgsl_only.contains(&name),
            "WGSL const {name} is neither checked against Rust nor listed as WGSL-only"
        );
    }
}

/// The functions `body` calls, in the order the statements stand (into branches and loops).
fn calls_in(module: &naga::Module, body: &naga::Block, out: &mut Vec<String>) {
    for st in body.iter() {
        match st {
            naga::Statement::Call { function, .. } => {
                out.push(module.functions[*function].name.clone().unwrap_or_default())
            }
            naga::Statement::Block(b) => calls_in(module, b, out),
            naga::Statement::If { accept, reject, .. } => {
                calls_in(module, accept, out);
                calls_in(module, reject, out);
            }
            naga::Statement::Loop {
                body, continuing, ..
            } => {
                calls_in(module, body, out);
                calls_in(module, continuing, out);
            }
            naga::Statement::Switch { cases, .. } => {
                for c in cases {
                    calls_in(module, &c.body, out);
                }
            }
            _ => {}
        }
    }
}

/// What function (or entry point) `name` of `module` calls, in order.
fn calls_of(module: &naga::Module, name: &str) -> Vec<String> {
    let body = module
        .functions
        .iter()
        .find(|(_, f)| f.name.as_deref() == Some(name))
        .map(|(_, f)| &f.body)
        .or_else(|| {
            module
                .entry_points
                .iter()
                .find(|e| e.name == name)
                .map(|e| &e.function.body)
        })
        .unwrap_or_else(|| panic!("no function {name} in the module"));
    let mut out = vec![];
    calls_in(module, body, &mut out);
    out
}

/// The WGSL's time step calls the kernels in the order of the twin's pass table
/// (`cbdem::engine::passes::PASSES`), and every path through a time step (one dispatch per phase,
/// the fused single-workgroup path, the ensemble) runs the bond item before the element item.
#[test]
fn the_wgsl_calls_the_kernels_in_the_pass_tables_order() {
    use cbdem::engine::passes::{BOND_PASSES, ELEMENT_PASSES, PASSES};
    let names = |ks: &[cbdem::engine::passes::Kernel]| -> Vec<String> {
        ks.iter().map(|k| k.name().to_string()).collect()
    };
    let kernels: Vec<String> = PASSES.iter().flat_map(|p| names(p)).collect();
    for (label, src, _, _) in compositions() {
        let (m, _) = parse_and_validate(&src);
        let only_kernels = |f: &str| -> Vec<String> {
            calls_of(&m, f)
                .into_iter()
                .filter(|c| kernels.contains(c))
                .collect()
        };
        assert_eq!(
            only_kernels("bond_item"),
            names(&BOND_PASSES),
            "{label}: bond_item"
        );
        assert_eq!(
            only_kernels("element_item"),
            names(&ELEMENT_PASSES),
            "{label}: element_item"
        );
        let items = |f: &str| -> Vec<String> {
            calls_of(&m, f)
                .into_iter()
                .filter(|c| c == "bond_item" || c == "element_item")
                .collect()
        };
        let paths: &[(&str, &[&str])] = if label == "scene" {
            &[
                ("bond_phase", &["bond_item"]),
                ("element_phase", &["element_item"]),
                ("fused_steps", &["bond_item", "element_item"]),
            ]
        } else {
            &[("ensemble_steps", &["bond_item", "element_item"])]
        };
        for (entry, want) in paths {
            assert_eq!(items(entry), *want, "{label}: {entry}");
        }
    }
}
