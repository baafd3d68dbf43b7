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
