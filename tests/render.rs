//! Headless frames on the adapter (lavapipe in CI): state colours at element centres, PNG size, plot.
//!
//! With `CI` set, a missing adapter fails the frame tests; elsewhere they are reported ignored,
//! with the reason (libtest-mimic harness, tests/common).

#[macro_use]
mod common;

use cbdem::measure::Row;
use cbdem::render::frame::{state_color, Layout, INTACT_COLOR, ONCE, SEED, TWICE};
use cbdem::render::{ColorBy, FrameStyle, Frames};
use cbdem::scene::Scene;
use cbdem::setup::Setup;
use cbdem::snapshot::Snapshot;
use cbdem::state::State;
use common::{adapter, NoAdapter, Outcome};

fn main() {
    common::run(trials![
        element_centres_show_their_state_colour_and_the_png_has_the_requested_size,
        stress_colouring_and_bonds_render,
        frames_on_the_gpu_engine_s_device_are_the_frames_of_their_own,
        the_stress_strain_plot_is_written,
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
    st.bond_status[0] = cbdem::state::status::BROKEN_TENSION;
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
    let (_, snap) = tiny();
    let dir = std::env::temp_dir().join(format!("cbdem-render-s-{}", std::process::id()));
    let style = FrameStyle {
        width: 640,
        color_by: ColorBy::Stress,
        bonds: true,
    };
    let f = frames(&dir, snap.extent_mm, style)?;
    let rgb = f.image(&snap).unwrap();
    // Unloaded elements have σyy = 0: the bottom of the colour map (viridis: dark purple).
    let layout = Layout::new(640, snap.extent_mm);
    let (px, py) = layout.px(snap.x[5] as f64, snap.y[5] as f64);
    let at = ((py as u32 * layout.width + px as u32) * 3) as usize;
    assert!(
        rgb[at + 2] > rgb[at + 1] && rgb[at] < 100,
        "σyy = 0 colour {:?}",
        &rgb[at..at + 3]
    );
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
    };
    let own_dir = std::env::temp_dir().join(format!("cbdem-render-own-{}", std::process::id()));
    let shared_dir =
        std::env::temp_dir().join(format!("cbdem-render-shared-{}", std::process::id()));
    let own = frames(&own_dir, snap.extent_mm, style)?;
    let on_engine = Frames::sharing(Some(shared), &shared_dir, snap.extent_mm, style, false)
        .expect("frames on the engine's device");
    assert!(own.image(&snap).unwrap() == on_engine.image(&snap).unwrap());
    for d in [own_dir, shared_dir] {
        std::fs::remove_dir_all(&d).ok();
    }
    Ok(())
}

fn the_stress_strain_plot_is_written() -> Outcome {
    let rows: Vec<Row> = (1..=50)
        .map(|k| Row {
            compressive_step: k,
            eps_yy: k as f64 * 1e-4,
            eps_xx: 0.0,
            sigma_yy: k as f64 * 1e5,
            sigma_xx: k as f64 * 3e4,
            compacted: (k / 10) as usize,
            compactions: k / 10,
            broken_bonds: 0,
            kinetic: 0.0,
        })
        .collect();
    let path = std::env::temp_dir().join(format!("cbdem-plot-{}.png", std::process::id()));
    cbdem::render::plot::stress_strain_png(&path, "test", &rows, Some((3e-3, 3e6))).unwrap();
    let reader = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()))
        .read_info()
        .unwrap();
    assert_eq!((reader.info().width, reader.info().height), (1200, 800));
    std::fs::remove_file(&path).ok();
    Ok(())
}
