//! A scene file's fields checked, each error naming its field, and its defaults filled in.

use std::path::Path;

use super::*;
use crate::base::error::Error;

mod walls;
use walls::resolve_walls;
pub use walls::MAX_SERVO_MOVE;

/// Checks `ok` and otherwise names the field, its value and what is allowed.
pub(super) fn check(
    ok: bool,
    field: &str,
    value: impl std::fmt::Display,
    allowed: &str,
) -> Result<()> {
    if ok {
        Ok(())
    } else {
        Err(Error::Invalid {
            field: field.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        })
    }
}

/// Upper bound of each physical field: far beyond any rock or any sensible model, but small
/// enough that the derived quantities (d³, Kn·d², …) stay finite in float64.
fn limit_of(field: &str) -> f64 {
    match field {
        "material.E" | "material.Tu" | "material.Cu" => 1e13,
        "material.rho" => 1e6,
        "material.d" => 1.0,
        "material.mu_i" | "interelement.mu_p" => 100.0,
        "interelement.Kn" | "interelement.Ks" | "walls.Kw" => 1e15,
        "interelement.Fb" | "interelement.Fs0" | "interelement.Ff" => 1e12,
        "walls.step_y" | "walls.step_x" => 1e-3,
        "walls.servo.sides" | "walls.servo.top_bottom" => 1e12,
        "loading.dt" => 1.0,
        "loading.gravity" => 1e4,
        _ => 1e6,
    }
}

fn positive(v: Option<f64>, default: f64, field: &str) -> Result<f64> {
    let x = v.unwrap_or(default);
    let max = limit_of(field);
    check(
        x.is_finite() && x > 0.0 && x <= max,
        field,
        x,
        &format!("must be a finite number > 0 and ≤ {max:e}"),
    )?;
    Ok(x)
}

fn non_negative(v: Option<f64>, default: f64, field: &str) -> Result<f64> {
    let x = v.unwrap_or(default);
    let max = limit_of(field);
    check(
        x.is_finite() && x >= 0.0 && x <= max,
        field,
        x,
        &format!("must be a finite number ≥ 0 and ≤ {max:e}"),
    )?;
    Ok(x)
}

fn optional_positive(v: Option<f64>, field: &str) -> Result<Option<f64>> {
    match v {
        None => Ok(None),
        Some(x) => positive(Some(x), x, field).map(Some),
    }
}

fn count(v: Option<i64>, default: Option<i64>, min: i64, field: &str, what: &str) -> Result<i64> {
    let x = match v.or(default) {
        Some(x) => x,
        None => {
            return Err(Error::Missing {
                field: field.to_string(),
                allowed: format!("required, {what}"),
            })
        }
    };
    check(x >= min && x <= u32::MAX as i64, field, x, what)?;
    Ok(x)
}

/// The largest scene file read: far above any real scene (a few kB), far below a memory problem.
pub const MAX_SCENE_BYTES: u64 = 1 << 20;

impl Scene {
    /// Reads and validates a scene file; the scene's name defaults to the file stem.
    pub fn load(path: &Path) -> Result<Scene> {
        Scene::from_file_text(path, &Scene::read_text(path)?)
    }

    /// A scene file's text, read no further than a scene can be.
    pub fn read_text(path: &Path) -> Result<String> {
        let io = |source| Error::Io {
            path: path.to_path_buf(),
            source,
        };
        // Read no further than a scene can be: `/dev/urandom` or a mistyped data file is
        // refused after MAX_SCENE_BYTES, not read until memory runs out.
        use std::io::Read;
        let mut bytes = Vec::new();
        std::fs::File::open(path)
            .and_then(|f| f.take(MAX_SCENE_BYTES + 1).read_to_end(&mut bytes))
            .map_err(io)?;
        if bytes.len() as u64 > MAX_SCENE_BYTES {
            return Err(Error::TooLarge {
                what: format!("scene file {}", path.display()),
                value: format!("more than {MAX_SCENE_BYTES} bytes"),
                allowed: format!(
                    "a scene file is at most {MAX_SCENE_BYTES} bytes (a scene is a few kB of TOML)"
                ),
            });
        }
        String::from_utf8(bytes).map_err(|_| {
            io(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                "not UTF-8 text: not a scene file",
            ))
        })
    }

    /// The scene of the file at `path` whose text is `text` ([`Scene::read_text`]); errors
    /// name the file.
    pub fn from_file_text(path: &Path, text: &str) -> Result<Scene> {
        if text
            .parse::<toml::Table>()
            .is_ok_and(|t| t.contains_key("sweep"))
        {
            return Err(Error::Toml {
                path: path.to_path_buf(),
                message: "a sweep file, not a scene: run it with `cbdem sweep FILE --out DIR` \
                          (`cbdem check FILE` lists its scenes)"
                    .into(),
            });
        }
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into());
        Scene::parse(text, &stem).map_err(|e| match e {
            Error::Toml { message, .. } => Error::Toml {
                path: path.to_path_buf(),
                message,
            },
            other => other,
        })
    }

    /// Parses and validates scene text; `default_name` is used when it names none.
    pub fn parse(text: &str, default_name: &str) -> Result<Scene> {
        let file: SceneFile = toml::from_str(text).map_err(|e| Error::Toml {
            path: "<text>".into(),
            message: e.to_string(),
        })?;
        Scene::resolve(file, default_name)
    }

    /// Fills in defaults and checks every value against its allowed range.
    ///
    /// The order is part of the contract: a scene with several faults reports the first in
    /// this order, and later sections use earlier ones (the lattice checks the cap's strips,
    /// the seeds are placed on the lattice).
    pub fn resolve(f: SceneFile, default_name: &str) -> Result<Scene> {
        let material = resolve_material(&f.material)?;
        let interelement = resolve_interelement(&f.interelement, &f.readings)?;
        let cap = resolve_cap(&f.cap)?;
        let lattice = resolve_lattice(&f.lattice, &cap)?;
        let seeds = resolve_seeds(&f.seeds, &lattice)?;
        let walls = resolve_walls(&f.walls, &f.readings)?;
        let loading = resolve_loading(&f.loading)?;
        let output = resolve_output(&f.output)?;
        check_readings(&f.readings)?;
        let name = resolve_name(f.name, default_name)?;
        let perturbation = resolve_perturbation(f.perturbation.as_ref())?;
        Ok(Scene {
            name,
            description: f.description.unwrap_or_default(),
            material,
            interelement,
            cap,
            lattice,
            seeds,
            walls,
            loading,
            readings: f.readings,
            output,
            perturbation,
        })
    }

    /// Whether wall `w` (in [`WALL_NAMES`] order) moves.
    pub fn wall_moves(&self, w: usize) -> bool {
        self.wall_exists(w) && self.walls.moving.iter().any(|m| m == WALL_NAMES[w])
    }

    /// Whether wall `w` is there at all.
    pub fn wall_exists(&self, w: usize) -> bool {
        w >= 2 || self.walls.sides
    }
}

fn resolve_material(m: &MaterialFile) -> Result<Material> {
    let conversion = m.conversion.unwrap_or_default();
    let nu = m.nu.unwrap_or(0.16);
    let limit = conversion.nu_limit();
    check(
        nu.is_finite() && (0.0..limit).contains(&nu),
        "material.nu",
        nu,
        &format!(
            "must be ≥ 0 and < {limit:.4} with conversion \"{}\" (ν ≥ {limit:.4} makes Ks ≤ 0)",
            match conversion {
                Conversion::ThreeD => "3d",
                Conversion::TwoD => "2d",
            }
        ),
    )?;
    Ok(Material {
        young: positive(m.young, 15e9, "material.E")?,
        nu,
        tensile: positive(m.tensile, 10e6, "material.Tu")?,
        compressive: positive(m.compressive, 180e6, "material.Cu")?,
        mu_i: non_negative(m.mu_i, 1.0, "material.mu_i")?,
        rho: positive(m.rho, 2250.0, "material.rho")?,
        d: positive(m.d, 1e-3, "material.d")?,
        conversion,
        tested_nu: {
            let t = m.tested_nu.unwrap_or(0.19);
            check(
                t.is_finite() && (0.0..1.0 / 3.0).contains(&t),
                "material.tested_nu",
                t,
                "must be ≥ 0 and < 1/3 (a single hexagonal layer needs Ks > 0)",
            )?;
            t
        },
    })
}

fn resolve_interelement(
    i: &InterelementFile,
    readings: &Readings,
) -> Result<InterelementOverrides> {
    check(
        !(readings.ks == crate::scene::readings::ShearStiffness::TestedNu && i.ks.is_some()),
        "interelement.Ks",
        i.ks.unwrap_or(0.0),
        "cannot be given with readings.ks = \"tested_nu\" (that reading sets Ks)",
    )?;
    Ok(InterelementOverrides {
        kn: optional_positive(i.kn, "interelement.Kn")?,
        ks: match i.ks {
            None => None,
            Some(x) => Some(non_negative(Some(x), x, "interelement.Ks")?),
        },
        fb: optional_positive(i.fb, "interelement.Fb")?,
        fs0: optional_positive(i.fs0, "interelement.Fs0")?,
        mu_p: match i.mu_p {
            None => None,
            Some(x) => Some(non_negative(Some(x), x, "interelement.mu_p")?),
        },
        ff: optional_positive(i.ff, "interelement.Ff")?,
        fb_factor: positive(i.fb_factor, 1.0, "interelement.fb_factor")?,
        shear: i.shear.unwrap_or(true),
        breakable: i.breakable.unwrap_or(true),
    })
}

fn resolve_cap(c: &CapFile) -> Result<Cap> {
    let k = c.k.unwrap_or(2.0);
    check(
        !k.is_nan() && k > 0.0,
        "cap.k",
        k,
        "must be > 0 (inf for a cap on Fn alone)",
    )?;
    let mut k_strips = c.k_strips.clone().unwrap_or_default();
    for (n, ks) in k_strips.iter().enumerate() {
        check(
            !ks.is_nan() && *ks > 0.0,
            &format!("cap.k_strips[{n}]"),
            ks,
            "must be > 0 (inf for a cap on Fn alone)",
        )?;
    }
    // Strips of one k are that k everywhere: the kernels then use it as the uniform k,
    // and resolved.toml says so instead of claiming strips the kernels would not see.
    let k = if !k_strips.is_empty() && k_strips.iter().all(|x| *x == k_strips[0]) {
        let uniform = k_strips[0];
        k_strips.clear();
        uniform
    } else {
        k
    };
    let epsilon = c.epsilon.unwrap_or(0.005);
    check(
        epsilon.is_finite() && epsilon > 0.0 && epsilon < 0.5,
        "cap.epsilon",
        epsilon,
        "must be > 0 and < 0.5 (radius shrink per compaction as a fraction of R0)",
    )?;
    let max_compactions = count(
        c.max_compactions,
        Some(2),
        0,
        "cap.max_compactions",
        "an integer ≥ 0",
    )? as u32;
    check(
        epsilon * max_compactions as f64 <= 0.5,
        "cap.max_compactions",
        max_compactions,
        "epsilon × max_compactions must not exceed 0.5 (an element would lose half its radius)",
    )?;
    Ok(Cap {
        enabled: c.enabled.unwrap_or(true),
        c: positive(c.c, 2.0, "cap.c")?,
        k,
        k_strips,
        epsilon,
        max_compactions,
    })
}

/// The lattice, checked also against the cap's strips, which are bands of its columns.
fn resolve_lattice(l: &LatticeFile, cap: &Cap) -> Result<LatticeSize> {
    let rows = count(
        l.rows,
        None,
        1,
        "lattice.rows",
        "an integer ≥ 1 (rows of the hexagonal packing)",
    )?;
    let columns = count(
        l.columns,
        None,
        2,
        "lattice.columns",
        "an integer ≥ 2 (elements in an even row; odd rows hold one fewer)",
    )?;
    check(
        rows.checked_mul(columns).is_some_and(|n| n <= 50_000_000),
        "lattice.rows",
        rows,
        "rows × columns must be at most 5e7 elements",
    )?;
    // A strip is a band of columns: more strips than columns would leave some with no
    // element, their k never used while resolved.toml lists it.
    check(
        cap.k_strips.len() <= columns as usize,
        "cap.k_strips",
        format!("{} strips", cap.k_strips.len()),
        &format!(
            "at most one strip per column: the lattice has {columns} columns (lattice.columns)"
        ),
    )?;
    Ok(LatticeSize {
        rows: rows as usize,
        columns: columns as usize,
    })
}

fn resolve_seeds(s: &SeedsFile, lattice: &LatticeSize) -> Result<Seeds> {
    let factor = s.factor.unwrap_or(0.1);
    check(
        factor.is_finite() && factor > 0.0,
        "seeds.factor",
        factor,
        "must be a finite number > 0 (factor on Ff of the seed elements)",
    )?;
    let mut elements = seed_elements(s, lattice)?;
    if let Some(shape) = s.shape {
        let placed = shape
            .elements(lattice.rows, lattice.columns)
            .map_err(|why| Error::Invalid {
                field: "seeds.shape".into(),
                value: format!("{shape:?}"),
                allowed: why,
            })?;
        // resolved.toml states both; a scene file gives one or the other.
        check(
            elements.is_empty() || elements == placed,
            "seeds.shape",
            format!("{shape:?}"),
            "cannot be given with different seeds.elements (one or the other)",
        )?;
        elements = placed;
    }
    Ok(Seeds {
        factor,
        elements,
        shape: s.shape,
    })
}

/// `seeds.elements` as `[row, column]` pairs, each on the lattice and listed once.
fn seed_elements(s: &SeedsFile, lattice: &LatticeSize) -> Result<Vec<[usize; 2]>> {
    let mut elements: Vec<[usize; 2]> = Vec::new();
    for (n, pair) in s
        .elements
        .clone()
        .unwrap_or_default()
        .into_iter()
        .enumerate()
    {
        let field = format!("seeds.elements[{n}]");
        check(
            pair.len() == 2,
            &field,
            format!("{pair:?}"),
            "must be a pair [row, column]",
        )?;
        let (r, col) = (pair[0], pair[1]);
        check(
            r >= 0 && (r as usize) < lattice.rows,
            &field,
            format!("[{r}, {col}]"),
            &format!("row must be in 0..{}", lattice.rows),
        )?;
        let in_row = lattice.columns - (r as usize % 2);
        check(
            col >= 0 && (col as usize) < in_row,
            &field,
            format!("[{r}, {col}]"),
            &format!("column must be in 0..{in_row} in row {r}"),
        )?;
        check(
            !elements.contains(&[r as usize, col as usize]),
            &field,
            format!("[{r}, {col}]"),
            "each seed once (this one is listed twice)",
        )?;
        elements.push([r as usize, col as usize]);
    }
    Ok(elements)
}

fn resolve_loading(l: &LoadingFile) -> Result<Loading> {
    let loading = Loading {
        compressive_steps: count(
            l.compressive_steps,
            None,
            1,
            "loading.compressive_steps",
            "an integer ≥ 1",
        )? as u64,
        substeps: count(
            l.substeps,
            Some(50),
            1,
            "loading.substeps",
            "an integer ≥ 1 (time steps per compressive step)",
        )? as u32,
        dt: positive(l.dt, 4e-8, "loading.dt")?,
        eta: non_negative(l.eta, 0.5023, "loading.eta")?,
        gravity: non_negative(l.gravity, 0.0, "loading.gravity")?,
    };
    loading.check_time_steps()?;
    Ok(loading)
}

fn resolve_output(o: &OutputFile) -> Result<Output> {
    Ok(Output {
        every: count(
            o.every,
            Some(10),
            1,
            "output.every",
            "an integer ≥ 1 (compressive steps per CSV row)",
        )? as u64,
        frames_every: count(
            o.frames_every,
            Some(500),
            0,
            "output.frames_every",
            "an integer ≥ 0 (compressive steps per frame; 0 for none)",
        )? as u64,
        vtk: o.vtk.unwrap_or(false),
        vtk_compress: o.vtk_compress.unwrap_or(true),
        color_by: o.color_by.unwrap_or(ColorBy::State),
        broken_bonds: o.broken_bonds.unwrap_or(true),
    })
}

/// The readings that cannot be combined; each reading's own section checks the rest.
fn check_readings(readings: &Readings) -> Result<()> {
    check(
        !(readings.cap_check == crate::scene::readings::CapCheck::QuasiStatic
            && readings.wall_stiffness == crate::scene::readings::WallStiffness::BoundaryLayer),
        "readings.cap_check",
        "\"quasi_static\"",
        "cannot be combined with readings.wall_stiffness = \"boundary_layer\" (a settling re-runs the compressive step, whose last time step already places the boundary layer at the next wall position)",
    )
}

/// The scene's name, which names its output folder.
fn resolve_name(name: Option<String>, default_name: &str) -> Result<String> {
    let name = name.unwrap_or_else(|| default_name.to_string());
    check(
        !name.is_empty()
            && name != "."
            && name != ".."
            && !name.contains(['/', '\\', '\0'])
            && !name.chars().any(char::is_control)
            && !name.starts_with('.'),
        "name",
        format!("{name:?}"),
        "must be a plain file name (no path separators or control characters, not starting with '.'): it names the output folder",
    )?;
    Ok(name)
}

fn resolve_perturbation(p: Option<&PerturbationFile>) -> Result<Option<Perturbation>> {
    let Some(p) = p else {
        return Ok(None);
    };
    let seed = p.seed.unwrap_or(0);
    check(seed >= 0, "perturbation.seed", seed, "an integer ≥ 0")?;
    let amplitude = p.amplitude.unwrap_or(1e-6);
    check(
        amplitude.is_finite() && amplitude > 0.0 && amplitude <= 1e-6,
        "perturbation.amplitude",
        amplitude,
        "must be > 0 and ≤ 1e-6 (a fraction of d: a perturbation, not a new packing)",
    )?;
    Ok(Some(Perturbation {
        seed: seed as u64,
        amplitude,
    }))
}
