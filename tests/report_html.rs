//! report.html of a sweep: two tiny scenes run into a sweep folder (one with a name that needs
//! escaping) and a name without a folder; the page parses as XML, its table has report.md's
//! columns, every text is escaped, every relative href and src names a file (or folder) that
//! exists and every `#fragment` an element of the page.
//!
//! Frames need an adapter: without one the runs write no frames, and the page is checked with
//! what they wrote (no headless browser is used: the XML parse stands for the rendering check).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use cbdem::backend::{self as pipeline, Backend, Precision};
use cbdem::band::run_band::analyze;
use cbdem::model::setup::Setup;
use cbdem::output::snapshots::last as last_snapshot;
use cbdem::output::{events::read as read_events, stress_strain::read as read_rows};
use cbdem::render::FrameStyle;
use cbdem::reports::report_html::{escape, href};
use cbdem::reports::report_table::COLUMNS;
use cbdem::reports::sweep_report;
use cbdem::scene::Scene;
use quick_xml::events::Event;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cbdem-report-html-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs a tiny scene into `out/<name>` the way a sweep does, then (where an adapter opens)
/// writes its final order and analysis frames as the run's end will.
/// The tiny scene `name` at `k`, as the sweep's report expects it.
fn scene(name: &str, k: f64) -> Scene {
    let text = format!(
        "name = {name:?}\n[cap]\nk = {k}\n[lattice]\nrows = 5\ncolumns = 6\n[seeds]\nelements = [[2, 2]]\n\
         [loading]\ncompressive_steps = 20\n[output]\nframes_every = 10\n"
    );
    Scene::parse(&text, "tiny").unwrap()
}

fn run(out: &Path, name: &str, k: f64) -> bool {
    let setup = Setup::new(scene(name, k), false).unwrap();
    let backend = Backend::Cpu {
        precision: Precision::F64,
        threads: 1,
    };
    let dir = out.join(name);
    std::fs::create_dir_all(&dir).unwrap();
    let mut engine = pipeline::engine(&setup, &backend, &cbdem::base::observe::Silent).unwrap();
    let style = FrameStyle {
        width: 400,
        ..FrameStyle::default()
    };
    cbdem::run::folder::run_to_folder(
        &setup,
        engine.as_mut(),
        20,
        &cbdem::output::lock::FolderLock::take(&dir).unwrap(),
        cbdem::run::folder::RunOptions {
            frames_every: 10,
            style,
            ..cbdem::run::folder::RunOptions::frames(0)
        },
        &cbdem::base::observe::Silent,
    )
    .unwrap();
    let (_, snap) = last_snapshot(&dir).unwrap();
    let events = read_events(&dir).unwrap();
    let first = cbdem::render::order::first_compaction_steps(&setup, &events);
    let band = analyze(&setup, &snap, &read_rows(&dir).unwrap(), &events);
    let order = cbdem::render::final_pictures::final_order_png(&dir, &setup, &snap, &first, style);
    let analysis = cbdem::render::overlay::final_analysis_png(&dir, &setup, &snap, &band, style);
    match (order, analysis) {
        (Ok(_), Ok(_)) => true,
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("no final order or analysis frame ({e}): the page is checked without");
            false
        }
    }
}

fn decode_percent(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            let hex = std::str::from_utf8(&b[i + 1..i + 3]).unwrap();
            out.push(u8::from_str_radix(hex, 16).unwrap());
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).unwrap()
}

#[test]
fn report_html_is_well_formed_escaped_and_links_only_what_exists() {
    let out = temp("sweep");
    let odd = "tiny_&_<one>";
    let drew = run(&out, odd, 0.5);
    run(&out, "tiny_k2", 2.0);
    let scenes = [scene(odd, 0.5), scene("tiny_k2", 2.0), scene("gone", 1.0)];
    sweep_report::write(&out, &scenes, Some(3.0)).unwrap();
    let path = out.join("report.html");
    let html = std::fs::read_to_string(&path).unwrap();

    // Escaped, in text and in attributes; no raw markup from the name.
    assert!(html.contains(&escape(odd)), "the odd name escaped");
    assert!(!html.contains("<one>"));
    assert!(html.contains(&format!("href=\"{}/\"", href(&[odd]))));
    let without_ns = html.replace("xmlns=\"http://www.w3.org/1999/xhtml\"", "");
    assert!(!without_ns.contains("://"), "nothing from the network");

    // Well-formed: every tag closed in order, entities only XML's own.
    let mut reader = quick_xml::Reader::from_str(&html);
    reader.config_mut().check_end_names = true;
    let mut stack: Vec<String> = Vec::new();
    let mut links: Vec<(String, String)> = Vec::new();
    let mut ids = BTreeSet::new();
    let mut headings = Vec::new();
    let mut in_th = false;
    let mut text = String::new();
    loop {
        let ev = reader.read_event().unwrap_or_else(|e| {
            panic!(
                "report.html is not well-formed at {}: {e}",
                reader.buffer_position()
            )
        });
        let mut attrs = |e: &quick_xml::events::BytesStart| {
            for a in e.attributes() {
                let a = a.expect("well-formed attribute");
                let key = a.key.into_inner().to_string();
                let value = a
                    .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                    .unwrap()
                    .into_owned();
                match key.as_str() {
                    "href" | "src" => links.push((key, value)),
                    "id" => {
                        assert!(ids.insert(value.clone()), "id {value} twice");
                    }
                    _ => {}
                }
            }
        };
        match ev {
            Event::Start(e) => {
                attrs(&e);
                let name = e.name().into_inner().to_string();
                in_th = name == "th";
                text.clear();
                stack.push(name);
            }
            Event::Empty(e) => attrs(&e),
            Event::End(e) => {
                let name = e.name().into_inner().to_string();
                assert_eq!(stack.pop().as_deref(), Some(name.as_str()));
                if name == "th" {
                    headings.push(text.clone());
                    in_th = false;
                }
            }
            Event::Text(t) if in_th => text += &t.xml10_content(),
            Event::GeneralRef(r) => {
                let name = r.to_string();
                assert!(
                    ["amp", "lt", "gt", "quot", "apos"].contains(&name.as_str())
                        || name.starts_with('#'),
                    "entity &{name}; is not XML's"
                );
                if in_th {
                    text += match name.as_str() {
                        "amp" => "&",
                        "lt" => "<",
                        "gt" => ">",
                        _ => "?",
                    };
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    assert!(stack.is_empty(), "unclosed: {stack:?}");
    assert_eq!(headings, COLUMNS, "the table has report.md's columns");

    // Every link resolves: files and folders under the sweep folder, fragments to ids.
    assert!(!links.is_empty());
    let mut targets = BTreeSet::new();
    for (kind, link) in &links {
        assert!(
            !link.contains("://") && !link.starts_with('/'),
            "{kind}={link} is not relative"
        );
        if let Some(id) = link.strip_prefix('#') {
            assert!(ids.contains(id), "{kind}={link}: no element with that id");
            continue;
        }
        let file = out.join(decode_percent(link));
        assert!(
            file.exists(),
            "{kind}={link}: {} does not exist",
            file.display()
        );
        targets.insert(decode_percent(link));
    }
    for name in [odd, "tiny_k2"] {
        for file in ["stress_strain.png", "summary.json"] {
            assert!(
                targets.contains(&format!("{name}/{file}")),
                "{name}/{file} linked"
            );
        }
        assert!(
            targets.contains(&format!("{name}/")),
            "{name}'s folder linked"
        );
        let dir = out.join(name);
        if dir.join("band.gif").exists() {
            assert!(targets.contains(&format!("{name}/band.gif")));
            assert!(targets.contains(&format!("{name}/frames/000020.png")));
        }
        if drew {
            assert!(targets.contains(&format!("{name}/final_order.png")));
            assert!(targets.contains(&format!("{name}/final_analysis.png")));
        }
        assert!(
            !targets.contains(&format!("{name}/band_stress.gif")),
            "absent: not linked"
        );
    }
    assert!(
        !targets.iter().any(|t| t.starts_with("gone")),
        "no folder: nothing linked"
    );
    // The scene with no folder is marked not run, its row tinted as incomplete.
    assert!(html.contains("no outputs: the scene did not run"), "{html}");
    assert!(
        html.contains("<tr class=\"incomplete\"><td><a href=\"#scene-"),
        "{html}"
    );
    assert!(targets.contains("report.md"));

    // The contact sheet puts each scene's order frame beside its final frame.
    if drew {
        let file = std::fs::File::open(out.join("contact_sheet.png")).unwrap();
        let sheet = png::Decoder::new(std::io::BufReader::new(file))
            .read_info()
            .unwrap();
        let file = std::fs::File::open(out.join("tiny_k2/frames/000020.png")).unwrap();
        let frame = png::Decoder::new(std::io::BufReader::new(file))
            .read_info()
            .unwrap();
        let (fw, fh) = (frame.info().width, frame.info().height);
        assert_eq!(sheet.info().width, 2 * (fw / 2));
        assert_eq!(sheet.info().height, 2 * (fh / 2 + 34), "one scene per row");
    }
    if let Some(browser) = browser() {
        rendered_by(&browser, &path, &html);
    } else {
        eprintln!("no chromium on PATH: report.html was parsed, not rendered");
    }
    std::fs::remove_dir_all(&out).ok();
}

fn browser() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .flat_map(|d| ["chromium", "chromium-browser"].map(|b| d.join(b)))
        .find(|p| p.is_file())
}

/// Where a headless Chromium is at hand: the page loads, its DOM holds the table and every
/// picture, and a click on a heading sorts the rows (the inline script runs without error).
fn rendered_by(browser: &Path, page: &Path, html: &str) {
    let probe = page.with_file_name("sort_probe.html");
    // Sort by the scene column, descending (the second click), then dump the DOM.
    let click = "<script>var h = document.querySelectorAll('#runs thead th')[0]; h.click(); h.click();</script></body>";
    std::fs::write(&probe, html.replace("</body>", click)).unwrap();
    let run = std::process::Command::new(browser)
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--dump-dom"])
        .arg(format!("file://{}", probe.display()))
        .output()
        .expect("chromium starts");
    assert!(
        run.status.success(),
        "chromium: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let dom = String::from_utf8_lossy(&run.stdout);
    assert!(dom.contains("<table id=\"runs\">"), "the table rendered");
    assert_eq!(dom.matches("<img ").count(), html.matches("<img ").count());
    let order: Vec<usize> = ["tiny_k2", "tiny_&amp;_&lt;one&gt;", "gone"]
        .iter()
        .map(|n| {
            dom.find(&format!("\">{n}</a></td>"))
                .expect("a row per scene")
        })
        .collect();
    assert!(
        order[0] < order[1] && order[1] < order[2],
        "sorted by name, descending"
    );
    std::fs::remove_file(&probe).ok();
}
