//! The layers as folders: src/lib.rs's module map lists every top-level module once, in layer
//! order, and each module uses only the modules before it; the folders whose mod.rs lists
//! their modules the same way (base, model, engine, run) keep that order inside too.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

const SRC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/src");

/// The modules a map lists (`//! - [`name`]: …` lines), in its order, and the modules the
/// file declares (`pub mod name;`).
fn map_of(file: &Path) -> (Vec<String>, BTreeSet<String>) {
    let text = std::fs::read_to_string(file).unwrap();
    let mapped = text
        .lines()
        .filter_map(|l| l.strip_prefix("//! - [`"))
        .filter_map(|l| l.split('`').next())
        .map(str::to_string)
        .collect();
    let declared = text
        .lines()
        .filter_map(|l| l.strip_prefix("pub mod "))
        .map(|l| l.trim_end_matches(';').to_string())
        .collect();
    (mapped, declared)
}

/// The `.rs` files of module `name` in `dir`: `dir/name.rs` and everything under `dir/name/`.
fn files_of(dir: &Path, name: &str) -> Vec<PathBuf> {
    let mut out = vec![];
    let file = dir.join(format!("{name}.rs"));
    if file.exists() {
        out.push(file);
    }
    let mut dirs = vec![dir.join(name)];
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

/// The names a path that follows a prefix starts with: `x::…` gives x, and a brace group
/// `{a::b, c, d::{e, f}}` gives a, c and d.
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

/// The code of a file with its comment lines left out, joined (imports span lines).
fn code(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The sibling modules that module `name` of folder `dir` uses: through `prefix`
/// (`crate::` at the top, `crate::model::` in src/model) and, in a file directly in `dir`
/// that is not its mod.rs, through `super::`.
fn uses(dir: &Path, prefix: &str, name: &str, siblings: &[String]) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for path in files_of(dir, name) {
        let code = code(&path);
        let mut prefixes = vec![prefix];
        if path.parent() == Some(dir) {
            prefixes.push("super::");
        }
        for p in prefixes {
            for (k, _) in code.match_indices(p) {
                out.extend(heads(&code[k + p.len()..]));
            }
        }
    }
    out.retain(|n| n != name && siblings.contains(n));
    out
}

/// The map of `file` lists what it declares, once each, and each module of `dir` uses only
/// the modules the map lists before it. Returns the map.
fn check_layers(file: &Path, dir: &Path, prefix: &str) -> Vec<String> {
    let (mapped, declared) = map_of(file);
    let set: BTreeSet<String> = mapped.iter().cloned().collect();
    assert_eq!(
        mapped.len(),
        set.len(),
        "{}: a module is mapped twice",
        file.display()
    );
    assert_eq!(
        declared,
        set,
        "{}: declared modules vs the map",
        file.display()
    );
    for (k, m) in mapped.iter().enumerate() {
        let below = &mapped[..k];
        for u in uses(dir, prefix, m, &mapped) {
            assert!(
                below.contains(&u),
                "{}: {m} uses {prefix}{u}, which the map lists after it (the layers run the other way)",
                file.display()
            );
        }
    }
    mapped
}

#[test]
fn the_top_level_modules_are_at_most_fifteen_layers_each_using_only_those_below() {
    let src = Path::new(SRC);
    let layers = check_layers(&src.join("lib.rs"), src, "crate::");
    assert!(
        layers.len() <= 15,
        "src/lib.rs has {} top-level modules",
        layers.len()
    );
    // Every .rs file directly in src/ is lib.rs or main.rs: the rest live in their layers.
    let loose: Vec<String> = std::fs::read_dir(src)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".rs") && n != "lib.rs" && n != "main.rs")
        .filter(|n| !layers.contains(&n.trim_end_matches(".rs").to_string()))
        .collect();
    assert!(loose.is_empty(), "files outside any layer: {loose:?}");
}

#[test]
fn the_folders_keep_their_layers_in_order_inside() {
    for folder in ["base", "model", "engine", "run"] {
        let dir = Path::new(SRC).join(folder);
        let mapped = check_layers(&dir.join("mod.rs"), &dir, &format!("crate::{folder}::"));
        assert!(mapped.len() >= 4, "{folder}: {mapped:?}");
    }
}

#[test]
fn the_import_reader_finds_every_head_of_a_path_or_group() {
    // The reader the layer checks rest on: heads through `crate::` and `super::`, in groups.
    let code = "use crate::{model::setup::Setup, run::folder}; use super::{sweep, x::y};";
    let mut found = BTreeSet::new();
    for p in ["crate::", "super::"] {
        for (k, _) in code.match_indices(p) {
            found.extend(heads(&code[k + p.len()..]));
        }
    }
    let want: BTreeSet<String> = ["model", "run", "sweep", "x"].map(String::from).into();
    assert_eq!(found, want);
}

/// The band measures are pure functions of events and geometry: they run no engine, write no
/// file and draw nothing.
#[test]
fn the_measures_run_nothing_and_write_nothing() {
    let src = Path::new(SRC);
    for path in files_of(src, "band") {
        let code = code(&path);
        for higher in [
            "crate::backend",
            "crate::engine",
            "crate::gpu",
            "crate::fast",
            "crate::base::files",
            "crate::output",
            "crate::render",
            "std::fs",
        ] {
            assert!(!code.contains(higher), "{} uses {higher}", path.display());
        }
    }
}

/// The modules of folder `dir` (its `.rs` files but mod.rs, and its subfolders).
fn siblings(dir: &Path) -> Vec<String> {
    let mut out: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .filter_map(|e| {
            let p = e.path();
            let name = p.file_stem()?.to_string_lossy().into_owned();
            (p.is_dir() || (p.extension().is_some_and(|x| x == "rs") && name != "mod"))
                .then_some(name)
        })
        .collect();
    out.sort();
    out.dedup();
    out
}

/// No folder holds a circle among its own modules (gpu's arrays, state and readback once
/// used one another, and four more folders had such circles): each folder's modules can be
/// ordered so that each uses only those before it.
#[test]
fn no_folder_has_a_circle_among_its_modules() {
    let src = Path::new(SRC);
    let mut folders = vec![];
    let mut todo = vec![src.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            if e.path().is_dir() {
                todo.push(e.path());
            }
        }
        if d.join("mod.rs").exists() {
            folders.push(d);
        }
    }
    assert!(folders.len() > 15, "{} folders", folders.len());
    for dir in folders {
        let rel = dir
            .strip_prefix(src)
            .unwrap()
            .to_string_lossy()
            .replace('/', "::");
        let prefix = format!("crate::{rel}::");
        let names = siblings(&dir);
        let mut left: Vec<(String, BTreeSet<String>)> = names
            .iter()
            .map(|m| (m.clone(), uses(&dir, &prefix, m, &names)))
            .collect();
        while !left.is_empty() {
            let here: BTreeSet<String> = left.iter().map(|(m, _)| m.clone()).collect();
            let Some(k) = left
                .iter()
                .position(|(_, u)| u.iter().all(|x| !here.contains(x)))
            else {
                panic!(
                    "src/{}: its modules use one another in a circle: {left:?}",
                    rel.replace("::", "/")
                );
            };
            left.remove(k);
        }
    }
}
