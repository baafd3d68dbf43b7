//! report.html of a sweep: the table of report.md and, per scene, its pictures, in one
//! self-contained file.
//!
//! Relative links only (it opens from the folder, no server, nothing from the network), no
//! JavaScript framework: a few lines of inline script sort the table by a column on a click on
//! its heading. The output is XHTML-clean HTML5 (every element closed, attributes quoted,
//! every text escaped), so an XML parser reads it too. A scene's section shows what its folder
//! holds of: the final frames (state, compaction order, analysis, stress), the movies, the
//! stress–strain plot, and links to its folder and summary; a file the folder lacks is left
//! out, never linked.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::report_table::{ReportRow, COLUMNS, LEGEND};
use crate::base::error::{Error, Result};

/// Escapes text for an HTML (and XML) text node or a quoted attribute.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A relative URL of a path below the report's folder: each segment percent-encoded but for
/// the unreserved characters, segments joined with `/`.
pub fn href(segments: &[&str]) -> String {
    let mut out = String::new();
    for (i, seg) in segments.iter().enumerate() {
        if i > 0 {
            out.push('/');
        }
        for b in seg.bytes() {
            if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
                out.push(b as char);
            } else {
                let _ = write!(out, "%{b:02X}");
            }
        }
    }
    out
}

/// The last `*.png` (by name: frames are named by compressive step) of a folder.
fn last_png(dir: &Path) -> Option<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok())
        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| n.ends_with(".png"))
        .collect();
    names.sort();
    names.pop()
}

/// Pictures of a scene's folder that exist, as (path segments below the scene, caption).
fn pictures(dir: &Path) -> Vec<(Vec<String>, &'static str)> {
    let mut out = Vec::new();
    for (folder, caption) in [("frames", "final frame (state)")] {
        if let Some(f) = last_png(&dir.join(folder)) {
            out.push((vec![folder.to_string(), f], caption));
        }
    }
    for (file, caption) in [
        (crate::render::order::FINAL_ORDER, "order of compaction"),
        (crate::render::overlay::FINAL_ANALYSIS, "band analysis"),
    ] {
        if dir.join(file).is_file() {
            out.push((vec![file.to_string()], caption));
        }
    }
    for (folder, caption) in [
        ("frames_stress", "final frame (σyy)"),
        ("frames_order", "final frame (order)"),
    ] {
        if let Some(f) = last_png(&dir.join(folder)) {
            out.push((vec![folder.to_string(), f], caption));
        }
    }
    for (file, caption) in [
        ("band.gif", "movie (state)"),
        ("band_stress.gif", "movie (σyy)"),
        ("band_order.gif", "movie (order)"),
        ("stress_strain.png", "stress–strain"),
    ] {
        if dir.join(file).is_file() {
            out.push((vec![file.to_string()], caption));
        }
    }
    out
}

const STYLE: &str = "body { font-family: sans-serif; margin: 1.5em; color: #111; }
table { border-collapse: collapse; font-size: 0.85em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.5em; text-align: left; vertical-align: top; }
th { background: #eee; cursor: pointer; }
td.error { color: #a00; }
tr.incomplete { background: #fde8e8; }
tr.incomplete td:nth-child(2) { color: #a00; font-weight: bold; }
section { margin-top: 2em; border-top: 1px solid #ccc; }
figure { display: inline-block; width: 46%; min-width: 22em; margin: 0.5em 1em 0.5em 0; vertical-align: top; }
figure img { width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.85em; color: #444; }
";

/// Sorts the table by the clicked column, numbers by value, again to reverse; written without
/// `<` and `&` so that the file stays well-formed XML.
const SCRIPT: &str = "
document.querySelectorAll('#runs thead th').forEach(function (th, col) {
  th.addEventListener('click', function () {
    var body = document.querySelector('#runs tbody');
    var rows = Array.prototype.slice.call(body.rows);
    var dir = th.getAttribute('data-dir') === 'asc' ? -1 : 1;
    th.setAttribute('data-dir', dir === 1 ? 'asc' : 'desc');
    var text = function (r) { return r.cells[col] ? r.cells[col].textContent : ''; };
    rows.sort(function (a, b) {
      var x = text(a), y = text(b), p = parseFloat(x), q = parseFloat(y);
      if (isNaN(p) || isNaN(q)) { return dir * x.localeCompare(y); }
      return dir * (p - q);
    });
    rows.forEach(function (r) { body.appendChild(r); });
  });
});
";

/// Writes `out/report.html` for the scenes `rows` (folders `out/<name>`).
pub fn write(out: &Path, rows: &[ReportRow], sweep_seconds: Option<f64>) -> Result<PathBuf> {
    let mut h = String::new();
    h += "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n";
    h += "<meta charset=\"utf-8\"/>\n<title>Sweep report</title>\n";
    let _ = writeln!(
        h,
        "<style>\n{STYLE}</style>\n</head>\n<body>\n<h1>Sweep report</h1>"
    );
    if let Some(s) = sweep_seconds {
        let _ = writeln!(
            h,
            "<p>Sweep wall time: {s:.0} s ({} scenes).</p>",
            rows.len()
        );
    }
    let _ = writeln!(h, "<p>{}</p>", escape(LEGEND));
    let mut links = Vec::new();
    for (file, text) in [
        ("report.md", "report.md"),
        ("contact_sheet.png", "contact sheet"),
    ] {
        if out.join(file).is_file() {
            links.push(format!(
                "<a href=\"{}\">{}</a>",
                href(&[file]),
                escape(text)
            ));
        }
    }
    if !links.is_empty() {
        let _ = writeln!(h, "<p>{}</p>", links.join(" · "));
    }
    h += "<p>Click a column heading to sort by it.</p>\n<table id=\"runs\">\n<thead><tr>";
    for c in COLUMNS {
        let _ = write!(h, "<th>{}</th>", escape(c));
    }
    h += "</tr></thead>\n<tbody>\n";
    for (i, r) in rows.iter().enumerate() {
        let name = format!("<a href=\"#scene-{i}\">{}</a>", escape(&r.name));
        match &r.cells {
            Ok(cells) => {
                // A cut run's row is marked, never read as a result.
                let class = if r.complete() {
                    ""
                } else {
                    " class=\"incomplete\""
                };
                let _ = write!(h, "<tr{class}><td>{name}</td>");
                for c in cells.iter().skip(1) {
                    let _ = write!(h, "<td>{}</td>", escape(&c.replace("**", "")));
                }
                h += "</tr>\n";
            }
            Err(e) => {
                let _ = writeln!(
                    h,
                    "<tr class=\"incomplete\"><td>{name}</td><td>{}</td><td class=\"error\" colspan=\"{}\">{}</td></tr>",
                    escape(&r.status_text().replace("**", "")),
                    COLUMNS.len() - 2,
                    escape(e)
                );
            }
        }
    }
    h += "</tbody>\n</table>\n";
    for (i, r) in rows.iter().enumerate() {
        let dir = out.join(&r.name);
        let _ = writeln!(
            h,
            "<section id=\"scene-{i}\">\n<h2>{}</h2>",
            escape(&r.name)
        );
        if !dir.is_dir() {
            h += "<p>No run folder.</p>\n</section>\n";
            continue;
        }
        let mut links = vec![format!(
            "<a href=\"{}/\">run folder</a>",
            href(&[r.name.as_str()])
        )];
        for file in [
            "summary.json",
            "resolved.toml",
            "stress_strain.csv",
            "events.csv",
        ] {
            if dir.join(file).is_file() {
                links.push(format!(
                    "<a href=\"{}\">{}</a>",
                    href(&[r.name.as_str(), file]),
                    escape(file)
                ));
            }
        }
        let _ = writeln!(h, "<p>{}</p>", links.join(" · "));
        if let Err(e) = &r.cells {
            let _ = writeln!(h, "<p class=\"error\">{}</p>", escape(e));
        }
        for (segs, caption) in pictures(&dir) {
            let mut all = vec![r.name.as_str()];
            all.extend(segs.iter().map(String::as_str));
            let url = href(&all);
            let alt = format!("{}: {caption}", r.name);
            let _ = writeln!(
                h,
                "<figure><a href=\"{url}\"><img src=\"{url}\" alt=\"{}\" loading=\"lazy\"/></a>\
                 <figcaption>{}</figcaption></figure>",
                escape(&alt),
                escape(caption)
            );
        }
        h += "</section>\n";
    }
    let _ = writeln!(h, "<script>{SCRIPT}</script>\n</body>\n</html>");
    let path = out.join("report.html");
    std::fs::write(&path, h).map_err(|source| Error::Output {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}
