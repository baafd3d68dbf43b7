//! VTK output for ParaView: every frame as `vtu/NNNNNN.vtu` (the elements as points) and
//! `vtu/NNNNNN_bonds.vtu` (the bonds as lines), tied to time by `run.pvd`.
//!
//! Files are VTK XML UnstructuredGrids ([`xml`]): binary data appended raw, UInt64 headers,
//! optionally zlib-compressed; each written through a temporary file and a rename. Points
//! are the element centres in mm (z = 0); NNNNNN is the compressive step.
//!
//! Element point data: `radius` (mm), `displacement` (mm, from the initial lattice site),
//! `velocity` (mm/s), `compactions`, `seed` (1 for a seed), `first_compaction` (compressive
//! step of the element's first compaction; 0 not compacted, −1 compacted at an unknown step),
//! `sigma_yy` and `sigma_xx` (MPa, compression positive: the element's Love–Weber stress
//! σ = −(1/(Ae·d)) Σ_c r_c ⊗ f_c over its bonds and walls, Ae = π d²/4, r_c from the centre
//! to the contact point, f_c the force on the element; [`crate::measure::element_stress`]).
//! Vectors have z = 0.
//!
//! Bond cell data: `status` (0 intact, 1 broken in tension, 2 broken in shear, 3 broken of
//! an unknown kind: a snapshot older than this output, without events.csv), `Fn` (N,
//! compression positive) and `Fs` (N, signed along t = (−n_y, n_x), n from the bond's
//! first element to its second). Values a snapshot older than this output lacks (velocity,
//! σxx, forces) are NaN ([`legacy`]).
//!
//! `run.pvd` is a ParaView collection: one `DataSet` per file with `timestep` = the
//! compressive step, `part` 0 (elements) or 1 (bonds), and the frame's εyy (`eps_yy`,
//! shortening positive) and wall σyy (`sigma_yy_mpa`) as extra attributes, which ParaView
//! ignores and scripts can read; a comment at the top says so.

pub mod legacy;
pub mod xml;

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::snapshot::{FirstCompaction, Snapshot};
use xml::{Array, Grid};

/// The folder of the frames' files, inside the output folder.
pub const DIR: &str = "vtu";
/// The collection file, inside the output folder.
pub const PVD: &str = "run.pvd";

/// The names of a frame's two files inside [`DIR`].
pub fn file_names(compressive_step: u64) -> [String; 2] {
    [
        format!("{compressive_step:06}.vtu"),
        format!("{compressive_step:06}_bonds.vtu"),
    ]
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
    entries: Vec<Entry>,
}

impl VtkSeries {
    /// A series written into `out_dir` (`vtu/` is created); zlib-compressed if `compress`.
    pub fn new(out_dir: &Path, compress: bool) -> Result<VtkSeries> {
        let dir = out_dir.join(DIR);
        std::fs::create_dir_all(&dir).map_err(|source| Error::Output { path: dir, source })?;
        Ok(VtkSeries {
            out_dir: out_dir.to_path_buf(),
            compress,
            entries: Vec::new(),
        })
    }

    /// Writes the two files of `snap`, whose bonds join the element pairs `bonds` (the
    /// lattice's, `setup.lattice.bonds`), and rewrites `run.pvd` so an interrupted run keeps
    /// a collection of the frames written so far. A second frame of the same compressive
    /// step replaces the first.
    pub fn frame(&mut self, snap: &Snapshot, bonds: &[[u32; 2]]) -> Result<()> {
        let [elems, bond_file] = file_names(snap.compressive_step);
        let dir = self.out_dir.join(DIR);
        let (elem_grid, bond_grid) = grids(snap, bonds).map_err(|message| Error::Malformed {
            what: "snapshot for the VTK frame",
            path: dir.join(&elems),
            message,
        })?;
        crate::files::write_bytes(
            &dir.join(&elems),
            &xml::unstructured_grid(&elem_grid, self.compress),
        )?;
        crate::files::write_bytes(
            &dir.join(&bond_file),
            &xml::unstructured_grid(&bond_grid, self.compress),
        )?;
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
        crate::files::write(&self.out_dir.join(PVD), &pvd(&self.entries))
    }
}

/// The text of `run.pvd` for `entries` (in increasing compressive step).
pub fn pvd(entries: &[Entry]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n\
         <!-- cbdem: timestep = compressive step; eps_yy = vertical strain (shortening positive) and \
         sigma_yy_mpa = wall stress (MPa, compression positive) of the frame; part 0 = elements \
         (points), part 1 = bonds (lines) -->\n\
         <VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for e in entries {
        let names = file_names(e.compressive_step);
        for (part, (name, file)) in ["elements", "bonds"].iter().zip(&names).enumerate() {
            s += &format!(
                "    <DataSet timestep=\"{}\" group=\"\" part=\"{part}\" name=\"{name}\" file=\"{DIR}/{file}\" eps_yy=\"{:.9e}\" sigma_yy_mpa=\"{:.6e}\"/>\n",
                e.compressive_step,
                e.eps_yy,
                e.sigma_yy * 1e-6
            );
        }
    }
    s += "  </Collection>\n</VTKFile>\n";
    s
}

/// The element and bond grids of a snapshot, or what does not fit.
fn grids(s: &Snapshot, bonds: &[[u32; 2]]) -> std::result::Result<(Grid, Grid), String> {
    let n = s.x.len();
    // An empty first_compaction is allowed: the file then says −1 for a compacted element.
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
        ("ux", s.ux.len()),
        ("uy", s.uy.len()),
        ("vx", s.vx.len()),
        ("vy", s.vy.len()),
        ("first_compaction", first_len),
    ];
    for (name, len) in per_element {
        if len != n {
            return Err(format!("{len} values of `{name}` for {n} elements"));
        }
    }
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
    let points = Array::f32("Points", 3, (0..n).flat_map(|i| [s.x[i], s.y[i], 0.0]));
    let vec3 =
        |a: &[f32], b: &[f32]| -> Vec<f32> { (0..n).flat_map(|i| [a[i], b[i], 0.0]).collect() };
    let first: Vec<i64> = if s.first_compaction.is_empty() {
        s.compactions.iter().map(|&c| -i64::from(c > 0)).collect()
    } else {
        s.first_compaction.iter().map(|&f| f as i64).collect()
    };
    let elements = Grid {
        points: points.clone(),
        n_points: n,
        connectivity: (0..n as i64).collect(),
        offsets: (1..=n as i64).collect(),
        cell_type: xml::VTK_VERTEX,
        point_data: vec![
            Array::f32("radius", 1, s.r.iter().copied()),
            Array::f32("displacement", 3, vec3(&s.ux, &s.uy)),
            Array::f32("velocity", 3, vec3(&s.vx, &s.vy)),
            Array::i32("compactions", s.compactions.iter().map(|&c| c as i32)),
            Array::u8("seed", s.seed.iter().map(|&b| b as u8)),
            Array::i64("first_compaction", first),
            Array::f32("sigma_yy", 1, s.stress_yy.iter().copied()),
            Array::f32("sigma_xx", 1, s.stress_xx.iter().copied()),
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
            Array::u8("status", s.bond_status.iter().copied()),
            Array::f32("Fn", 1, s.bond_fn.iter().copied()),
            Array::f32("Fs", 1, s.bond_fs.iter().copied()),
        ],
    };
    Ok((elements, bond_grid))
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
    let mut series = VtkSeries::new(dir, compress)?;
    for p in &paths {
        let mut snap = Snapshot::load(p)?;
        legacy::complete(&mut snap, &setup, events.as_deref(), first.as_ref());
        series.frame(&snap, &setup.lattice.bonds)?;
    }
    series.finish()
}

/// Removes the frame files (`NNNNNN.vtu`, `NNNNNN_bonds.vtu`) in `dir`, and nothing else.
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
            .map(|n| n.strip_suffix("_bonds").unwrap_or(n))
            .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()));
        if ours {
            std::fs::remove_file(&p).map_err(|source| Error::Output { path: p, source })?;
        }
    }
    Ok(())
}
