//! CITATION.cff is valid Citation File Format 1.2.0 YAML, cites the paper the model comes from,
//! and agrees with Cargo.toml; the README and docs/model.md name the same paper.

use serde_norway::Value;

const DOI: &str = "10.1002/2015JB012372";

fn root() -> &'static std::path::Path {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn citation() -> Value {
    let text = std::fs::read_to_string(root().join("CITATION.cff")).expect("CITATION.cff");
    serde_norway::from_str(&text).expect("CITATION.cff is YAML")
}

fn text(v: &Value, key: &str) -> String {
    v.get(key)
        .and_then(Value::as_str)
        .unwrap_or_else(|| panic!("`{key}` is a string"))
        .to_string()
}

#[test]
fn the_required_fields_of_cff_1_2_0_are_there() {
    let c = citation();
    assert_eq!(text(&c, "cff-version"), "1.2.0");
    assert!(!text(&c, "message").trim().is_empty());
    assert!(!text(&c, "title").trim().is_empty());
    let authors = c
        .get("authors")
        .and_then(Value::as_sequence)
        .expect("authors is a list");
    assert!(!authors.is_empty());
    for a in authors {
        let named = ["name", "family-names"].iter().any(|k| {
            a.get(k)
                .and_then(Value::as_str)
                .is_some_and(|s| !s.is_empty())
        });
        assert!(named, "an author without a name: {a:?}");
    }
    let entity = authors
        .iter()
        .any(|a| a.get("name").and_then(Value::as_str) == Some("The cbdem developers"));
    assert!(
        entity,
        "cbdem's authors are the entity \"The cbdem developers\""
    );
}

#[test]
fn version_and_licence_are_cargos() {
    let c = citation();
    assert_eq!(text(&c, "version"), env!("CARGO_PKG_VERSION"));
    let licences: Vec<&str> = c
        .get("license")
        .and_then(Value::as_sequence)
        .expect("license is a list")
        .iter()
        .map(|l| l.as_str().expect("an SPDX identifier"))
        .collect();
    // Cargo.toml's expression is an OR of identifiers; CFF reads a list as OR.
    let cargo: Vec<&str> = env!("CARGO_PKG_LICENSE").split(" OR ").collect();
    assert_eq!(licences, cargo);
    for (id, file) in [("MIT", "LICENSE-MIT"), ("Apache-2.0", "LICENSE-APACHE")] {
        assert!(licences.contains(&id));
        let t =
            std::fs::read_to_string(root().join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(
            t.contains("The cbdem developers"),
            "{file} names its copyright holder"
        );
    }
}

#[test]
fn the_paper_is_a_reference_with_its_doi() {
    let c = citation();
    let refs = c
        .get("references")
        .and_then(Value::as_sequence)
        .expect("references is a list");
    let paper = refs
        .iter()
        .find(|r| r.get("doi").and_then(Value::as_str) == Some(DOI))
        .expect("a reference with the paper's DOI");
    assert_eq!(text(paper, "type"), "article");
    assert!(text(paper, "title").starts_with("Mechanism of formation of wiggly compaction bands"));
    assert_eq!(
        text(paper, "journal"),
        "Journal of Geophysical Research: Solid Earth"
    );
    let families: Vec<String> = paper
        .get("authors")
        .and_then(Value::as_sequence)
        .expect("the paper's authors")
        .iter()
        .map(|a| text(a, "family-names"))
        .collect();
    assert_eq!(families, ["Liu", "Pollard", "Gu", "Shi"]);
    assert_eq!(paper.get("year").and_then(Value::as_u64), Some(2015));
}

#[test]
fn readme_and_model_name_the_paper() {
    for file in ["README.md", "docs/model.md"] {
        let t = std::fs::read_to_string(root().join(file)).unwrap();
        // Near the top: before the first numbered or second-level section.
        let head = &t[..t.find("\n## ").expect("a section")];
        for needle in [
            DOI,
            "Mechanism of formation of wiggly compaction bands",
            "Pollard",
        ] {
            assert!(head.contains(needle), "{file}'s opening lacks {needle:?}");
        }
    }
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let citing = readme
        .split("\n## Citing\n")
        .nth(1)
        .expect("README.md has a \"Citing\" section");
    let citing = &citing[..citing.find("\n## ").unwrap_or(citing.len())];
    assert!(citing.contains(DOI) && citing.contains("CITATION.cff"));
}
