//! The VTK series (src/vtk) read back: the `.vtu` files (raw appended data, UInt64 headers,
//! with and without zlib) by tests/vtk_read, a reader written from the format's description,
//! and `run.pvd` by roxmltree. Counts, field names, components and values are checked against
//! the snapshots written, the SI values against the lattice, the walls and the element
//! stresses of the state itself; scripts/check_vtk.py is run on a fresh `cbdem run --vtk`.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use cbdem::backend::{self as pipeline, Backend, Precision};
use cbdem::engine::{Event, EventKind};
use cbdem::model::setup::Setup;
use cbdem::model::snapshot::{FirstCompaction, Snapshot};
use cbdem::output::vtk::{self, Layout, VtkSeries, NEVER, UNKNOWN};
use cbdem::scene::Scene;

mod vtk_read;

/// The small model loaded 20× faster per compressive step (as in tests/checkpoint.rs): the
/// seeds compact, bonds break, within a few hundred compressive steps.
const SCENE: &str = "[lattice]\nrows = 13\ncolumns = 48\n[seeds]\nshape = \"diamond\"\n\
    [walls]\nstep_y = 4.08e-8\nstep_x = 1.226e-8\n[loading]\ncompressive_steps = 600\n\
    [output]\nframes_every = 0\n";
const STEPS: u64 = 600;
const EVERY: u64 = 150;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cbdem-vtk-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// One run, its snapshots (first compactions set as the run loop would) and events, with
/// the series written live into `raw/` and `zlib/`.
struct Run {
    setup: Setup,
    snaps: Vec<Snapshot>,
    events: Vec<Event>,
    /// Each frame's element stresses `[σxx, σyy, σxy]` (Pa) from the state itself.
    stress: Vec<Vec<[f64; 3]>>,
    raw: PathBuf,
    zlib: PathBuf,
    /// Milliseconds per frame (both files and run.pvd), uncompressed and compressed.
    ms: [f64; 2],
}

fn run() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| {
        let setup = Setup::new(Scene::parse(SCENE, "vtk_small").unwrap(), false).unwrap();
        let backend = Backend::Cpu {
            precision: Precision::F64,
            threads: 2,
        };
        let mut engine = pipeline::engine(&setup, &backend, &cbdem::base::observe::Silent).unwrap();
        let (raw, zlib) = (temp("raw"), temp("zlib"));
        let mut series = [
            VtkSeries::new(&raw, false, Layout::of(&setup)).unwrap(),
            VtkSeries::new(&zlib, true, Layout::of(&setup)).unwrap(),
        ];
        let mut first = FirstCompaction::new(&setup);
        let mut events = Vec::new();
        let mut snaps = Vec::new();
        let mut stress = Vec::new();
        let mut ms = [0.0; 2];
        for cs in 1..=STEPS {
            let before = events.len();
            engine.compressive_step(&setup, cs, &mut events).unwrap();
            let row = engine.measure(&setup, cs);
            // As the run loop does: a step's events come one compressive step late.
            if cs % EVERY == 0 {
                let st = engine.state_f64();
                let mut snap = Snapshot::new(&setup, &st, &row);
                snap.with_first_compaction(&first);
                stress.push(cbdem::model::measure::element_stress(&setup, &st));
                for (k, s) in series.iter_mut().enumerate() {
                    let t = std::time::Instant::now();
                    s.frame(&snap).unwrap();
                    ms[k] += t.elapsed().as_secs_f64() * 1e3;
                }
                snaps.push(snap);
            }
            first.record(&events[before..]);
        }
        let [a, b] = series;
        assert_eq!(a.finish().unwrap(), snaps.len());
        assert_eq!(b.finish().unwrap(), snaps.len());
        let frames = snaps.len() as f64;
        eprintln!(
            "VTK frame of {} elements, {} bonds: {:.2} ms raw, {:.2} ms zlib",
            setup.lattice.len(),
            setup.lattice.bonds.len(),
            ms[0] / frames,
            ms[1] / frames
        );
        Run {
            setup,
            snaps,
            events,
            stress,
            raw,
            zlib,
            ms: ms.map(|m| m / frames),
        }
    })
}

/// Equal as numbers, NaN equal to NaN.
fn same(a: &[f32], b: &[f32]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
}

/// The snapshot's float32 mm (or MPa) as the file's float32 m (or Pa): one rounding, as the
/// writer does.
fn si(v: &[f32], scale: f64) -> Vec<f32> {
    v.iter().map(|&x| (x as f64 * scale) as f32).collect()
}

/// The first compactions of a snapshot (0: none) as the file writes them.
fn as_vtk(first: &[u64]) -> Vec<i64> {
    first
        .iter()
        .map(|&f| if f == 0 { NEVER } else { f as i64 })
        .collect()
}

/// Every field of the three files of `snap` in `dir` as written: `first` the first
/// compactions expected.
fn check_frame(dir: &Path, setup: &Setup, snap: &Snapshot, first: &[i64], compressed: bool) {
    let n = setup.lattice.len();
    let bonds = &setup.lattice.bonds;
    let [ef, bf, wf] = vtk::file_names(snap.compressive_step);
    let e = vtk_read::read(&dir.join("vtu").join(ef));
    assert_eq!(e.compressed, compressed);
    assert_eq!((e.n_points, e.n_cells), (n, n));
    assert!(e.types.iter().all(|&t| t == 1), "vertex cells");
    assert_eq!(e.connectivity, (0..n as i64).collect::<Vec<_>>());
    let (x, y) = (si(&snap.x, 1e-3), si(&snap.y, 1e-3));
    let xyz: Vec<f32> = (0..n).flat_map(|i| [x[i], y[i], 0.0]).collect();
    assert!(same(&e.points.f32s(), &xyz), "points");
    let names: Vec<(&str, usize)> = e
        .point_data
        .iter()
        .map(|a| (a.name.as_str(), a.components))
        .collect();
    assert_eq!(
        names,
        [
            ("id", 1),
            ("row", 1),
            ("column", 1),
            ("radius_m", 1),
            ("displacement_m", 3),
            ("velocity_m_per_s", 3),
            ("compactions", 1),
            ("seed", 1),
            ("first_compaction", 1),
            ("sigma_xx_Pa", 1),
            ("sigma_yy_Pa", 1),
            ("sigma_xy_Pa", 1)
        ]
    );
    assert!(e.cell_data.is_empty());
    assert_eq!(e.point("id").i32s(), (0..n as i32).collect::<Vec<_>>());
    let (row, col) = (e.point("row").i32s(), e.point("column").i32s());
    for i in 0..n {
        // The documented layout: element i sits at (row, column) of the lattice's numbering.
        let (r, c) = (row[i] as usize, col[i] as usize);
        assert_eq!(
            setup.lattice.row_col[i],
            [r as u32, c as u32],
            "element {i}"
        );
        assert_eq!(setup.lattice.index(r, c), i, "element {i}");
    }
    let vec3 = |a: &[f32], b: &[f32]| -> Vec<f32> {
        let (a, b) = (si(a, 1e-3), si(b, 1e-3));
        (0..n).flat_map(|i| [a[i], b[i], 0.0]).collect()
    };
    assert!(
        same(&e.point("radius_m").f32s(), &si(&snap.r, 1e-3)),
        "radius"
    );
    let u = e.point("displacement_m").f32s();
    assert!(same(&u, &vec3(&snap.ux, &snap.uy)), "displacement");
    let v = e.point("velocity_m_per_s").f32s();
    assert!(same(&v, &vec3(&snap.vx, &snap.vy)), "velocity");
    let k: Vec<u32> = e
        .point("compactions")
        .i32s()
        .iter()
        .map(|&c| c as u32)
        .collect();
    assert_eq!(k, snap.compactions);
    let s: Vec<bool> = e.point("seed").u8s().iter().map(|&b| b == 1).collect();
    assert_eq!(s, snap.seed);
    let f = e.point("first_compaction").i64s();
    assert_eq!(f, first);
    for (i, (&f, &c)) in f.iter().zip(&snap.compactions).enumerate() {
        assert_eq!(f == NEVER, c == 0, "element {i}: {f}");
    }
    for (name, mpa) in [
        ("sigma_xx_Pa", &snap.stress_xx),
        ("sigma_yy_Pa", &snap.stress_yy),
        ("sigma_xy_Pa", &snap.stress_xy),
    ] {
        assert!(same(&e.point(name).f32s(), &si(mpa, 1e6)), "{name}");
    }

    let b = vtk_read::read(&dir.join("vtu").join(bf));
    assert_eq!(b.compressed, compressed);
    assert_eq!((b.n_points, b.n_cells), (n, bonds.len()));
    assert!(b.types.iter().all(|&t| t == 3), "line cells");
    assert!(same(&b.points.f32s(), &xyz), "bond file points");
    let want: Vec<i64> = bonds
        .iter()
        .flat_map(|b| [b[0] as i64, b[1] as i64])
        .collect();
    assert_eq!(b.connectivity, want);
    assert_eq!(
        b.offsets,
        (1..=bonds.len() as i64).map(|k| 2 * k).collect::<Vec<_>>()
    );
    assert!(b.point_data.is_empty());
    let names: Vec<(&str, usize)> = b
        .cell_data
        .iter()
        .map(|a| (a.name.as_str(), a.components))
        .collect();
    assert_eq!(names, [("id", 1), ("status", 1), ("Fn_N", 1), ("Fs_N", 1)]);
    assert_eq!(
        b.cell("id").i32s(),
        (0..bonds.len() as i32).collect::<Vec<_>>()
    );
    assert_eq!(b.cell("status").u8s(), snap.bond_status);
    assert!(same(&b.cell("Fn_N").f32s(), &snap.bond_fn), "Fn");
    assert!(same(&b.cell("Fs_N").f32s(), &snap.bond_fs), "Fs");

    check_walls(
        &dir.join("vtu").join(wf),
        setup,
        snap.compressive_step,
        compressed,
    );
}

/// The walls file of compressive step `cs`: the four walls as lines at their positions of
/// that step (from the scene's loading, not from the snapshot), with their inward
/// displacements.
fn check_walls(path: &Path, setup: &Setup, cs: u64, compressed: bool) {
    let w = vtk_read::read(path);
    assert_eq!(w.compressed, compressed);
    assert_eq!((w.n_points, w.n_cells), (4, 4));
    assert!(w.types.iter().all(|&t| t == 3), "line cells");
    assert!(w.point_data.is_empty());
    let names: Vec<(&str, usize)> = w
        .cell_data
        .iter()
        .map(|a| (a.name.as_str(), a.components))
        .collect();
    assert_eq!(
        names,
        [("wall", 1), ("position_m", 1), ("displacement_m", 1)]
    );
    assert_eq!(w.cell("wall").i32s(), [0, 1, 2, 3]);
    let disp = setup.wall_disp(cs);
    let lat = &setup.lattice;
    let at = [disp[0], lat.width - disp[1], disp[2], lat.height - disp[3]];
    let pos = w.cell("position_m").f32s();
    let moved = w.cell("displacement_m").f32s();
    let p = w.points.f32s();
    // Float32 against float64: measured at most 3.4e-8 relative (positions and line ends;
    // displacements 2.5e-8), over the live run's frames and the CLI run's.
    let near = |a: f32, b: f64| (a as f64 - b).abs() <= 4e-7 * b.abs();
    for k in 0..4 {
        assert!(
            near(pos[k], at[k]),
            "wall {k} at {} m, not {}",
            pos[k],
            at[k]
        );
        assert!(
            near(moved[k], disp[k]),
            "wall {k} moved {} m, not {}",
            moved[k],
            disp[k]
        );
        // Both ends of each line lie on its wall: x of a side wall, y of the bottom or top.
        for &end in &w.connectivity[2 * k..2 * k + 2] {
            let c = p[3 * end as usize + usize::from(k >= 2)];
            assert!(near(c, at[k]), "wall {k}: end {end} at {c}");
        }
    }
    assert!(
        cs == 0 || moved[2] > 0.0 && moved[3] > 0.0,
        "the top and bottom walls move in"
    );
}

/// run.pvd lists the three files of every frame, in increasing timestep = compressive step,
/// with the frame's εyy and wall σyy (Pa).
fn check_pvd(dir: &Path, snaps: &[Snapshot]) {
    let text = std::fs::read_to_string(dir.join("run.pvd")).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "VTKFile");
    assert_eq!(root.attribute("type"), Some("Collection"));
    let sets: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("DataSet"))
        .collect();
    assert_eq!(sets.len(), 3 * snaps.len());
    let mut last = None;
    for (k, s) in snaps.iter().enumerate() {
        for part in 0..3 {
            let d = sets[3 * k + part];
            let t: u64 = d.attribute("timestep").unwrap().parse().unwrap();
            assert_eq!(t, s.compressive_step);
            assert_eq!(d.attribute("part"), Some(["0", "1", "2"][part]));
            assert_eq!(d.attribute("name"), Some(vtk::PARTS[part]));
            let file = d.attribute("file").unwrap();
            assert_eq!(
                file,
                format!("vtu/{}", vtk::file_names(s.compressive_step)[part])
            );
            assert!(dir.join(file).exists(), "{file}");
            let eps: f64 = d.attribute("eps_yy").unwrap().parse().unwrap();
            assert!((eps - s.eps_yy).abs() <= 1e-8 * s.eps_yy.abs(), "{eps}");
            let sigma: f64 = d.attribute("sigma_yy_Pa").unwrap().parse().unwrap();
            assert!(
                (sigma - s.sigma_yy).abs() <= 1e-8 * s.sigma_yy.abs(),
                "{sigma} Pa"
            );
        }
        assert!(last < Some(s.compressive_step), "timesteps increase");
        last = Some(s.compressive_step);
    }
}

/// The first compactions from the events themselves, as the file writes them.
fn first_from_events(setup: &Setup, events: &[Event], cs: u64) -> Vec<i64> {
    let sub = setup.scene.loading.substeps as u64;
    let mut f = vec![NEVER; setup.lattice.len()];
    for e in events.iter().filter(|e| e.kind == EventKind::Compaction) {
        let c = (e.step - 1) / sub + 1;
        if c <= cs && (f[e.index] == NEVER || (c as i64) < f[e.index]) {
            f[e.index] = c as i64;
        }
    }
    f
}

#[test]
fn a_live_series_reads_back_with_every_field_raw_and_zlib() {
    let r = run();
    assert_eq!(r.snaps.len() as u64, STEPS / EVERY);
    let last = r.snaps.last().unwrap();
    assert!(
        last.compactions.iter().any(|&c| c > 0) && last.bond_status.iter().any(|&s| s != 0),
        "the scene compacts and breaks bonds"
    );
    for s in &r.snaps {
        let first = first_from_events(&r.setup, &r.events, s.compressive_step);
        assert_eq!(
            as_vtk(&s.first_compaction),
            first,
            "first compactions at {}",
            s.compressive_step
        );
        check_frame(&r.raw, &r.setup, s, &first, false);
        check_frame(&r.zlib, &r.setup, s, &first, true);
    }
    check_pvd(&r.raw, &r.snaps);
    check_pvd(&r.zlib, &r.snaps);
    let size = |d: &Path| {
        std::fs::metadata(d.join("vtu/000600_bonds.vtu"))
            .unwrap()
            .len()
    };
    assert!(size(&r.zlib) < size(&r.raw), "zlib compresses");
    eprintln!("ms per frame: {:?}", r.ms);
}

#[test]
fn the_element_stresses_are_the_states_own_in_pascal() {
    let r = run();
    let mut worst = 0.0f64;
    for (k, s) in r.snaps.iter().enumerate() {
        let e = vtk_read::read(
            &r.raw
                .join("vtu")
                .join(&vtk::file_names(s.compressive_step)[0]),
        );
        for (c, name) in ["sigma_xx_Pa", "sigma_yy_Pa", "sigma_xy_Pa"]
            .iter()
            .enumerate()
        {
            let got = e.point(name).f32s();
            let scale = r.stress[k].iter().map(|t| t[c].abs()).fold(0.0, f64::max);
            assert!(
                scale > 1e5,
                "{name} at {}: at most {scale} Pa",
                s.compressive_step
            );
            for (i, t) in r.stress[k].iter().enumerate() {
                let d = (got[i] as f64 - t[c]).abs();
                // Relative to the value, but for values near 0 to the frame's largest.
                worst = worst.max(d / t[c].abs().max(1e-6 * scale));
            }
        }
    }
    // Rounded twice to float32 (in MPa for the snapshot, in Pa for the file): measured
    // 1.05e-7 relative at most.
    eprintln!("element stresses: {worst:e} relative from the state's");
    assert!(worst < 1e-6, "{worst:e}");
}

/// A run folder with the live run's resolved.toml and events.csv and its snapshots saved in
/// the format before the VTK output (the new fields dropped), or as they are.
fn folder(name: &str, legacy: bool) -> PathBuf {
    let r = run();
    let dir = temp(name);
    let ran = cbdem::output::resolved::Ran {
        backend: "cpu",
        compressive_steps: STEPS,
        style: Default::default(),
        date: "2026-01-01T00:00:00Z",
        checkpoint_every: cbdem::engine::drive::CheckpointEvery::Never,
    };
    cbdem::output::resolved::write(&dir, &r.setup, &r.setup.scene, ran).unwrap();
    cbdem::output::summary::write_running(&dir, &r.setup.scene.name, "cpu").unwrap();
    std::fs::write(
        dir.join("events.csv"),
        cbdem::output::events::csv(&r.events),
    )
    .unwrap();
    std::fs::create_dir_all(dir.join("snapshots")).unwrap();
    for s in &r.snaps {
        let mut v = serde_json::to_value(s).unwrap();
        let o = v.as_object_mut().unwrap();
        if legacy {
            for k in [
                "ux",
                "uy",
                "vx",
                "vy",
                "stress_xx",
                "stress_xy",
                "first_compaction",
                "bond_status",
                "bond_fn",
                "bond_fs",
            ] {
                assert!(o.remove(k).is_some(), "{k}");
            }
        } else {
            o.remove("first_compaction");
        }
        let p = dir
            .join("snapshots")
            .join(format!("{:06}.json", s.compressive_step));
        std::fs::write(p, serde_json::to_string(&v).unwrap()).unwrap();
    }
    dir
}

#[test]
fn render_folder_writes_the_series_from_saved_snapshots() {
    let r = run();
    let dir = folder("render", false);
    std::fs::create_dir_all(dir.join("vtu")).unwrap();
    std::fs::write(dir.join("vtu/999999.vtu"), "stale").unwrap();
    std::fs::write(dir.join("vtu/notes.txt"), "mine").unwrap();
    assert_eq!(vtk::render_folder(&dir, true).unwrap(), r.snaps.len());
    assert!(!dir.join("vtu/999999.vtu").exists(), "stale frames go");
    assert!(dir.join("vtu/notes.txt").exists(), "other files stay");
    for s in &r.snaps {
        // From events.csv, as the live run tracked them.
        let first = as_vtk(&s.first_compaction);
        check_frame(&dir, &r.setup, s, &first, true);
    }
    check_pvd(&dir, &r.snaps);
}

#[test]
fn snapshots_from_before_the_vtk_output_load_and_render() {
    let r = run();
    let dir = folder("legacy", true);
    let old = Snapshot::load(&dir.join("snapshots/000600.json")).unwrap();
    assert!(old.ux.is_empty() && old.bond_fn.is_empty() && old.first_compaction.is_empty());
    assert_eq!(old.compactions, r.snaps.last().unwrap().compactions);
    assert_eq!(vtk::render_folder(&dir, false).unwrap(), r.snaps.len());
    for s in &r.snaps {
        // What render fills in: displacement from the positions, status and first compactions
        // from events.csv; the rest unknown.
        let mut want = s.clone();
        let nan = |v: &mut Vec<f32>| v.iter_mut().for_each(|x| *x = f32::NAN);
        for v in [
            &mut want.vx,
            &mut want.vy,
            &mut want.stress_xx,
            &mut want.stress_xy,
            &mut want.bond_fn,
            &mut want.bond_fs,
        ] {
            nan(v);
        }
        let lat = &r.setup.lattice;
        for i in 0..lat.len() {
            want.ux[i] = s.x[i] - (lat.pos[i][0] * 1e3) as f32;
            want.uy[i] = s.y[i] - (lat.pos[i][1] * 1e3) as f32;
            assert!(
                (want.ux[i] - s.ux[i]).abs() < 1e-5,
                "{} {}",
                want.ux[i],
                s.ux[i]
            );
        }
        let first = as_vtk(&s.first_compaction);
        check_frame(&dir, &r.setup, &want, &first, false);
    }
    check_pvd(&dir, &r.snaps);
}

#[test]
fn a_snapshot_json_of_the_old_format_still_loads() {
    let dir = temp("old-json");
    let p = dir.join("000010.json");
    std::fs::write(
        &p,
        r#"{"scene":"tiny","k":"2","compressive_step":10,"eps_yy":1e-5,"sigma_yy":2e5,
            "walls_mm":[0.0,4.0,0.0,2.7],"extent_mm":[4.0,2.7],"x":[0.5,1.5],"y":[0.5,0.5],
            "r":[0.5,0.4975],"compactions":[0,1],"seed":[false,true],"stress_yy":[0.1,0.2],
            "broken":[[0,1]]}"#,
    )
    .unwrap();
    let s = Snapshot::load(&p).unwrap();
    assert_eq!(s.compactions, [0, 1]);
    assert_eq!(s.broken, [[0, 1]]);
    assert!(s.vx.is_empty() && s.stress_xx.is_empty() && s.bond_status.is_empty());
    // The series writes it (first compaction: never, and unknown for the compacted element)
    // once the bonds' fields are filled; a scene without side walls has two wall lines.
    let mut s = s;
    s.ux = vec![0.0; 2];
    s.uy = vec![0.0; 2];
    s.vx = vec![0.0; 2];
    s.vy = vec![0.0; 2];
    s.stress_xx = vec![0.0; 2];
    s.stress_xy = vec![0.0; 2];
    s.bond_status = vec![1];
    s.bond_fn = vec![0.0];
    s.bond_fs = vec![0.0];
    let layout = Layout {
        bonds: vec![[0, 1]],
        row_col: vec![[0, 0], [0, 1]],
        walls: [false, false, true, true],
    };
    let mut series = VtkSeries::new(&dir, true, layout).unwrap();
    series.frame(&s).unwrap();
    series.frame(&s).unwrap();
    assert_eq!(
        series.finish().unwrap(),
        1,
        "one frame per compressive step"
    );
    let e = vtk_read::read(&dir.join("vtu/000010.vtu"));
    assert_eq!(e.point("first_compaction").i64s(), [NEVER, UNKNOWN]);
    assert_eq!(e.point("column").i32s(), [0, 1]);
    assert_eq!(e.point("sigma_yy_Pa").f32s(), [1e5, 2e5]);
    let w = vtk_read::read(&dir.join("vtu/000010_walls.vtu"));
    assert_eq!(w.cell("wall").i32s(), [2, 3]);
    assert_eq!(w.cell("position_m").f32s(), [0.0, 2.7e-3]);
    // Bottom from the bottom-left corner to the bottom-right, top from top-left to top-right.
    assert_eq!(w.connectivity, [0, 1, 3, 2]);
}

#[test]
fn a_scene_without_side_walls_has_only_the_bottom_and_top_in_its_layout() {
    let text = SCENE.replace("[walls]\n", "[walls]\nsides = false\n");
    let setup = Setup::new(Scene::parse(&text, "free").unwrap(), false).unwrap();
    assert_eq!(Layout::of(&setup).walls, [false, false, true, true]);
    assert_eq!(Layout::of(&run().setup).walls, [true; 4]);
}

#[test]
fn a_snapshot_that_does_not_fit_its_bonds_is_refused() {
    let r = run();
    let dir = temp("misfit");
    let mut s = r.snaps[0].clone();
    s.bond_fn.pop();
    let mut series = VtkSeries::new(&dir, false, Layout::of(&r.setup)).unwrap();
    let e = series.frame(&s).unwrap_err().to_string();
    assert!(e.contains("bond_fn"), "{e}");
}

/// A fresh `cbdem run --vtk` of the scene, frames every 300 compressive steps, into
/// `temp(name)/out`; its setup.
fn cli_run(name: &str) -> (PathBuf, Setup) {
    let dir = temp(name);
    let scene = dir.join("s.toml");
    let text = SCENE.replace("frames_every = 0", "frames_every = 300");
    std::fs::write(&scene, &text).unwrap();
    let out = dir.join("out");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_cbdem"))
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--vtk", "--quiet", "--threads", "1"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (
        out,
        Setup::new(Scene::parse(&text, "s").unwrap(), false).unwrap(),
    )
}

#[test]
fn a_run_with_the_vtk_flag_writes_a_series_from_step_0_that_reads_back() {
    let (out, setup) = cli_run("cli");
    let snaps: Vec<Snapshot> = [0, 300, 600]
        .iter()
        .map(|cs| Snapshot::load(&cbdem::output::snapshots::file(&out, *cs)).unwrap())
        .collect();
    for s in &snaps {
        let first = as_vtk(&s.first_compaction);
        check_frame(&out, &setup, s, &first, true);
    }
    check_pvd(&out, &snaps);
    assert!(
        snaps[2].compactions.iter().any(|&c| c > 0),
        "the run compacted"
    );
    // Step 0 is the state before the first compressive step: every element at its lattice
    // site, at rest, unloaded, never compacted.
    let n = setup.lattice.len();
    let e = vtk_read::read(&out.join("vtu/000000.vtu"));
    let p = e.points.f32s();
    let mut worst = 0.0f64;
    for (i, site) in setup.lattice.pos.iter().enumerate() {
        for k in 0..2 {
            worst = worst.max((p[3 * i + k] as f64 - site[k]).abs() / site[k]);
        }
    }
    // Float32 of the sites in m (through float32 mm): measured 8.1e-8 relative at most.
    eprintln!("step 0: points {worst:e} relative from the lattice sites");
    assert!(worst < 8e-7, "points {worst:e} from the lattice sites");
    for name in [
        "displacement_m",
        "velocity_m_per_s",
        "sigma_xx_Pa",
        "sigma_yy_Pa",
        "sigma_xy_Pa",
    ] {
        assert!(e.point(name).f32s().iter().all(|&v| v == 0.0), "{name}");
    }
    assert_eq!(e.point("first_compaction").i64s(), vec![NEVER; n]);
    assert!(e.point("compactions").i32s().iter().all(|&c| c == 0));
    let b = vtk_read::read(&out.join("vtu/000000_bonds.vtu"));
    assert!(b.cell("status").u8s().iter().all(|&s| s == 0));
}

/// scripts/check_vtk.py OUT_DIR with python3 (the standard library alone).
fn check_vtk_py(out: &Path) -> (bool, String) {
    let o = std::process::Command::new("python3")
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/check_vtk.py"))
        .arg(out)
        .output()
        .expect("python3 runs");
    let text =
        String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    (o.status.success(), text)
}

#[test]
fn check_vtk_py_passes_a_fresh_run_and_names_what_differs() {
    let (out, _) = cli_run("check-py");
    let (ok, said) = check_vtk_py(&out);
    eprintln!("{said}");
    assert!(ok, "{said}");
    assert!(said.contains("3 frames, step 0 among them"), "{said}");
    assert!(said.contains("1733 bonds, 4 walls"), "{said}");
    // A run.pvd without its walls, and a snapshot σxy 1e-5 off the file's (ten times the
    // script's float32 tolerance), are both refused by name.
    let pvd = out.join("run.pvd");
    let whole = std::fs::read_to_string(&pvd).unwrap();
    let no_walls: String = whole
        .lines()
        .filter(|l| !l.contains("part=\"2\""))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&pvd, no_walls).unwrap();
    let (ok, said) = check_vtk_py(&out);
    assert!(
        !ok && said.contains("not elements, bonds and walls"),
        "{said}"
    );
    std::fs::write(&pvd, whole).unwrap();
    let snap = cbdem::output::snapshots::file(&out, 300);
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&snap).unwrap()).unwrap();
    let k = (0..)
        .find(|&k| v["stress_xy"][k].as_f64().unwrap() != 0.0)
        .unwrap();
    v["stress_xy"][k] = (v["stress_xy"][k].as_f64().unwrap() * (1.0 + 1e-5)).into();
    std::fs::write(&snap, v.to_string()).unwrap();
    let (ok, said) = check_vtk_py(&out);
    assert!(!ok && said.contains(&format!("sigma_xy_Pa[{k}]")), "{said}");
}
