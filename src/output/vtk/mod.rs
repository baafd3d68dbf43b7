//! VTK output for ParaView: every frame as `vtu/NNNNNN.vtu` (the elements as points),
//! `vtu/NNNNNN_bonds.vtu` (the bonds as lines) and `vtu/NNNNNN_walls.vtu` (the walls as
//! lines), tied to time by `run.pvd`. A run with VTK has a frame at compressive step 0, the
//! state before the first compressive step.
//!
//! Files are VTK XML UnstructuredGrids ([`xml`]): binary data appended raw, UInt64 headers,
//! optionally zlib-compressed; each written through a temporary file and a rename. NNNNNN is
//! the compressive step. Every value is in SI units, named in the field's name where it has
//! one (as the CSVs): the snapshots hold mm and MPa, converted here as float64 and rounded
//! once to float32. Points are the element centres in m (z = 0), point k being element k:
//! the element's id, the `index` of its compactions in events.csv.
//!
//! Element point data: `id` (the element's index), `row` and `column` (its lattice site:
//! row 0 at the bottom, column 0 at the left of its row; [`crate::model::lattice::Lattice`]),
//! `radius_m`, `displacement_m` (from the initial lattice site), `velocity_m_per_s`,
//! `compactions`, `seed` (1 for a seed), `first_compaction` (compressive step of the
//! element's first compaction; [`NEVER`] not compacted, [`UNKNOWN`] compacted at an unknown
//! step), `sigma_xx_Pa`, `sigma_yy_Pa` and `sigma_xy_Pa` (compression positive: the
//! element's Love–Weber stress σ = −(1/(Ae·d)) Σ_c r_c ⊗ f_c over its bonds and walls,
//! symmetrised, Ae = π d²/4, r_c from the centre to the contact point, f_c the force on the
//! element; [`crate::model::measure::element_stress`]). Vectors have z = 0.
//!
//! Bond cell data: `id` (the bond's index, that of its breaks in events.csv), `status` (0
//! intact, 1 broken in tension, 2 broken in shear, 3 broken of an unknown kind: a snapshot
//! older than this output, without events.csv), `Fn_N` (compression positive) and `Fs_N`
//! (signed along t = (−n_y, n_x), n from the bond's first element to its second). Values a
//! snapshot older than this output lacks (velocity, σxx, σxy, forces) are NaN ([`legacy`]).
//!
//! Wall cell data (one line per wall the scene has, between the corners of the box the walls
//! make at that moment): `wall` (0 left, 1 right, 2 bottom, 3 top, as events.csv names
//! them), `position_m` (x of a side wall, y of the bottom or top) and `displacement_m`
//! (inwards from its start).
//!
//! `run.pvd` is a ParaView collection: one `DataSet` per file with `timestep` = the
//! compressive step, `part` 0 (elements), 1 (bonds) or 2 (walls) and its `name`, and the
//! frame's εyy (`eps_yy`, shortening positive) and wall σyy (`sigma_yy_Pa`) as extra
//! attributes, which ParaView ignores and scripts can read; a comment at the top says so.

pub mod legacy;
pub mod xml;

use std::path::{Path, PathBuf};

use crate::base::error::{Error, Result};
use crate::model::setup::Setup;
use crate::model::snapshot::{FirstCompaction, Snapshot};
use xml::{Array, Grid};

/// The folder of the frames' files, inside the output folder.
pub const DIR: &str = "vtu";
/// The collection file, inside the output folder.
pub const PVD: &str = "run.pvd";
/// `first_compaction` of an element not compacted.
pub const NEVER: i64 = -1;
/// `first_compaction` of an element compacted at a step nothing recorded (a snapshot older
/// than this output, in a folder without events.csv).
pub const UNKNOWN: i64 = -2;
/// The blocks of a frame, in file order: `part` k of run.pvd is `PARTS[k]`.
pub const PARTS: [&str; 3] = ["elements", "bonds", "walls"];

/// The names of a frame's files inside [`DIR`], in [`PARTS`] order.
pub fn file_names(compressive_step: u64) -> [String; 3] {
    [
        format!("{compressive_step:06}.vtu"),
        format!("{compressive_step:06}_bonds.vtu"),
        format!("{compressive_step:06}_walls.vtu"),
    ]
}

/// What a frame needs of the lattice and the scene besides the snapshot.
#[derive(Debug, Clone)]
pub struct Layout {
    /// The element pairs of the bonds (the lattice's).
    pub bonds: Vec<[u32; 2]>,
    /// `[row, column]` of each element.
    pub row_col: Vec<[u32; 2]>,
    /// Which walls (left, right, bottom, top) the scene has.
    pub walls: [bool; 4],
}

impl Layout {
    pub fn of(setup: &Setup) -> Layout {
        Layout {
            bonds: setup.lattice.bonds.clone(),
            row_col: setup.lattice.row_col.clone(),
            walls: std::array::from_fn(|w| setup.scene.wall_exists(w)),
        }
    }
}

/// One frame of the collection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Entry {
    pub compressive_step: u64,
    pub eps_yy: f64,
    /// Wall σyy (Pa, compression positive).
    pub sigma_yy: f64,
}

/// The VTK series of one output folder.
#[derive(Debug)]
pub struct VtkSeries {
    out_dir: PathBuf,
    compress: bool,
    layout: Layout,
    entries: Vec<Entry>,
}

impl VtkSeries {
    /// A series of frames of `layout` written into `out_dir` (`vtu/` is created);
    /// zlib-compressed if `compress`.
    pub fn new(out_dir: &Path, compress: bool, layout: Layout) -> Result<VtkSeries> {
        let dir = out_dir.join(DIR);
        std::fs::create_dir_all(&dir).map_err(|source| Error::Output { path: dir, source })?;
        Ok(VtkSeries {
            out_dir: out_dir.to_path_buf(),
            compress,
            layout,
            entries: Vec::new(),
        })
    }

    /// Writes the files of `snap` and rewrites `run.pvd` so an interrupted run keeps a
    /// collection of the frames written so far. A second frame of the same compressive step
    /// replaces the first.
    pub fn frame(&mut self, snap: &Snapshot) -> Result<()> {
        let names = file_names(snap.compressive_step);
        let dir = self.out_dir.join(DIR);
        let grids = grids(snap, &self.layout).map_err(|message| Error::Malformed {
            what: "snapshot for the VTK frame",
            path: dir.join(&names[0]),
            message,
        })?;
        for (grid, name) in grids.iter().zip(&names) {
            crate::base::files::write_bytes(
                &dir.join(name),
                &xml::unstructured_grid(grid, self.compress),
            )?;
        }
        let e = Entry {
            compressive_step: snap.compressive_step,
            eps_yy: snap.eps_yy,
            sigma_yy: snap.sigma_yy,
        };
        self.entries
            .retain(|x| x.compressive_step != e.compressive_step);
        self.entries.push(e);
        self.entries.sort_by_key(|x| x.compressive_step);
        self.write_pvd()
    }

    /// The frames written so far, by compressive step.
    pub fn entries(&self) -> &[Entry] {
        &self.entries
    }

    /// Writes `run.pvd` for the last time; the number of frames.
    pub fn finish(self) -> Result<usize> {
        self.write_pvd()?;
        Ok(self.entries.len())
    }

    fn write_pvd(&self) -> Result<()> {
        crate::base::files::write(&self.out_dir.join(PVD), &pvd(&self.entries))
    }
}

/// The text of `run.pvd` for `entries` (in increasing compressive step).
pub fn pvd(entries: &[Entry]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n\
         <!-- cbdem: SI units (m, m/s, N, Pa); timestep = compressive step; eps_yy = vertical \
         strain (shortening positive) and sigma_yy_Pa = wall stress (Pa, compression positive) \
         of the frame; part 0 = elements (points, point k = element k), part 1 = bonds (lines), \
         part 2 = walls (lines) -->\n\
         <VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for e in entries {
        let names = file_names(e.compressive_step);
        for (part, (name, file)) in PARTS.iter().zip(&names).enumerate() {
            s += &format!(
                "    <DataSet timestep=\"{}\" group=\"\" part=\"{part}\" name=\"{name}\" file=\"{DIR}/{file}\" eps_yy=\"{:.9e}\" sigma_yy_Pa=\"{:.9e}\"/>\n",
                e.compressive_step,
                e.eps_yy,
                e.sigma_yy
            );
        }
    }
    s += "  </Collection>\n</VTKFile>\n";
    s
}

/// mm (or MPa) as float32 to m (or Pa) as float32, through float64: one rounding.
fn si(v: &[f32], scale: f64) -> impl Iterator<Item = f32> + '_ {
    v.iter().map(move |&x| (x as f64 * scale) as f32)
}

/// The element, bond and wall grids of a snapshot, or what does not fit.
fn grids(s: &Snapshot, layout: &Layout) -> std::result::Result<[Grid; 3], String> {
    const MM: f64 = 1e-3;
    const MPA: f64 = 1e6;
    let n = s.x.len();
    // An empty first_compaction is allowed: the file then says UNKNOWN for a compacted element.
    let first_len = if s.first_compaction.is_empty() {
        n
    } else {
        s.first_compaction.len()
    };
    let per_element = [
        ("y", s.y.len()),
        ("r", s.r.len()),
        ("compactions", s.compactions.len()),
        ("seed", s.seed.len()),
        ("stress_yy", s.stress_yy.len()),
        ("stress_xx", s.stress_xx.len()),
        ("stress_xy", s.stress_xy.len()),
        ("ux", s.ux.len()),
        ("uy", s.uy.len()),
        ("vx", s.vx.len()),
        ("vy", s.vy.len()),
        ("first_compaction", first_len),
        ("the layout's row_col", layout.row_col.len()),
    ];
    for (name, len) in per_element {
        if len != n {
            return Err(format!("{len} values of `{name}` for {n} elements"));
        }
    }
    let bonds = &layout.bonds;
    let nb = bonds.len();
    for (name, len) in [
        ("bond_status", s.bond_status.len()),
        ("bond_fn", s.bond_fn.len()),
        ("bond_fs", s.bond_fs.len()),
    ] {
        if len != nb {
            return Err(format!("{len} values of `{name}` for {nb} bonds"));
        }
    }
    if let Some(b) = bonds
        .iter()
        .find(|b| b[0] as usize >= n || b[1] as usize >= n)
    {
        return Err(format!(
            "bond {b:?} joins elements beyond the {n} there are"
        ));
    }
    let (x, y): (Vec<f32>, Vec<f32>) = (si(&s.x, MM).collect(), si(&s.y, MM).collect());
    let points = Array::f32("Points", 3, (0..n).flat_map(|i| [x[i], y[i], 0.0]));
    let vec3 = |a: &[f32], b: &[f32], scale: f64| -> Vec<f32> {
        si(a, scale)
            .zip(si(b, scale))
            .flat_map(|(a, b)| [a, b, 0.0])
            .collect()
    };
    let first: Vec<i64> = if s.first_compaction.is_empty() {
        s.compactions
            .iter()
            .map(|&c| if c > 0 { UNKNOWN } else { NEVER })
            .collect()
    } else {
        s.first_compaction
            .iter()
            .map(|&f| if f == 0 { NEVER } else { f as i64 })
            .collect()
    };
    let elements = Grid {
        points: points.clone(),
        n_points: n,
        connectivity: (0..n as i64).collect(),
        offsets: (1..=n as i64).collect(),
        cell_type: xml::VTK_VERTEX,
        point_data: vec![
            Array::i32("id", 0..n as i32),
            Array::i32("row", layout.row_col.iter().map(|rc| rc[0] as i32)),
            Array::i32("column", layout.row_col.iter().map(|rc| rc[1] as i32)),
            Array::f32("radius_m", 1, si(&s.r, MM)),
            Array::f32("displacement_m", 3, vec3(&s.ux, &s.uy, MM)),
            Array::f32("velocity_m_per_s", 3, vec3(&s.vx, &s.vy, MM)),
            Array::i32("compactions", s.compactions.iter().map(|&c| c as i32)),
            Array::u8("seed", s.seed.iter().map(|&b| b as u8)),
            Array::i64("first_compaction", first),
            Array::f32("sigma_xx_Pa", 1, si(&s.stress_xx, MPA)),
            Array::f32("sigma_yy_Pa", 1, si(&s.stress_yy, MPA)),
            Array::f32("sigma_xy_Pa", 1, si(&s.stress_xy, MPA)),
        ],
        cell_data: Vec::new(),
    };
    let bond_grid = Grid {
        points,
        n_points: n,
        connectivity: bonds
            .iter()
            .flat_map(|b| [b[0] as i64, b[1] as i64])
            .collect(),
        offsets: (1..=nb as i64).map(|k| 2 * k).collect(),
        cell_type: xml::VTK_LINE,
        point_data: Vec::new(),
        cell_data: vec![
            Array::i32("id", 0..nb as i32),
            Array::u8("status", s.bond_status.iter().copied()),
            Array::f32("Fn_N", 1, s.bond_fn.iter().copied()),
            Array::f32("Fs_N", 1, s.bond_fs.iter().copied()),
        ],
    };
    Ok([elements, bond_grid, wall_grid(s, layout.walls)])
}

/// The walls as lines between the corners of the box they make: left, right, bottom, top,
/// those the scene has.
fn wall_grid(s: &Snapshot, exists: [bool; 4]) -> Grid {
    let [left, right, bottom, top] = s.walls_mm.map(|w| w * 1e-3);
    // The walls' positions at the start: 0 and the extent.
    let start = [0.0, s.extent_mm[0], 0.0, s.extent_mm[1]].map(|w| w * 1e-3);
    let corners = [[left, bottom], [right, bottom], [right, top], [left, top]];
    // Corners of each wall, in the order left, right, bottom, top.
    const ENDS: [[i64; 2]; 4] = [[0, 3], [1, 2], [0, 1], [3, 2]];
    let walls: Vec<usize> = (0..4).filter(|&w| exists[w]).collect();
    let pos = [left, right, bottom, top];
    Grid {
        points: Array::f32(
            "Points",
            3,
            corners.iter().flat_map(|c| [c[0] as f32, c[1] as f32, 0.0]),
        ),
        n_points: 4,
        connectivity: walls.iter().flat_map(|&w| ENDS[w]).collect(),
        offsets: (1..=walls.len() as i64).map(|k| 2 * k).collect(),
        cell_type: xml::VTK_LINE,
        point_data: Vec::new(),
        cell_data: vec![
            Array::i32("wall", walls.iter().map(|&w| w as i32)),
            Array::f32("position_m", 1, walls.iter().map(|&w| pos[w] as f32)),
            Array::f32(
                "displacement_m",
                1,
                // Inwards: the left and bottom walls move up the axis, the others down it.
                walls.iter().map(|&w| {
                    let d = pos[w] - start[w];
                    (if w % 2 == 0 { d } else { -d }) as f32
                }),
            ),
        ],
    }
}

/// `cbdem render OUT_DIR --vtk`: the VTK series of a finished (or interrupted) run from its
/// `snapshots/*.json`, the scene from its resolved.toml and, where there is one, the first
/// compactions and break kinds from its events.csv; earlier files in `vtu/` are replaced.
/// The number of frames written.
pub fn render_folder(dir: &Path, compress: bool) -> Result<usize> {
    let setup = crate::output::resolved::setup_of(dir)?;
    let snap_dir = dir.join("snapshots");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&snap_dir)
        .map_err(|source| Error::Read {
            what: "snapshot folder",
            path: snap_dir.clone(),
            source,
        })?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    paths.sort();
    if paths.is_empty() {
        return Err(Error::Malformed {
            what: "run folder",
            path: snap_dir,
            message: "holds no snapshots (*.json); run with --frames-every N".into(),
        });
    }
    let events = dir
        .join("events.csv")
        .exists()
        .then(|| crate::output::events::read(dir))
        .transpose()?;
    let first = events.as_ref().map(|ev| {
        let mut f = FirstCompaction::new(&setup);
        f.record(ev);
        f
    });
    clear(&dir.join(DIR))?;
    let mut series = VtkSeries::new(dir, compress, Layout::of(&setup))?;
    for p in &paths {
        let mut snap = Snapshot::load(p)?;
        legacy::complete(&mut snap, &setup, events.as_deref(), first.as_ref());
        series.frame(&snap)?;
    }
    series.finish()
}

/// The compressive step part of a frame file's stem (`NNNNNN`, `NNNNNN_bonds`,
/// `NNNNNN_walls`).
pub fn frame_stem(stem: &str) -> &str {
    ["_bonds", "_walls"]
        .iter()
        .find_map(|s| stem.strip_suffix(s))
        .unwrap_or(stem)
}

/// Removes the frame files (`NNNNNN.vtu`, `NNNNNN_bonds.vtu`, `NNNNNN_walls.vtu`) in `dir`,
/// and nothing else.
fn clear(dir: &Path) -> Result<()> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    for e in entries.flatten() {
        let p = e.path();
        let ours = p
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(|n| n.strip_suffix(".vtu"))
            .map(frame_stem)
            .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()));
        if ours {
            std::fs::remove_file(&p).map_err(|source| Error::Output { path: p, source })?;
        }
    }
    Ok(())
}
