//! cbdem: a bonded close-packed lattice DEM with an elliptical yield cap, for compaction bands in porous sandstone.
//!
//! # Module map
//!
//! The layers from the bottom up: each module uses only those above it in this list
//! (`tests/module_map.rs` checks the list against the modules and the order against the
//! imports; docs/architecture.md explains each layer):
//!
//! - [`base`]: the error type, the float type, files written whole, the wgpu device, picture styles, progress, signals, the build stamp.
//! - [`scene`]: the TOML scene file → a validated [`scene::Scene`], its readings (docs/model.md §9) and the rock's properties.
//! - [`model`]: the scene made ready to run: lattice, derived parameters, switches, state arrays, records, memory, servo, measurements, snapshots.
//! - [`engine`]: what a backend does each compressive step (the trait), the thread team, the one loading driver, the checkpoint, the energy guard.
//! - [`cpu`]: the CPU twins of the WGSL kernels, one function per kernel; the time step as their calls; the twin engine.
//! - [`fast`]: the fast CPU path: the twins on structure of arrays, vectorised, bit for bit the same.
//! - [`gpu`]: the WGSL kernels on wgpu: kernels, state buffers, recording, readback, ensembles.
//! - [`band`]: the band measured: segments, arms, limbs, onset, tip (pure functions of events and geometry).
//! - [`backend`]: which backend runs a scene and the [`engine::Engine`] it opens; the quasi-static cap check.
//! - [`output`]: the run folder's files, each writer beside its reader; its lock, its disk estimate, the VTK series.
//! - [`render`]: frames (wgpu discs and plotters overlays), the GIF, the plots, the final pictures.
//! - [`studies`]: runs of engines that measure: the error check, the lab, convergence, the tip's paths and decisions.
//! - [`reports`]: finished run folders compared: a sweep's report, the readings ranking, γ(k).
//! - [`run`]: a scene run into its folder, the `run` command as one call, sweeps, sweep files, Slurm.
//! - [`bench`](mod@bench): element-steps per second of the backends, `cbdem run` timed as a user runs it, one sweep timed four ways.
//!
//! # A run from Rust
//!
//! ```
//! use cbdem::model::setup::Setup;
//! use cbdem::scene::Scene;
//!
//! // A 9 × 12 lattice with the paper's four seeds, loaded for 200 compressive steps.
//! let scene = Scene::parse(
//!     "[lattice]\nrows = 9\ncolumns = 12\n[seeds]\nshape = \"diamond\"\n\
//!      [loading]\ncompressive_steps = 200\n",
//!     "tiny",
//! )?;
//! let setup = Setup::new(scene, false)?;
//! let mut engine = cbdem::fast::FastEngine::<f64>::new(&setup, 1);
//! let run = cbdem::run::folder::run(&setup, &mut engine, 200)?;
//! assert_eq!(run.rows.len(), 200);
//! // The walls have loaded the lattice: σyy is compressive and grows.
//! assert!(run.rows[199].sigma_yy > run.rows[99].sigma_yy && run.rows[99].sigma_yy > 0.0);
//! # Ok::<(), cbdem::Error>(())
//! ```

pub mod backend;
pub mod band;
pub mod base;
pub mod bench;
pub mod cpu;
pub mod engine;
pub mod fast;
pub mod gpu;
pub mod model;
pub mod output;
pub mod render;
pub mod reports;
pub mod run;
pub mod scene;
pub mod studies;

pub use base::error::{Error, Result};
