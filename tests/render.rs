//! Headless frames on the adapter (lavapipe in CI): state colours at element centres, PNG size, plot.
//!
//! With `CI` set, a missing adapter fails the frame tests; elsewhere they are reported ignored,
//! with the reason (libtest-mimic harness, tests/common).

#[macro_use]
mod common;

use cbdem::model::measure::Row;
use cbdem::model::setup::Setup;
use cbdem::model::snapshot::Snapshot;
use cbdem::model::state::State;
use cbdem::render::frame::{state_color, Layout, INTACT_COLOR, ONCE, SEED, TWICE};
use cbdem::render::{ColorBy, FrameStyle, Frames};
use cbdem::scene::Scene;
use common::{adapter, NoAdapter, Outcome};

fn main() {
    common::run(trials![
        element_centres_show_their_state_colour_and_the_png_has_the_requested_size,
        stress_colouring_and_bonds_render,
        frames_on_the_gpu_engine_s_device_are_the_frames_of_their_own,
        the_stress_strain_plot_is_written,
        a_frame_past_the_adapters_texture_limit_is_refused_by_name,
    ]);
}

fn tiny() -> (Setup, Snapshot) {
    let text = "[lattice]\nrows = 3\ncolumns = 4\n[seeds]\nelements = [[1, 1]]\n[loading]\ncompressive_steps = 1\n";
    let setup = Setup::new(Scene::parse(text, "tiny").unwrap(), false).unwrap();
    let model = setup.model::<f64>();
    let mut st = State::new(&model);
    st.flags[1].compactions = 1;
    st.flags[2].compactions = 2;
    st.flags[3].compactions = 2; // > max is drawn as "twice"
    st.bond_status[0] = cbdem::model::state::status::BROKEN_TENSION;
    let row = Row {
        compressive_step: 7,
        eps_yy: 1e-3,
        eps_xx: 0.0,
        sigma_yy: 1e6,
        sigma_xx: 0.0,
        compacted: 3,
        compactions: 5,
        broken_bonds: 1,
        kinetic: 0.0,
    };
    let snap = Snapshot::new(&setup, &st.clone(), &row);
    (setup, snap)
}

/// Frames on the default adapter: `Err` where no adapter opened (the trial is ignored, or
/// fails where `CI` is set); a panic where one did and the renderer still could not start.
fn frames(dir: &std::path::Path, extent: [f64; 2], style: FrameStyle) -> Result<Frames, NoAdapter> {
    adapter()?;
    // On the GPU even where it is a software one (which `auto` leaves for the CPU).
    let style = FrameStyle {
        renderer: cbdem::base::style::Renderer::Gpu,
        ..style
    };
    Ok(Frames::new(dir, extent, style, true)
        .unwrap_or_else(|e| panic!("the adapter opened but frames cannot be rendered: {e}")))
}

fn element_centres_show_their_state_colour_and_the_png_has_the_requested_size() -> Outcome {
    let (setup, snap) = tiny();
    let dir = std::env::temp_dir().join(format!("cbdem-render-{}", std::process::id()));
    let style = FrameStyle {
        width: 800,
        color_by: ColorBy::State,
        bonds: false,
        ..FrameStyle::default()
    };
    let mut f = frames(&dir, snap.extent_mm, style)?;
    let layout = Layout::new(800, snap.extent_mm);
    let rgb = f.image(&snap).unwrap();
    assert_eq!(rgb.len() as u32, layout.width * layout.height * 3);
    let seed = setup.lattice.index(1, 1);
    let mut seen = std::collections::BTreeSet::new();
    for i in 0..snap.x.len() {
        let (px, py) = layout.px(snap.x[i] as f64, snap.y[i] as f64);
        let at = ((py as u32 * layout.width + px as u32) * 3) as usize;
        let got = [rgb[at], rgb[at + 1], rgb[at + 2]];
        let want = state_color(snap.compactions[i], snap.seed[i]);
        assert_eq!(got, want, "element {i} at ({px:.0}, {py:.0})");
        seen.insert(want);
    }
    assert!(snap.seed[seed]);
    for c in [INTACT_COLOR, ONCE, TWICE, SEED] {
        assert!(seen.contains(&c), "state colour {c:?} not drawn");
    }
    // Between two touching elements of the bottom row lies the dark rim, not background.
    let (x0, y0) = layout.px(((snap.x[0] + snap.x[1]) / 2.0) as f64, snap.y[0] as f64);
    let at = ((y0 as u32 * layout.width + x0 as u32) * 3) as usize;
    assert!(rgb[at] < 150, "rim between discs: {:?}", &rgb[at..at + 3]);
    let path = f.frame(&snap).unwrap();
    f.finish().unwrap();
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
    let reader = decoder.read_info().unwrap();
    let info = reader.info();
    assert_eq!((info.width, info.height), (layout.width, layout.height));
    assert_eq!(path.file_name().unwrap(), "000007.png");
    assert!(std::fs::metadata(dir.join("band.gif")).unwrap().len() > 100);
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}

fn stress_colouring_and_bonds_render() -> Outcome {
    use plotters::style::colors::colormaps::{ColorMap, ViridisRGB};
    let (setup, mut snap) = tiny();
    // A gradient, 0 to 11 MPa in element order: the colour bar's top is the 98th percentile,
    // element 11's σ, so every element has a colour of its own along the map.
    let n = snap.x.len();
    snap.stress_yy = (0..n).map(|i| i as f32).collect();
    let hi = (n - 1) as f32;
    let dir = std::env::temp_dir().join(format!("cbdem-render-s-{}", std::process::id()));
    let style = |bonds| FrameStyle {
        width: 640,
        color_by: ColorBy::Stress,
        bonds,
        ..FrameStyle::default()
    };
    let with = frames(&dir, snap.extent_mm, style(true))?
        .image(&snap)
        .unwrap();
    let without = frames(&dir, snap.extent_mm, style(false))?
        .image(&snap)
        .unwrap();
    let layout = Layout::new(640, snap.extent_mm);
    let at = |x: f64, y: f64| {
        let (px, py) = layout.px(x, y);
        ((py.round() as u32 * layout.width + px.round() as u32) * 3) as usize
    };
    let centre = |rgb: &[u8], i: usize| {
        let a = at(snap.x[i] as f64, snap.y[i] as f64);
        [rgb[a], rgb[a + 1], rgb[a + 2]]
    };
    // Each centre has the viridis colour of its own σ; viridis brightens monotonically (its
    // green rises from 1 to 231), so a higher σ is a greener disc, dark purple to yellow.
    for i in 0..n {
        let c = ViridisRGB.get_color_normalized(snap.stress_yy[i], 0.0, hi);
        assert_eq!(
            centre(&with, i),
            [c.0, c.1, c.2],
            "element {i}, σyy {i} MPa"
        );
        if i > 0 {
            assert!(
                centre(&with, i)[1] > centre(&with, i - 1)[1],
                "σyy {i} MPa is drawn no brighter than {} MPa: {:?} and {:?}",
                i - 1,
                centre(&with, i),
                centre(&with, i - 1)
            );
        }
    }
    let (cold, hot) = (centre(&with, 0), centre(&with, n - 1));
    assert!(cold[2] > cold[1] && cold[0] < 100, "σyy = 0: {cold:?}");
    assert!(
        hot[0] > 200 && hot[1] > 200 && hot[2] < 100,
        "σyy top: {hot:?}"
    );
    // The broken bond is a black stroke across its elements' centre line; an intact bond has
    // none, so there the frames with and without bonds agree.
    let [i, j] = snap.broken[0].map(|k| k as usize);
    let along = |i: usize, j: usize, t: f32| {
        let p = |v: &[f32]| (v[i] + t * (v[j] - v[i])) as f64;
        at(p(&snap.x), p(&snap.y))
    };
    for t in [0.4, 0.5, 0.6] {
        let a = along(i, j, t);
        assert!(
            with[a..a + 3].iter().all(|&c| c < 30),
            "broken bond {i}–{j} at {t}: {:?}",
            &with[a..a + 3]
        );
        assert!(
            without[a..a + 3] != with[a..a + 3],
            "broken bond {i}–{j} at {t} without bonds: {:?}",
            &without[a..a + 3]
        );
    }
    let intact = setup
        .lattice
        .bonds
        .iter()
        .map(|b| b.map(|k| k as usize))
        .find(|b| !snap.broken.iter().any(|k| k.map(|k| k as usize) == *b))
        .unwrap();
    let a = along(intact[0], intact[1], 0.4);
    assert_eq!(
        &with[a..a + 3],
        &without[a..a + 3],
        "intact bond {intact:?}"
    );
    assert_eq!(snap.broken.len(), 1);
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}

fn frames_on_the_gpu_engine_s_device_are_the_frames_of_their_own() -> Outcome {
    use cbdem::engine::Engine;
    let (setup, snap) = tiny();
    let engine = common::gpu(&setup)?;
    let shared = engine.gpu_context().expect("a GPU engine has a device");
    assert!(std::sync::Arc::ptr_eq(&shared, engine.context()));
    let style = FrameStyle {
        width: 400,
        color_by: ColorBy::State,
        bonds: true,
        // Both on the GPU, even where it is a software one (which `auto` leaves for the CPU).
        renderer: cbdem::base::style::Renderer::Gpu,
        ..FrameStyle::default()
    };
    let own_dir = std::env::temp_dir().join(format!("cbdem-render-own-{}", std::process::id()));
    let shared_dir =
        std::env::temp_dir().join(format!("cbdem-render-shared-{}", std::process::id()));
    let own = frames(&own_dir, snap.extent_mm, style)?;
    let on_engine = Frames::on(shared, &shared_dir, snap.extent_mm, style, false)
        .expect("frames on the engine's device");
    assert!(own.image(&snap).unwrap() == on_engine.image(&snap).unwrap());
    for d in [own_dir, shared_dir] {
        std::fs::remove_dir_all(&d).ok();
    }
    Ok(())
}

/// An RGB image decoded from a PNG: width, height, pixels.
fn decode(path: &std::path::Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// The pixels of exactly colour `c`, as (x, y).
fn pixels_of(img: &(u32, u32, Vec<u8>), c: [u8; 3]) -> Vec<(u32, u32)> {
    img.2
        .chunks(3)
        .enumerate()
        .filter(|(_, p)| *p == c)
        .map(|(k, _)| (k as u32 % img.0, k as u32 / img.0))
        .collect()
}

/// Issue 32: a frame taller than the adapter's largest texture (a 200 × 16 lattice at 1600 px
/// wide is 16638 px tall; lavapipe and llvmpipe take 16384) panicked inside wgpu. The GPU
/// renderer now refuses it by name and `auto` draws it on the CPU.
fn a_frame_past_the_adapters_texture_limit_is_refused_by_name() -> Outcome {
    adapter()?;
    let gpu = std::sync::Arc::new(cbdem::gpu::GpuContext::new(None).unwrap());
    let max = gpu.device.limits().max_texture_dimension_2d;
    let err = match cbdem::render::discs::DiscRenderer::on(gpu.clone(), 1600, max + 1) {
        Ok(_) => panic!("a {}-px frame opened on a {max}-px adapter", max + 1),
        Err(e) => e.to_string(),
    };
    assert!(
        err.contains("--renderer cpu") && err.contains(&max.to_string()),
        "{err}"
    );
    assert!(cbdem::render::discs::DiscRenderer::on(gpu, 1600, 1000).is_ok());
    let (r, why) = cbdem::render::rasteriser::Rasteriser::choose(
        cbdem::base::style::Renderer::Auto,
        1600,
        max + 1,
        cbdem::render::discs::DiscRenderer::new,
    )
    .unwrap();
    assert_eq!(r.kind(), "cpu");
    // On a hardware adapter `auto` says why it drew on the CPU (a software one is left for
    // the CPU without a word).
    if let Some(why) = why {
        assert!(why.contains("does not fit"), "{why}");
    }
    Ok(())
}

fn the_stress_strain_plot_is_written() -> Outcome {
    // σyy rises linearly to 5 MPa, σxx is 0.3 of it. No compactions: their curve, scaled to
    // its own axis, would end on σyy's end and hide it; at 0 it lies on the x axis.
    let rows: Vec<Row> = (1..=50)
        .map(|k| Row {
            compressive_step: k,
            eps_yy: k as f64 * 1e-4,
            eps_xx: 0.0,
            sigma_yy: k as f64 * 1e5,
            sigma_xx: k as f64 * 3e4,
            compacted: 0,
            compactions: 0,
            broken_bonds: 0,
            kinetic: 0.0,
        })
        .collect();
    let path = std::env::temp_dir().join(format!("cbdem-plot-{}.png", std::process::id()));
    let plot = |central| {
        let marks = cbdem::render::plot::Marks {
            central,
            ..Default::default()
        };
        cbdem::render::plot::stress_strain_png(&path, "test", &rows, &marks).unwrap();
        decode(&path)
    };
    let bare = plot(None);
    // The onset, (εyy 0.3 %, σyy 3 MPa), lies on the σyy line (row 30).
    let marked = plot(Some((3e-3, 3e6)));
    std::fs::remove_file(&path).ok();
    assert_eq!((bare.0, bare.1), (1200, 800));
    let (blue, green) = ([30, 80, 200], [20, 140, 60]);
    // Below the legend (upper left): the lowest σyy pixel is the curve's start at the left,
    // the rightmost its end at the top right; pixel y grows downwards.
    let curve = pixels_of(&bare, blue);
    let low = *curve.iter().max_by_key(|p| (p.1, u32::MAX - p.0)).unwrap();
    let end = *curve.iter().max_by_key(|p| (p.0, u32::MAX - p.1)).unwrap();
    println!("σyy from {low:?} to {end:?}");
    assert!(
        low.0 < 200 && end.0 > 1000 && end.1 < 200 && low.1 > 650,
        "σyy rises from the lower left to the upper right: {low:?} to {end:?}"
    );
    // The curve's pixel scale from its two ends (0.1 and 5 MPa): σxx ends at 1.5 MPa.
    let px_per_mpa = (low.1 as f64 - end.1 as f64) / 4.9;
    let axis = end.1 as f64 + 5.0 * px_per_mpa;
    let green_end = *pixels_of(&bare, green)
        .iter()
        .max_by_key(|p| (p.0, u32::MAX - p.1))
        .unwrap();
    let want = axis - 1.5 * px_per_mpa;
    println!("σxx ends at {green_end:?}, expected y {want:.1}");
    assert!(
        (green_end.1 as f64 - want).abs() < 4.0 && green_end.0.abs_diff(end.0) < 4,
        "σxx ends at {green_end:?}, not at 1.5 MPa (y {want:.1}) under σyy's end {end:?}"
    );
    // The onset: a black dot on the σyy line at row 30 ((0.3 − 0.01) / 0.49 of the way from
    // its first point, εyy 0.01 %, to its last, 0.5 %), and a black line down to the axis.
    let f = (0.3 - 0.01) / 0.49;
    let dot = (
        low.0 as f64 + f * (end.0 as f64 - low.0 as f64),
        low.1 as f64 + f * (end.1 as f64 - low.1 as f64),
    );
    // Within 2 px of (x, y) along the row: the ends fix the scale to about a pixel.
    let black = |img: &(u32, u32, Vec<u8>), x: f64, y: f64| {
        (-2..=2).any(|dx| {
            let a = ((y.round() as u32 * img.0 + (x.round() as i64 + dx) as u32) * 3) as usize;
            img.2[a..a + 3].iter().all(|&c| c < 40)
        })
    };
    println!("onset dot expected at {dot:?}");
    for (x, y, what) in [
        (dot.0, dot.1, "the dot's centre"),
        (dot.0 + 4.0, dot.1, "the dot's right"),
        (dot.0, (dot.1 + axis) / 2.0, "the line below it"),
    ] {
        assert!(
            black(&marked, x, y),
            "onset: {what} ({x:.0}, {y:.0}) is not black"
        );
        assert!(
            !black(&bare, x, y),
            "no onset: {what} ({x:.0}, {y:.0}) is black"
        );
    }
    Ok(())
}
