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

/// The `.rs` files of top-level module `module`: `src/<module>.rs` and everything under
/// `src/<module>/`.
fn files_of(module: &str) -> Vec<std::path::PathBuf> {
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut out = vec![];
    let file = src.join(format!("{module}.rs"));
    if file.exists() {
        out.push(file);
    }
    let mut dirs = vec![src.join(module)];
    while let Some(d) = dirs.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    out
}

/// The top-level names a path that follows `crate::` starts with: `x::…` gives x, and a
/// brace group `{a::b, c, d::{e, f}}` gives a, c and d.
fn heads(rest: &str) -> Vec<String> {
    let word = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_')
            .collect()
    };
    let Some(group) = rest.strip_prefix('{') else {
        return vec![word(rest)];
    };
    let (mut depth, mut names, mut start) = (0, vec![], true);
    for (k, c) in group.char_indices() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => break,
            '}' => depth -= 1,
            ',' if depth == 0 => start = true,
            c if start && !c.is_whitespace() => {
                names.push(word(&group[k..]));
                start = false;
            }
            _ => {}
        }
    }
    names
}

/// The top-level modules `crate::X` that the code (not the comments) of top-level module
/// `module` uses, its own excepted.
fn uses(module: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for path in files_of(module) {
        let text = std::fs::read_to_string(&path).unwrap();
        // Imports span lines: join the code lines, leaving the comments out.
        let code: String = text
            .lines()
            .filter(|l| !l.trim_start().starts_with("//"))
            .collect::<Vec<_>>()
            .join(" ");
        for (k, _) in code.match_indices("crate::") {
            out.extend(heads(&code[k + 7..]).into_iter().filter(|n| !n.is_empty()));
        }
    }
    out.remove(module);
    out
}

/// The library's top-level modules, from src/lib.rs.
fn modules() -> Vec<String> {
    let lib = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/src/lib.rs")).unwrap();
    lib.lines()
        .filter_map(|l| l.strip_prefix("pub mod "))
        .map(|l| l.trim_end_matches(';').to_string())
        .collect()
}

/// A cycle among `left` (each module with the modules it uses), found by walking from any
/// module along uses that stay in `left` until one repeats.
fn a_cycle(left: &[(String, BTreeSet<String>)]) -> Vec<String> {
    let names: BTreeSet<&str> = left.iter().map(|(m, _)| m.as_str()).collect();
    let next = |m: &str| -> String {
        let (_, u) = left.iter().find(|(x, _)| x == m).unwrap();
        u.iter()
            .find(|x| names.contains(x.as_str()))
            .unwrap()
            .clone()
    };
    let mut path = vec![left[0].0.clone()];
    loop {
        let n = next(path.last().unwrap());
        if let Some(k) = path.iter().position(|x| *x == n) {
            let mut cycle = path[k..].to_vec();
            cycle.push(n);
            return cycle;
        }
        path.push(n);
    }
}

/// The whole module graph (the library's top-level modules and what each uses) has no cycle:
/// the modules can be ordered so that each uses only those before it. Before issue 20 nearly
/// every module sat in one of two circles of nine (the engines' and the run folder's).
#[test]
fn the_module_graph_has_no_cycle() {
    let all = modules();
    assert!(all.len() > 30, "src/lib.rs lists {} modules", all.len());
    let mut left: Vec<(String, BTreeSet<String>)> = all
        .iter()
        .map(|m| {
            let u = uses(m);
            for x in &u {
                assert!(
                    all.contains(x),
                    "{m} uses crate::{x}, which src/lib.rs does not declare"
                );
            }
            (m.clone(), u)
        })
        .collect();
    // Repeatedly remove a module that uses none of those left.
    while !left.is_empty() {
        let names: BTreeSet<String> = left.iter().map(|(m, _)| m.clone()).collect();
        let Some(k) = left
            .iter()
            .position(|(_, u)| u.iter().all(|x| !names.contains(x)))
        else {
            panic!(
                "the modules use one another in a circle: {}",
                a_cycle(&left).join(" → ")
            );
        };
        left.remove(k);
    }
}

/// The band measures are pure functions of events and geometry: they run no engine, write no
/// file and draw nothing, and the layers beneath the studies and the reports never reach up
/// into them.
#[test]
fn the_measures_run_nothing_and_nothing_below_reaches_the_studies_or_reports() {
    let band = uses("band");
    for higher in [
        "backend", "drive", "engine", "gpu", "fast", "files", "output", "render", "studies",
        "reports",
    ] {
        assert!(
            !band.contains(higher),
            "band (the measures) uses crate::{higher}"
        );
    }
    for lower in [
        "records", "band", "output", "render", "snapshot", "vtk", "engine", "drive",
    ] {
        let u = uses(lower);
        for top in ["studies", "reports", "run_folder", "sweep"] {
            assert!(!u.contains(top), "{lower} reaches up into crate::{top}");
        }
    }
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
