//! The module map at the top of src/lib.rs lists every module of the library, once each.

use std::collections::BTreeSet;

#[test]
fn the_module_map_lists_every_module_once() {
    let lib = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/src/lib.rs")).unwrap();
    let declared: BTreeSet<&str> = lib
        .lines()
        .filter_map(|l| l.strip_prefix("pub mod "))
        .map(|l| l.trim_end_matches(';'))
        .collect();
    let mapped: Vec<&str> = lib
        .lines()
        .filter_map(|l| l.strip_prefix("//! - [`"))
        .filter_map(|l| l.split('`').next())
        .collect();
    let mapped_set: BTreeSet<&str> = mapped.iter().copied().collect();
    assert_eq!(mapped.len(), mapped_set.len(), "a module is mapped twice");
    assert_eq!(declared, mapped_set, "declared modules vs the map");
}

/// The top-level modules `crate::X` that the code (not the comments) of `src/<module>.rs` uses.
fn uses(module: &str) -> BTreeSet<String> {
    let path = format!("{}/src/{module}.rs", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let mut out = BTreeSet::new();
    for line in text.lines().filter(|l| !l.trim_start().starts_with("//")) {
        for (k, _) in line.match_indices("crate::") {
            let name: String = line[k + 7..]
                .chars()
                .take_while(|c| c.is_ascii_lowercase() || *c == '_')
                .collect();
            if name != module {
                out.insert(name);
            }
        }
    }
    out
}

/// The records and the set-up sit at the bottom: among the modules a run's records pass
/// through (events, rows and states; the memory estimate; the set-up; the measurements; the
/// checkpoint; the engine trait) the imports form no cycle. They once made a circle of four
/// (checkpoint ↔ engine ↔ measure ↔ setup).
#[test]
fn the_records_sit_at_the_bottom_with_no_cycle_above_them() {
    let core = [
        "records",
        "memory",
        "setup",
        "measure",
        "checkpoint",
        "engine",
    ];
    let edges: Vec<(&str, BTreeSet<String>)> = core
        .iter()
        .map(|&m| {
            let inside = uses(m)
                .into_iter()
                .filter(|u| core.contains(&u.as_str()))
                .collect();
            (m, inside)
        })
        .collect();
    assert!(
        edges[0].1.is_empty(),
        "records uses {:?}: it must stay at the bottom",
        edges[0].1
    );
    // A topological order exists: repeatedly remove a module that uses none of those left.
    let mut left: Vec<(&str, BTreeSet<String>)> = edges.clone();
    while !left.is_empty() {
        let names: BTreeSet<String> = left.iter().map(|(m, _)| m.to_string()).collect();
        let Some(k) = left
            .iter()
            .position(|(_, u)| u.iter().all(|x| !names.contains(x)))
        else {
            panic!("a cycle among {left:?}");
        };
        left.remove(k);
    }
}
