//! Every subcommand's --help describes every argument and flag in plain words: clap takes the
//! doc comments verbatim, so a rustdoc link or an undocumented field shows up here.

use std::process::Command;

fn help(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_cbdem"))
        .args(args)
        .arg("--help")
        .output()
        .unwrap();
    assert!(o.status.success(), "cbdem {args:?} --help failed");
    String::from_utf8(o.stdout).unwrap()
}

/// The subcommands `cbdem --help` lists (clap's own `help` left out).
fn subcommands() -> Vec<String> {
    let top = help(&[]);
    let list = top
        .split("\nCommands:\n")
        .nth(1)
        .expect("a Commands section");
    list.lines()
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_string)
        .collect()
}

/// Each entry of the help's Arguments and Options sections with the start of its
/// description: after two spaces on its own line (clap's compact layout) or on the next,
/// further indented line (its long layout, once any description is long).
fn entries(text: &str) -> Vec<(String, String)> {
    let lines: Vec<&str> = text.lines().collect();
    let indent = |l: &str| l.len() - l.trim_start().len();
    let mut out = Vec::new();
    let mut in_section = false;
    for (i, l) in lines.iter().enumerate() {
        if l.is_empty() {
            continue;
        }
        if !l.starts_with(' ') {
            in_section = matches!(*l, "Arguments:" | "Options:");
            continue;
        }
        let t = l.trim();
        let entry =
            in_section && indent(l) <= 6 && (t.starts_with('-') || t.starts_with(['<', '[']));
        if !entry {
            continue;
        }
        let description = match t.split_once("  ") {
            Some((_, rest)) => rest.trim().to_string(),
            None => lines
                .get(i + 1)
                .filter(|n| indent(n) > indent(l))
                .map_or(String::new(), |n| n.trim().to_string()),
        };
        out.push((t.to_string(), description));
    }
    out
}

#[test]
fn every_subcommand_is_found() {
    let subs = subcommands();
    for c in ["run", "check", "render", "bench", "sweep", "tip", "lab"] {
        assert!(subs.iter().any(|s| s == c), "{c} not in {subs:?}");
    }
}

#[test]
fn every_argument_and_flag_has_a_description_in_plain_words() {
    let mut undescribed = Vec::new();
    let mut seen = 0;
    for c in std::iter::once(String::new()).chain(subcommands()) {
        let args: Vec<&str> = if c.is_empty() { vec![] } else { vec![&c] };
        let text = help(&args);
        assert!(
            !text.contains("[`"),
            "cbdem {c} --help holds a rustdoc link:\n{text}"
        );
        assert!(
            !text.contains("`]"),
            "cbdem {c} --help holds a rustdoc link:\n{text}"
        );
        for (entry, next) in entries(&text) {
            seen += 1;
            // Without a doc comment, clap goes straight to the possible or default values.
            let described = !next.is_empty()
                && !next.starts_with("Possible values:")
                && !next.starts_with("[default")
                && !next.starts_with("[possible values");
            if !described {
                undescribed.push(format!("cbdem {c}: {entry}"));
            }
        }
    }
    // run alone has 19 flags and an argument: the parse found the entries.
    assert!(seen > 60, "only {seen} entries parsed");
    assert!(undescribed.is_empty(), "no description: {undescribed:#?}");
}
