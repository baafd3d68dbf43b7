//! Pictures without a GPU adapter: the CPU rasteriser draws the state colours where the
//! elements are, a run with every adapter hidden (WGPU_BACKEND=metal on Linux, which has none)
//! writes all of its pictures, and they differ from the lavapipe-drawn ones only at disc edges.
//!
//! The comparisons need an adapter (libtest-mimic harness, tests/common): ignored with the
//! reason where none opens, failed where `CI` is set.

#[macro_use]
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use cbdem::base::style::Renderer;
use cbdem::model::measure::Row;
use cbdem::model::setup::Setup;
use cbdem::model::snapshot::Snapshot;
use cbdem::model::state::State;
use cbdem::render::frame::{state_color, Layout};
use cbdem::render::{ColorBy, FrameStyle, Frames};
use cbdem::scene::Scene;
use common::{adapter, Outcome};

fn main() {
    common::run(trials![
        cpu_discs_show_each_element_s_state_colour_at_its_centre,
        a_cpu_frame_differs_from_the_gpu_frame_only_at_disc_edges,
        with_no_adapter_a_run_writes_every_picture,
        a_run_s_cpu_pictures_differ_from_its_lavapipe_pictures_only_at_disc_edges,
        renderer_gpu_with_no_adapter_is_refused_before_the_run,
        the_stress_bar_marks_elements_above_its_top,
    ]);
}

/// A 6 × 8 lattice with a seed, a few elements compacted once and twice, and a broken bond.
fn small() -> (Setup, Snapshot) {
    lattice(6, 8)
}

fn lattice(rows: usize, columns: usize) -> (Setup, Snapshot) {
    let text = format!("[lattice]\nrows = {rows}\ncolumns = {columns}\n[seeds]\nelements = [[2, 3]]\n[loading]\ncompressive_steps = 1\n");
    let setup = Setup::new(Scene::parse(&text, "small").unwrap(), false).unwrap();
    let model = setup.model::<f64>();
    let mut st = State::new(&model);
    for i in [1, 9, 17] {
        st.flags[i].compactions = 1;
    }
    st.flags[30].compactions = 2;
    st.bond_status[4] = cbdem::model::state::status::BROKEN_TENSION;
    let row = Row {
        compressive_step: 3,
        eps_yy: 1e-3,
        eps_xx: 0.0,
        sigma_yy: 1e6,
        sigma_xx: 0.0,
        compacted: 4,
        compactions: 5,
        broken_bonds: 1,
        kinetic: 0.0,
    };
    let snap = Snapshot::new(&setup, &st, &row);
    (setup, snap)
}

fn style(renderer: Renderer, color_by: ColorBy) -> FrameStyle {
    FrameStyle {
        width: 700,
        color_by,
        bonds: true,
        renderer,
        order_range: None,
    }
}

fn cpu_discs_show_each_element_s_state_colour_at_its_centre() -> Outcome {
    let (_, snap) = small();
    let frames = Frames::still(snap.extent_mm, style(Renderer::Cpu, ColorBy::State)).unwrap();
    assert_eq!(frames.renderer(), "cpu");
    assert!(frames.fallback.is_none(), "asked for, not fallen back to");
    let rgb = frames.image(&snap).unwrap();
    let layout = Layout::new(700, snap.extent_mm);
    assert_eq!(rgb.len() as u32, layout.width * layout.height * 3);
    for i in 0..snap.x.len() {
        let (px, py) = layout.px(snap.x[i] as f64, snap.y[i] as f64);
        let at = ((py as u32 * layout.width + px as u32) * 3) as usize;
        let want = state_color(snap.compactions[i], snap.seed[i]);
        assert_eq!([rgb[at], rgb[at + 1], rgb[at + 2]], want, "element {i}");
    }
    // Halfway between two touching elements of the bottom row: the dark rim, not white.
    let (x, y) = layout.px(((snap.x[0] + snap.x[1]) / 2.0) as f64, snap.y[0] as f64);
    let at = ((y as u32 * layout.width + x as u32) * 3) as usize;
    assert!(rgb[at] < 150, "rim between discs: {:?}", &rgb[at..at + 3]);
    Ok(())
}

/// Pixels of `a` and `b` (RGB images `width` wide) that differ, the largest channel
/// difference, and how many differing pixels lie off every edge of `b`: with no pixel of
/// another colour within two of it there (a rim 1.2 px wide can be two pixels from the disc's
/// outline).
fn difference(a: &[u8], b: &[u8], width: usize) -> (usize, u8, usize) {
    assert_eq!(a.len(), b.len(), "same size");
    let height = b.len() / 3 / width;
    let at = |x: usize, y: usize| &b[(y * width + x) * 3..(y * width + x) * 3 + 3];
    let (mut n, mut most, mut off_edge) = (0, 0, 0);
    for (k, (p, q)) in a.chunks(3).zip(b.chunks(3)).enumerate() {
        let d = p.iter().zip(q).map(|(x, y)| x.abs_diff(*y)).max().unwrap();
        if d == 0 {
            continue;
        }
        n += 1;
        most = most.max(d);
        let (x, y) = (k % width, k / width);
        let edge = (y.saturating_sub(2)..=(y + 2).min(height - 1))
            .flat_map(|v| (x.saturating_sub(2)..=(x + 2).min(width - 1)).map(move |u| (u, v)))
            .any(|(u, v)| at(u, v) != q);
        off_edge += usize::from(!edge);
    }
    (n, most, off_edge)
}

/// Asserts that CPU picture `a` differs from GPU picture `b` (RGB, `width` wide) in under
/// `most_share` of its pixels, each within two pixels of an edge of `b`.
fn only_edges_differ(what: &str, a: &[u8], b: &[u8], width: usize, most_share: f64) {
    let (n, most, off_edge) = difference(a, b, width);
    let pixels = a.len() / 3;
    let share = n as f64 / pixels as f64;
    eprintln!(
        "{what}: {n} of {pixels} pixels differ ({:.4} %), by at most {most}, {off_edge} off an edge",
        100.0 * share
    );
    assert!(
        share < most_share,
        "{what}: {n} pixels ({:.3} %) differ",
        100.0 * share
    );
    assert_eq!(off_edge, 0, "{what}: pixels differ off every edge");
}

fn a_cpu_frame_differs_from_the_gpu_frame_only_at_disc_edges() -> Outcome {
    adapter()?;
    let (_, snap) = small();
    for color_by in [ColorBy::State, ColorBy::Stress] {
        let cpu = Frames::still(snap.extent_mm, style(Renderer::Cpu, color_by)).unwrap();
        let gpu = Frames::still(snap.extent_mm, style(Renderer::Gpu, color_by)).unwrap();
        assert_eq!(gpu.renderer(), "gpu");
        let (a, b) = (cpu.image(&snap).unwrap(), gpu.image(&snap).unwrap());
        // Measured on lavapipe: 0.28 % (state) and 0.20 % (stress) of the pixels, all of
        // them on an edge of the GPU frame (a disc's or its rim's).
        let what = format!("{color_by:?}");
        only_edges_differ(&what, &a, &b, cpu.size().0 as usize, 0.03);
    }
    Ok(())
}

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_cbdem")
}

fn scene() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/small_k2.toml")
}

/// The README's run, 2000 compressive steps with a frame every 500, into `dir`; its stderr.
fn run(dir: &Path, hide_adapters: bool, renderer: &str) -> String {
    std::fs::remove_dir_all(dir).ok();
    let mut cmd = Command::new(bin());
    cmd.arg("run").arg(scene());
    cmd.args(["--steps", "2000", "--frames-every", "500", "--quiet"]);
    cmd.args(["--renderer", renderer, "--checkpoint-every", "0", "--out"]);
    cmd.arg(dir);
    if hide_adapters {
        // No Metal on Linux: the instance finds no adapter at all.
        cmd.env("WGPU_BACKEND", "metal")
            .env_remove("WGPU_ADAPTER_NAME");
    }
    let out = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "the run failed: {stderr}");
    stderr
}

/// The run with every adapter hidden, once per test binary: its folder and stderr.
fn hidden_run() -> &'static (PathBuf, String) {
    static RUN: OnceLock<(PathBuf, String)> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("cbdem-cpu-pictures-{}", std::process::id()));
        let stderr = run(&dir, true, "auto");
        (dir, stderr)
    })
}

const PICTURES: [&str; 7] = [
    "frames/000500.png",
    "frames/001000.png",
    "frames/001500.png",
    "frames/002000.png",
    "final_order.png",
    "final_analysis.png",
    "stress_strain.png",
];

fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// The frames of a GIF.
fn gif_frames(path: &Path) -> usize {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::Indexed);
    let mut d = options
        .read_info(std::fs::File::open(path).unwrap())
        .unwrap();
    let mut n = 0;
    while d.read_next_frame().unwrap().is_some() {
        n += 1;
    }
    n
}

fn with_no_adapter_a_run_writes_every_picture() -> Outcome {
    let (dir, stderr) = hidden_run();
    assert!(
        stderr.contains("pictures drawn on the CPU"),
        "the fallback is reported: {stderr}"
    );
    for p in PICTURES {
        let (w, h, rgb) = read_png(&dir.join(p));
        assert!(w >= 400 && h >= 300, "{p}: {w}×{h}");
        // Drawn, not blank: more than one colour.
        assert!(rgb.chunks(3).any(|c| c != &rgb[..3]), "{p} is one colour");
    }
    assert_eq!(
        gif_frames(&dir.join("band.gif")),
        4,
        "one movie frame per frame"
    );
    Ok(())
}

fn a_run_s_cpu_pictures_differ_from_its_lavapipe_pictures_only_at_disc_edges() -> Outcome {
    adapter()?;
    let (cpu_dir, _) = hidden_run();
    let gpu_dir = std::env::temp_dir().join(format!("cbdem-gpu-pictures-{}", std::process::id()));
    run(&gpu_dir, false, "gpu");
    for p in PICTURES {
        let (w, h, a) = read_png(&cpu_dir.join(p));
        let (w2, h2, b) = read_png(&gpu_dir.join(p));
        assert_eq!((w, h), (w2, h2), "{p}");
        // Measured on lavapipe: 0.44 to 0.49 % of the pixels of a frame and the final
        // pictures, none of stress_strain.png (no discs), all of them on an edge.
        only_edges_differ(p, &a, &b, w as usize, 0.05);
    }
    std::fs::remove_dir_all(&gpu_dir).ok();
    Ok(())
}

fn renderer_gpu_with_no_adapter_is_refused_before_the_run() -> Outcome {
    let dir = std::env::temp_dir().join(format!("cbdem-gpu-only-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let out = Command::new(bin())
        .arg("run")
        .arg(scene())
        .args([
            "--steps",
            "20",
            "--frames-every",
            "10",
            "--quiet",
            "--renderer",
            "gpu",
            "--out",
        ])
        .arg(&dir)
        .env("WGPU_BACKEND", "metal")
        .env_remove("WGPU_ADAPTER_NAME")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "refused: {stderr}");
    assert!(
        stderr.contains("--renderer") && stderr.contains("auto or cpu"),
        "the missing adapter is reported with the way out: {stderr}"
    );
    // Refused before the folder is touched.
    assert!(!dir.join("stress_strain.csv").exists() && !dir.join("summary.json").exists());
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}

/// The stress bar ends at the 98th percentile: with one element far above it a triangle in the
/// bar's top colour follows the bar's end; with none above, white. (120 elements: the 98th
/// percentile of fewer than 50 is the largest.)
fn the_stress_bar_marks_elements_above_its_top() -> Outcome {
    let (_, mut snap) = lattice(10, 12);
    for (i, v) in snap.stress_yy.iter_mut().enumerate() {
        *v = 1.0 + i as f32 * 0.01;
    }
    // Evenly spread, the largest is at the 98th percentile: nothing to clip.
    let n = snap.stress_yy.len();
    snap.stress_yy[n - 1] = snap.stress_yy[n * 98 / 100];
    snap.stress_yy[n - 2] = snap.stress_yy[n * 98 / 100];
    let frames = Frames::still(snap.extent_mm, style(Renderer::Cpu, ColorBy::Stress)).unwrap();
    let l = frames.layout();
    // Just past the bar's end (margin 40 + 400 px at 1600), halfway down the bar (24 px).
    let (x, y) = (
        ((40.0 + 400.0 + 6.0) * l.scale) as u32,
        (l.height as f64 - 100.0 * l.scale + (45.0 + 12.0) * l.scale) as u32,
    );
    let at = |rgb: &[u8]| {
        let k = ((y * l.width + x) * 3) as usize;
        [rgb[k], rgb[k + 1], rgb[k + 2]]
    };
    let even = at(&frames.image(&snap).unwrap());
    assert_eq!(even, [255, 255, 255], "nothing clipped: no triangle");
    let n = snap.stress_yy.len();
    snap.stress_yy[n - 1] = 50.0;
    snap.stress_yy[n - 2] = 40.0;
    let clipped = at(&frames.image(&snap).unwrap());
    // Viridis' top is yellow: red and green high, blue low.
    assert!(
        clipped[0] > 180 && clipped[1] > 180 && clipped[2] < 120,
        "the triangle in the bar's top colour: {clipped:?}"
    );
    Ok(())
}
