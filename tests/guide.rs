//! The user guide cannot drift from the program: every `cbdem …` and `cargo run --release -- …`
//! line in a ```console block of README.md and docs/guide/*.md parses with the command line's
//! own argument parser (src/cli/args.rs, included here), every scenario, script and example it
//! names exists, every `cbdem check` of a scene runs and succeeds, and every `cbdem run` of a scene
//! file runs 30 compressive steps of it into a temporary folder. The README links every guide page,
//! and every relative link between the pages resolves.

use std::path::{Path, PathBuf};
use std::process::Command;

use clap::Parser;

#[allow(dead_code)]
#[path = "../src/cli/args.rs"]
mod args;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The guide's pages: README.md, then docs/guide/*.md in name order.
fn pages() -> Vec<PathBuf> {
    let mut guide: Vec<PathBuf> = std::fs::read_dir(Path::new(ROOT).join("docs/guide"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    guide.sort();
    let mut all = vec![Path::new(ROOT).join("README.md")];
    all.extend(guide);
    all
}

/// The command lines of a page's ```console blocks, as cbdem's arguments (`cbdem` first), with
/// the page and line they came from.
fn commands(page: &Path) -> Vec<(String, Vec<String>)> {
    let text = std::fs::read_to_string(page).unwrap();
    let mut inside = false;
    let mut out = vec![];
    for (n, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.starts_with("```") {
            inside = !inside && t == "```console";
            continue;
        }
        if !inside {
            continue;
        }
        let args = if let Some(rest) = t.strip_prefix("cargo run --release -- ") {
            rest
        } else if let Some(rest) = t.strip_prefix("cbdem ") {
            rest
        } else {
            continue;
        };
        let at = format!("{}:{}", page.strip_prefix(ROOT).unwrap().display(), n + 1);
        let mut words = vec!["cbdem".to_string()];
        words.extend(split(args));
        out.push((at, words));
    }
    out
}

/// Shell words: whitespace-separated, with '…' and "…" quoting.
fn split(line: &str) -> Vec<String> {
    let (mut words, mut word, mut quote, mut any) = (vec![], String::new(), None, false);
    for c in line.chars() {
        match (quote, c) {
            (None, '\'' | '"') => {
                quote = Some(c);
                any = true;
            }
            (Some(q), c) if c == q => quote = None,
            (None, c) if c.is_whitespace() => {
                if any {
                    words.push(std::mem::take(&mut word));
                    any = false;
                }
            }
            (_, c) => {
                word.push(c);
                any = true;
            }
        }
    }
    if any {
        words.push(word);
    }
    words
}

#[test]
fn the_shell_words_split_as_a_shell_splits_them() {
    assert_eq!(
        split("run a.toml --out 'out/x y' --sbatch-arg=--time=04:00:00"),
        [
            "run",
            "a.toml",
            "--out",
            "out/x y",
            "--sbatch-arg=--time=04:00:00"
        ]
    );
}

#[test]
fn every_command_of_the_guide_parses_and_names_files_that_exist() {
    let mut count = 0;
    for page in pages() {
        for (at, words) in commands(&page) {
            count += 1;
            if let Err(e) = args::Cli::try_parse_from(&words) {
                panic!("{at}: `{}` does not parse:\n{e}", words.join(" "));
            }
            for w in &words[1..] {
                let named = ["scenarios/", "scripts/", "examples/"]
                    .iter()
                    .any(|p| w.starts_with(p));
                assert!(
                    !named || Path::new(ROOT).join(w).exists(),
                    "{at}: {w} does not exist"
                );
            }
        }
    }
    // Measured: 83 command lines over the README and the 13 guide pages.
    assert!(
        count >= 75,
        "only {count} commands found: is the guide's console markup intact?"
    );
}

#[test]
fn the_guides_checks_and_scene_runs_succeed() {
    let out = std::env::temp_dir().join(format!("cbdem-guide-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let (mut checks, mut runs) = (0, 0);
    for page in pages() {
        for (at, mut words) in commands(&page) {
            // Of the repository's scenes: a run folder's files exist only once its run has.
            let ours = words.get(2).is_some_and(|w| w.starts_with("scenarios/"));
            let scene_run = ours
                && words.get(1).is_some_and(|w| w == "run")
                && words.get(2).is_some_and(|w| w.ends_with(".toml"));
            if ours && words.get(1).is_some_and(|w| w == "check") {
                checks += 1;
            } else if scene_run {
                // The command as written, cut to 30 steps on the CPU into a temporary folder.
                runs += 1;
                let mut k = 0;
                while k < words.len() {
                    match words[k].as_str() {
                        "--out" | "--steps" | "--backend" | "--adapter" | "--gpu-path" => {
                            words.drain(k..k + 2);
                        }
                        "--force" | "--vtk" | "--quiet" => {
                            words.remove(k);
                        }
                        _ => k += 1,
                    }
                }
                let dir = out.join(format!("run{runs}"));
                words.extend(["--steps", "30", "--quiet", "--out"].map(String::from));
                words.push(dir.to_string_lossy().into_owned());
            } else {
                continue;
            }
            let o = Command::new(env!("CARGO_BIN_EXE_cbdem"))
                .args(&words[1..])
                .current_dir(ROOT)
                .output()
                .unwrap();
            assert!(
                o.status.success(),
                "{at}: `{}` failed:\n{}",
                words.join(" "),
                String::from_utf8_lossy(&o.stderr)
            );
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    // Measured: 3 checks and 21 scene runs.
    assert!(checks >= 3 && runs >= 18, "{checks} checks, {runs} runs");
}

#[test]
fn the_readme_links_every_guide_page_and_every_link_resolves() {
    let readme = std::fs::read_to_string(Path::new(ROOT).join("README.md")).unwrap();
    let lines = readme.lines().count();
    assert!(
        lines < 250,
        "README.md has {lines} lines: it is the front door"
    );
    for page in &pages()[1..] {
        let name = page.file_name().unwrap().to_string_lossy();
        assert!(
            readme.contains(&format!("docs/guide/{name}")),
            "README.md does not link docs/guide/{name}"
        );
    }
    for page in pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        let dir = page.parent().unwrap();
        for (k, _) in text.match_indices("](") {
            let target: String = text[k + 2..].chars().take_while(|&c| c != ')').collect();
            let path = target.split('#').next().unwrap();
            if path.is_empty() || path.contains("://") || path.starts_with("mailto:") {
                continue;
            }
            assert!(
                dir.join(path).exists(),
                "{}: the link {target} leads nowhere",
                page.display()
            );
        }
    }
}
