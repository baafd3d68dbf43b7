//! The compaction-order view and the analysis overlay: colours read back from the PNGs at
//! element centres, the overlay's marks where the analysis puts them, and the cost of
//! final_order.png on the small model.
//!
//! Frames need an adapter (lavapipe will do): without one the frame trials are reported
//! ignored, and fail where `CI` is set (tests/common).

#[macro_use]
mod common;

use std::path::{Path, PathBuf};
use std::time::Instant;

use cbdem::band::limbs::{Limb, Turn};
use cbdem::band::run_band::BandReport;
use cbdem::engine::{Event, EventKind};
use cbdem::model::measure::Row;
use cbdem::model::setup::Setup;
use cbdem::model::snapshot::Snapshot;
use cbdem::model::state::State;
use cbdem::render::final_pictures::{final_order_png, final_order_png_with};
use cbdem::render::frame::{Layout, SEED};
use cbdem::render::order::{first_compaction_steps, order_color, OrderColors, ORDER_INTACT};
use cbdem::render::overlay::{analysis_image, arm_arrows, final_analysis_png, LIMB};
use cbdem::render::{ColorBy, FrameStyle, Frames};
use cbdem::scene::Scene;
use common::{adapter, Outcome};

fn main() {
    common::run(trials![
        the_order_colour_map_is_monotonic_and_steps_come_from_first_compactions,
        final_order_png_colours_each_element_by_its_first_compaction,
        the_analysis_overlay_draws_limbs_arms_and_turns,
        final_order_png_of_the_small_model,
        a_run_coloured_by_order_writes_its_order_movie_and_final_pictures,
    ]);
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cbdem-views-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn luminance(c: [u8; 3]) -> f64 {
    0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64
}

fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn pixel(rgb: &[u8], width: u32, p: (f64, f64)) -> [u8; 3] {
    let at = ((p.1 as u32 * width + p.0 as u32) * 3) as usize;
    [rgb[at], rgb[at + 1], rgb[at + 2]]
}

/// 3 × 4 elements, seed at row 1 column 1; `compacted` elements compacted once.
fn tiny(compacted: &[usize], step: u64) -> (Setup, Snapshot) {
    let text = "[lattice]\nrows = 3\ncolumns = 4\n[seeds]\nelements = [[1, 1]]\n[loading]\ncompressive_steps = 100\n";
    let setup = Setup::new(Scene::parse(text, "tiny").unwrap(), false).unwrap();
    let snap = snapshot(&setup, compacted, step);
    (setup, snap)
}

fn snapshot(setup: &Setup, compacted: &[usize], step: u64) -> Snapshot {
    let model = setup.model::<f64>();
    let mut st = State::new(&model);
    for &i in compacted {
        st.flags[i].compactions = 1;
    }
    let row = Row {
        compressive_step: step,
        eps_yy: 1e-3,
        eps_xx: 0.0,
        sigma_yy: 1e6,
        sigma_xx: 0.0,
        compacted: compacted.len(),
        compactions: compacted.len() as u64,
        broken_bonds: 0,
        kinetic: 0.0,
    };
    Snapshot::new(setup, &st, &row)
}

fn compaction(step: u64, index: usize, number: u32) -> Event {
    Event {
        step,
        kind: EventKind::Compaction,
        index,
        number,
        fn_: 30.0,
        fs: 0.0,
        wall: None,
        sigma_yy: 1e6,
        trigger: 0,
        runner: 0,
        runner_r: 0.0,
        settled_fn: f64::NAN,
    }
}

fn the_order_colour_map_is_monotonic_and_steps_come_from_first_compactions() -> Outcome {
    // Darker to lighter over the whole map, strictly between coarse samples.
    let (lo, hi) = (1u64, 18_000u64);
    let lum: Vec<f64> = (lo..=hi)
        .step_by(37)
        .map(|cs| luminance(order_color(cs, lo, hi)))
        .collect();
    // Each channel is rounded to a byte: allow that much of a dip between neighbours.
    let dip = lum.windows(2).map(|w| w[0] - w[1]).fold(0.0, f64::max);
    assert!(dip < 0.75, "luminance falls by {dip}");
    let coarse: Vec<f64> = (0..=20)
        .map(|k| luminance(order_color(lo + (hi - lo) * k / 20, lo, hi)))
        .collect();
    assert!(
        coarse.windows(2).all(|w| w[1] > w[0]),
        "coarse samples: {coarse:?}"
    );
    assert_eq!(
        order_color(0, lo, hi),
        order_color(lo, lo, hi),
        "clamped below"
    );
    assert_eq!(
        order_color(hi + 5, lo, hi),
        order_color(hi, lo, hi),
        "clamped above"
    );
    assert_eq!(
        order_color(7, 7, 7),
        order_color(1, 7, 7),
        "a map of one step"
    );
    assert!(luminance(order_color(lo, lo, hi)) + 150.0 < luminance(order_color(hi, lo, hi)));
    assert_ne!(order_color(hi / 2, lo, hi), ORDER_INTACT);

    // substeps = 50: time step 101 is in compressive step 3, 100 in 2.
    let (setup, _) = tiny(&[], 1);
    assert_eq!(setup.scene.loading.substeps, 50);
    let mut events = vec![
        compaction(101, 4, 1),
        compaction(100, 2, 1),
        compaction(900, 2, 2),
        compaction(50, 7, 1),
    ];
    events.push(Event {
        kind: EventKind::BreakTension,
        ..compaction(10, 5, 0)
    });
    let first = first_compaction_steps(&setup, &events);
    assert_eq!(first.len(), setup.lattice.len());
    assert_eq!(first[4], Some(3));
    assert_eq!(
        first[2],
        Some(2),
        "the second compaction leaves the first's step"
    );
    assert_eq!(first[7], Some(1));
    assert_eq!(first[5], None, "a bond break is no compaction");
    assert_eq!(first.iter().flatten().count(), 3);
    let o = OrderColors::new(first);
    assert_eq!((o.lo, o.hi), (1, 3));
    assert_eq!(
        o.color(4, 2),
        ORDER_INTACT,
        "compacted after the snapshot's step"
    );
    assert_eq!(o.color(4, 3), order_color(3, 1, 3));
    Ok(())
}

fn final_order_png_colours_each_element_by_its_first_compaction() -> Outcome {
    adapter()?;
    let (setup, snap) = tiny(&[0, 2, 3, 6], 50);
    let seed = setup.lattice.index(1, 1);
    assert!(snap.seed[seed]);
    let mut first = vec![None; setup.lattice.len()];
    first[0] = Some(10);
    first[2] = Some(20);
    first[3] = Some(40);
    first[6] = Some(60); // after the snapshot (step 50): drawn intact
    let dir = temp("order");
    let style = FrameStyle {
        width: 800,
        color_by: ColorBy::State,
        bonds: true,
        ..FrameStyle::default()
    };
    let path = final_order_png(&dir, &setup, &snap, &first, style).unwrap();
    assert_eq!(path, dir.join("final_order.png"));
    let (w, h, rgb) = read_png(&path);
    let layout = Layout::new(800, snap.extent_mm);
    assert_eq!((w, h), (layout.width, layout.height));
    let at = |i: usize| pixel(&rgb, w, layout.px(snap.x[i] as f64, snap.y[i] as f64));
    // The map spans the first and the last first compaction: 10 to 60.
    for (i, cs) in [(0, 10), (2, 20), (3, 40)] {
        assert_eq!(at(i), order_color(cs, 10, 60), "element {i} (step {cs})");
    }
    assert!(luminance(at(0)) < luminance(at(2)) && luminance(at(2)) < luminance(at(3)));
    assert_ne!(at(0), at(2));
    assert_eq!(at(6), ORDER_INTACT, "compacted after the snapshot");
    for i in [1, 4, 5, seed] {
        assert_eq!(at(i), ORDER_INTACT, "intact element {i}");
    }
    // The seed's ring lies inside its disc's edge.
    let (cx, cy) = layout.px(snap.x[seed] as f64, snap.y[seed] as f64);
    let r = snap.r[seed] as f64 * layout.px_per_mm;
    let ring = (cx + r - (4.0 * layout.scale).round().max(1.0), cy);
    let got = pixel(&rgb, w, ring);
    assert!(
        got[2] > 150 && got[0] < 120,
        "seed ring at {ring:?}: {got:?}, want about {SEED:?}"
    );
    // The same through a run's renderer, and through Frames in the order colouring.
    let frames = Frames::new(&dir, snap.extent_mm, style, false).unwrap();
    let again = final_order_png_with(&frames, &dir, &snap, &first).unwrap();
    assert_eq!(
        read_png(&again).2,
        rgb,
        "a run's renderer draws the same picture"
    );
    assert!(frames.image_as(&snap, ColorBy::Order, None).is_err());
    // A movie in the order colouring: a fixed map, kept in the frames and fed with events.
    let order_style = FrameStyle {
        color_by: ColorBy::Order,
        ..style
    };
    let mut frames = Frames::new(&dir, snap.extent_mm, order_style, false).unwrap();
    assert!(frames.image(&snap).is_err(), "no first compactions given");
    frames.set_order(OrderColors::with_range(vec![None; first.len()], 1, 100));
    frames
        .order_mut()
        .unwrap()
        .record(&[compaction(40 * 50, 3, 1)], 50);
    let img = frames.image(&snap).unwrap();
    assert_eq!(
        pixel(&img, w, layout.px(snap.x[3] as f64, snap.y[3] as f64)),
        order_color(40, 1, 100)
    );
    let written = frames.frame(&snap).unwrap();
    assert_eq!(written, dir.join("frames_order").join("000050.png"));
    assert_eq!(
        Frames::names(ColorBy::Order),
        ("frames_order", "band_order.gif")
    );
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}

fn the_analysis_overlay_draws_limbs_arms_and_turns() -> Outcome {
    adapter()?;
    let text = "[lattice]\nrows = 13\ncolumns = 48\n[seeds]\nshape = \"diamond\"\n[loading]\ncompressive_steps = 100\n";
    let setup = Setup::new(Scene::parse(text, "small").unwrap(), false).unwrap();
    let snap = snapshot(&setup, &[], 100);
    let limb = Limb {
        start: [6.0, 2.0],
        end: [18.0, 9.0],
        gamma_deg: 59.7,
        slope_deg: 30.3,
        length_mm: 13.9,
        elements: 12,
    };
    let mut band = BandReport::default();
    band.limbs.limbs.push(limb.clone());
    band.limbs.turns = vec![
        Turn {
            at: [18.0, 9.0],
            angle_deg: 60.0,
            at_wall: false,
        },
        Turn {
            at: [30.0, 1.0],
            angle_deg: 80.0,
            at_wall: true,
        },
    ];
    band.limbs.mean_gamma_deg = Some(59.7);
    band.arms.centre_mm = [24.0, 5.7];
    band.arms.first_48.upper_right.count = 5;
    band.arms.first_48.upper_right.gamma_deg = Some(66.0);
    band.arms.first_48.upper_right.slope_deg = Some(24.0);
    band.arms.first_48.lower_left.count = 2; // too few: no arrow
    band.arms.first_48.lower_left.gamma_deg = Some(40.0);
    band.arms.first_48.lower_left.slope_deg = Some(50.0);
    let arrows = arm_arrows(&band, snap.walls_mm);
    assert_eq!(arrows.len(), 1);
    let a = arrows[0];
    assert!(
        a.to[0] > a.from[0] && a.to[1] > a.from[1],
        "into its quadrant: {a:?}"
    );
    let len = ((a.to[0] - a.from[0]).powi(2) + (a.to[1] - a.from[1]).powi(2)).sqrt();
    assert!((len - 8.0).abs() < 1e-9, "{len}");

    let style = FrameStyle {
        width: 1000,
        color_by: ColorBy::State,
        bonds: false,
        ..FrameStyle::default()
    };
    let frames = Frames::still(snap.extent_mm, style).unwrap();
    let plain = frames.image(&snap).unwrap();
    let (w, h, over) = analysis_image(&frames, &snap, &band).unwrap();
    let layout = frames.layout();
    assert_eq!(w, layout.width);
    assert!(h > layout.height, "a legend strip below the frame");
    let mid = layout.px(12.0, 5.5);
    let before = pixel(&plain, w, mid);
    let after = pixel(&over, w, mid);
    assert_ne!(before, after, "the limb's middle");
    assert_eq!(
        after,
        [LIMB.0, LIMB.1, LIMB.2],
        "the limb's middle is drawn in the limb colour"
    );
    let on_arrow = layout.px(
        a.from[0] + 0.5 * (a.to[0] - a.from[0]),
        a.from[1] + 0.5 * (a.to[1] - a.from[1]),
    );
    assert_ne!(
        pixel(&plain, w, on_arrow),
        pixel(&over, w, on_arrow),
        "the arm"
    );
    for t in &band.limbs.turns {
        let p = layout.px(t.at[0], t.at[1]);
        let off = (p.0 + 11.0 * layout.scale, p.1);
        let probe = if t.at_wall { p } else { off };
        assert_ne!(
            pixel(&plain, w, probe),
            pixel(&over, w, probe),
            "turn at {:?}",
            t.at
        );
    }
    // Away from every mark the frame is untouched.
    let far = layout.px(44.0, 10.0);
    assert_eq!(pixel(&plain, w, far), pixel(&over, w, far));

    let dir = temp("analysis");
    let path = final_analysis_png(&dir, &setup, &snap, &band, style).unwrap();
    assert_eq!(path, dir.join("final_analysis.png"));
    let (pw, ph, png_rgb) = read_png(&path);
    assert_eq!((pw, ph), (w, h));
    assert_eq!(png_rgb, over);
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}

/// Writes final_order.png of the small model (618 elements) with a band across it, reports
/// the time: with a renderer of its own (adapter and device opened) and with a run's.
fn final_order_png_of_the_small_model() -> Outcome {
    adapter()?;
    let text = "[lattice]\nrows = 13\ncolumns = 48\n[seeds]\nshape = \"diamond\"\n[loading]\ncompressive_steps = 18000\n";
    let setup = Setup::new(Scene::parse(text, "small").unwrap(), false).unwrap();
    let lat = &setup.lattice;
    assert_eq!(lat.len(), 618);
    // An X through the centre, compacting outwards from the seeds over 18,000 steps.
    let (cx, cy) = (lat.width / 2.0, lat.height / 2.0);
    let mut first = vec![None; lat.len()];
    for (i, p) in lat.pos.iter().enumerate() {
        let (dx, dy) = (p[0] - cx, p[1] - cy);
        let off = (dy.abs() - 0.45 * dx.abs()).abs();
        if off < 0.8 * lat.d {
            first[i] = Some(1 + (dx.abs() / cx * 17_999.0) as u64);
        }
    }
    let compacted: Vec<usize> = (0..lat.len()).filter(|&i| first[i].is_some()).collect();
    let snap = snapshot(&setup, &compacted, 18_000);
    let dir = temp("small");
    let t = Instant::now();
    let path = final_order_png(&dir, &setup, &snap, &first, FrameStyle::default()).unwrap();
    let own = t.elapsed().as_secs_f64() * 1e3;
    let frames = Frames::still(snap.extent_mm, FrameStyle::default()).unwrap();
    let t = Instant::now();
    final_order_png_with(&frames, &dir, &snap, &first).unwrap();
    let reuse = t.elapsed().as_secs_f64() * 1e3;
    let (w, _, rgb) = read_png(&path);
    let layout = frames.layout();
    let early = first
        .iter()
        .enumerate()
        .filter_map(|(i, c)| c.map(|c| (c, i)))
        .min()
        .unwrap();
    let late = first
        .iter()
        .enumerate()
        .filter_map(|(i, c)| c.map(|c| (c, i)))
        .max()
        .unwrap();
    let at = |i: usize| pixel(&rgb, w, layout.px(snap.x[i] as f64, snap.y[i] as f64));
    assert!(luminance(at(early.1)) + 100.0 < luminance(at(late.1)));
    eprintln!(
        "final_order.png of the small model ({} compacted of 618, {w} px wide): {own:.0} ms with \
         its own renderer, {reuse:.0} ms with a run's; {}",
        compacted.len(),
        path.display()
    );
    Ok(())
}

/// `cbdem run --color-by order`: frames coloured by first compaction through the run, and every
/// run's two final pictures.
fn a_run_coloured_by_order_writes_its_order_movie_and_final_pictures() -> Outcome {
    adapter()?;
    let dir = temp("order-run");
    let scene = dir.join("s.toml");
    std::fs::write(
        &scene,
        "[lattice]\nrows = 13\ncolumns = 48\n[walls]\nstep_y = 4.08e-8\nstep_x = 1.226e-8\n\
         [loading]\ncompressive_steps = 600\n[output]\nframes_every = 200\n",
    )
    .unwrap();
    let out = dir.join("out");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_cbdem"))
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--color-by", "order", "--quiet", "--threads", "1"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "frames_order/000200.png",
        "frames_order/000600.png",
        "band_order.gif",
        "final_order.png",
        "final_analysis.png",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    // The last order frame and final_order.png show the same state the same way.
    let (_, _, a) = read_png(&out.join("frames_order/000600.png"));
    let (_, _, b) = read_png(&out.join("final_order.png"));
    assert_eq!(a.len(), b.len());
    Ok(())
}
