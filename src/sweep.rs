//! Many scenes at once: one per core on the CPU (or several on one GPU), each into its own folder.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::pipeline::{self, Backend};
use crate::render::FrameStyle;
use crate::scene::Scene;
use crate::setup::Setup;

/// Scene files named directly or found (non-recursively, sorted) in named folders.
pub fn scene_files(args: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for a in args {
        if a.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(a)
                .map_err(|source| Error::Read {
                    what: "scene folder",
                    path: a.clone(),
                    source,
                })?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .collect();
            found.sort();
            files.extend(found);
        } else {
            files.push(a.clone());
        }
    }
    Ok(files)
}

/// One scene's result in a sweep.
pub struct Outcome {
    pub name: String,
    pub dir: PathBuf,
    pub result: std::result::Result<crate::run::Summary, String>,
}

/// Amplitude of a replica's perturbation (fraction of d): the largest the scene format allows,
/// still a thousandth of a wall step's effect on a bond.
pub const REPLICA_AMPLITUDE: f64 = 1e-6;

/// The scene itself, or with `replicas` > 0 that many copies named `<name>_r<seed>`, each with
/// its own reproducible perturbation (seeds 1..=replicas).
pub fn replicate(scene: Scene, replicas: u32) -> Vec<Scene> {
    if replicas == 0 {
        return vec![scene];
    }
    (1..=replicas as u64)
        .map(|seed| {
            let mut s = scene.clone();
            s.name = format!("{}_r{seed}", scene.name);
            s.perturbation = Some(crate::scene::Perturbation {
                seed,
                amplitude: REPLICA_AMPLITUDE,
            });
            s
        })
        .collect()
}

/// The base scene name of a replica folder (`small_k2_r3` → `small_k2`), or the name itself.
pub fn replica_base(name: &str) -> &str {
    match name.rsplit_once("_r") {
        Some((base, seed)) if !seed.is_empty() && seed.bytes().all(|b| b.is_ascii_digit()) => base,
        _ => name,
    }
}

/// Runs every scene (each as `replicas` perturbed copies when > 0) into `out/<name>/` with
/// `jobs` scenes at a time (the longest first), each on one thread; `done(name, k, n)` is
/// called as each finishes.
pub fn run_all(
    files: &[PathBuf],
    out: &Path,
    backend: &Backend,
    jobs: usize,
    replicas: u32,
    force: bool,
    done: &(dyn Fn(&str, usize, usize) + Sync),
) -> Result<Vec<Outcome>> {
    let mut setups = Vec::new();
    let mut names = std::collections::HashMap::<String, PathBuf>::new();
    for f in files {
        let scene = Scene::load(f)?;
        if let Some(other) = names.insert(scene.name.clone(), f.clone()) {
            return Err(Error::DuplicateName {
                name: scene.name,
                first: other,
                second: f.clone(),
            });
        }
        for scene in replicate(scene, replicas) {
            setups.push(Setup::new(scene, false)?);
        }
    }
    for s in &setups {
        pipeline::claim_folder(&out.join(&s.scene.name), force)?;
    }
    let mut order: Vec<usize> = (0..setups.len()).collect();
    let cost = |s: &Setup| s.lattice.len() as u64 * s.time_steps(s.scene.loading.compressive_steps);
    order.sort_by_key(|&i| std::cmp::Reverse(cost(&setups[i])));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| Error::Gpu(format!("cannot start {jobs} sweep threads: {e}")))?;
    let finished = AtomicUsize::new(0);
    let n = setups.len();
    let mut outcomes: Vec<(usize, Outcome)> = pool.install(|| {
        order
            .par_iter()
            .with_max_len(1)
            .map(|&i| {
                let setup = &setups[i];
                let dir = out.join(&setup.scene.name);
                if crate::interrupt::requested() {
                    return (
                        i,
                        Outcome {
                            name: setup.scene.name.clone(),
                            dir,
                            result: Err("not run: the sweep was interrupted".into()),
                        },
                    );
                }
                let result = pipeline::engine(setup, backend)
                    .and_then(|mut engine| {
                        pipeline::run_to_folder(
                            setup,
                            engine.as_mut(),
                            setup.scene.loading.compressive_steps,
                            setup.scene.output.frames_every,
                            FrameStyle::default(),
                            &dir,
                            |_| {},
                        )
                    })
                    .map(|(o, _)| o.summary)
                    .map_err(|e| e.to_string());
                done(
                    &setup.scene.name,
                    finished.fetch_add(1, Ordering::Relaxed) + 1,
                    n,
                );
                (
                    i,
                    Outcome {
                        name: setup.scene.name.clone(),
                        dir,
                        result,
                    },
                )
            })
            .collect()
    });
    outcomes.sort_by_key(|(i, _)| *i);
    Ok(outcomes.into_iter().map(|(_, o)| o).collect())
}
