//! The VTK series (src/vtk) read back: the `.vtu` files (raw appended data, UInt64 headers,
//! with and without zlib) by tests/vtk_read, a reader written from the format's description,
//! and `run.pvd` by roxmltree. Counts, field names, components and values are checked against the snapshots written.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use cbdem::backend::{self as pipeline, Backend, Precision};
use cbdem::engine::{Event, EventKind};
use cbdem::scene::Scene;
use cbdem::setup::Setup;
use cbdem::snapshot::{FirstCompaction, Snapshot};
use cbdem::vtk::{self, VtkSeries};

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
        let mut engine = pipeline::engine(&setup, &backend, &cbdem::observe::Silent).unwrap();
        let (raw, zlib) = (temp("raw"), temp("zlib"));
        let mut series = [
            VtkSeries::new(&raw, false).unwrap(),
            VtkSeries::new(&zlib, true).unwrap(),
        ];
        let mut first = FirstCompaction::new(&setup);
        let mut events = Vec::new();
        let mut snaps = Vec::new();
        let mut ms = [0.0; 2];
        for cs in 1..=STEPS {
            let before = events.len();
            engine.compressive_step(&setup, cs, &mut events).unwrap();
            let row = engine.measure(&setup, cs);
            // As the run loop does: a step's events come one compressive step late.
            if cs % EVERY == 0 {
                let mut snap = Snapshot::new(&setup, &engine.state_f64(), &row);
                snap.with_first_compaction(&first);
                for (k, s) in series.iter_mut().enumerate() {
                    let t = std::time::Instant::now();
                    s.frame(&snap, &setup.lattice.bonds).unwrap();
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

/// Every field of the two files of `snap` in `dir` as written: `first` the first compactions
/// expected (−1: unknown).
fn check_frame(dir: &Path, setup: &Setup, snap: &Snapshot, first: &[i64], compressed: bool) {
    let n = setup.lattice.len();
    let bonds = &setup.lattice.bonds;
    let [ef, bf] = vtk::file_names(snap.compressive_step);
    let e = vtk_read::read(&dir.join("vtu").join(ef));
    assert_eq!(e.compressed, compressed);
    assert_eq!((e.n_points, e.n_cells), (n, n));
    assert!(e.types.iter().all(|&t| t == 1), "vertex cells");
    assert_eq!(e.connectivity, (0..n as i64).collect::<Vec<_>>());
    let xyz: Vec<f32> = (0..n).flat_map(|i| [snap.x[i], snap.y[i], 0.0]).collect();
    assert!(same(&e.points.f32s(), &xyz), "points");
    let names: Vec<(&str, usize)> = e
        .point_data
        .iter()
        .map(|a| (a.name.as_str(), a.components))
        .collect();
    assert_eq!(
        names,
        [
            ("radius", 1),
            ("displacement", 3),
            ("velocity", 3),
            ("compactions", 1),
            ("seed", 1),
            ("first_compaction", 1),
            ("sigma_yy", 1),
            ("sigma_xx", 1)
        ]
    );
    assert!(e.cell_data.is_empty());
    let vec3 =
        |a: &[f32], b: &[f32]| -> Vec<f32> { (0..n).flat_map(|i| [a[i], b[i], 0.0]).collect() };
    assert!(same(&e.point("radius").f32s(), &snap.r), "radius");
    let u = e.point("displacement").f32s();
    assert!(same(&u, &vec3(&snap.ux, &snap.uy)), "displacement");
    let v = e.point("velocity").f32s();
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
    assert_eq!(e.point("first_compaction").i64s(), first);
    assert!(same(&e.point("sigma_yy").f32s(), &snap.stress_yy), "σyy");
    assert!(same(&e.point("sigma_xx").f32s(), &snap.stress_xx), "σxx");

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
    assert_eq!(names, [("status", 1), ("Fn", 1), ("Fs", 1)]);
    assert_eq!(b.cell("status").u8s(), snap.bond_status);
    assert!(same(&b.cell("Fn").f32s(), &snap.bond_fn), "Fn");
    assert!(same(&b.cell("Fs").f32s(), &snap.bond_fs), "Fs");
}

/// run.pvd lists both files of every frame, in increasing timestep = compressive step, with
/// the frame's εyy.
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
    assert_eq!(sets.len(), 2 * snaps.len());
    let mut last = None;
    for (k, s) in snaps.iter().enumerate() {
        for part in 0..2 {
            let d = sets[2 * k + part];
            let t: u64 = d.attribute("timestep").unwrap().parse().unwrap();
            assert_eq!(t, s.compressive_step);
            assert_eq!(d.attribute("part"), Some(["0", "1"][part]));
            let file = d.attribute("file").unwrap();
            assert_eq!(
                file,
                format!("vtu/{}", vtk::file_names(s.compressive_step)[part])
            );
            assert!(dir.join(file).exists(), "{file}");
            let eps: f64 = d.attribute("eps_yy").unwrap().parse().unwrap();
            assert!((eps - s.eps_yy).abs() <= 1e-8 * s.eps_yy.abs(), "{eps}");
        }
        assert!(last < Some(s.compressive_step), "timesteps increase");
        last = Some(s.compressive_step);
    }
}

/// The first compactions from the events themselves.
fn first_from_events(setup: &Setup, events: &[Event], cs: u64) -> Vec<i64> {
    let sub = setup.scene.loading.substeps as u64;
    let mut f = vec![0i64; setup.lattice.len()];
    for e in events.iter().filter(|e| e.kind == EventKind::Compaction) {
        let c = (e.step - 1) / sub + 1;
        if c <= cs && (f[e.index] == 0 || (c as i64) < f[e.index]) {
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
        let set: Vec<i64> = s.first_compaction.iter().map(|&f| f as i64).collect();
        assert_eq!(set, first, "first compactions at {}", s.compressive_step);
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
        let first: Vec<i64> = s.first_compaction.iter().map(|&f| f as i64).collect();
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
        let first: Vec<i64> = s.first_compaction.iter().map(|&f| f as i64).collect();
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
    // The series writes it (first compaction unknown: −1) once the bonds' fields are filled.
    let mut s = s;
    s.ux = vec![0.0; 2];
    s.uy = vec![0.0; 2];
    s.vx = vec![0.0; 2];
    s.vy = vec![0.0; 2];
    s.stress_xx = vec![0.0; 2];
    s.bond_status = vec![1];
    s.bond_fn = vec![0.0];
    s.bond_fs = vec![0.0];
    let mut series = VtkSeries::new(&dir, true).unwrap();
    series.frame(&s, &[[0, 1]]).unwrap();
    series.frame(&s, &[[0, 1]]).unwrap();
    assert_eq!(
        series.finish().unwrap(),
        1,
        "one frame per compressive step"
    );
    let e = vtk_read::read(&dir.join("vtu/000010.vtu"));
    assert_eq!(e.point("first_compaction").i64s(), [0, -1]);
}

#[test]
fn a_snapshot_that_does_not_fit_its_bonds_is_refused() {
    let r = run();
    let dir = temp("misfit");
    let mut s = r.snaps[0].clone();
    s.bond_fn.pop();
    let mut series = VtkSeries::new(&dir, false).unwrap();
    let e = series
        .frame(&s, &r.setup.lattice.bonds)
        .unwrap_err()
        .to_string();
    assert!(e.contains("bond_fn"), "{e}");
}

#[test]
fn a_run_with_the_vtk_flag_writes_a_series_that_reads_back() {
    let dir = temp("cli");
    let scene = dir.join("s.toml");
    std::fs::write(
        &scene,
        SCENE.replace("frames_every = 0", "frames_every = 300"),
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
        .args(["--vtk", "--quiet", "--threads", "1"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let setup = Setup::new(
        Scene::parse(&std::fs::read_to_string(&scene).unwrap(), "s").unwrap(),
        false,
    )
    .unwrap();
    let snaps: Vec<Snapshot> = [300, 600]
        .iter()
        .map(|cs| Snapshot::load(&cbdem::output::snapshots::file(&out, *cs)).unwrap())
        .collect();
    for s in &snaps {
        let first: Vec<i64> = s.first_compaction.iter().map(|&f| f as i64).collect();
        check_frame(&out, &setup, s, &first, true);
    }
    check_pvd(&out, &snaps);
    assert!(
        snaps[1].compactions.iter().any(|&c| c > 0),
        "the run compacted"
    );
}
