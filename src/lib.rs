//! cbdem: a bonded close-packed lattice DEM with an elliptical yield cap, for compaction bands in porous sandstone.
//!
//! # Module map
//!
//! In the order a run meets them, from the scene file to the output folder (one line each;
//! `tests/module_map.rs` checks that this list and the modules are the same):
//!
//! - [`scene`]: the TOML scene file → a validated [`scene::Scene`], every default filled in.
//! - [`readings`]: the scene's readings, where the paper leaves a choice (docs/model.md §9).
//! - [`material`]: rock properties → interelement stiffnesses and strengths.
//! - [`lattice`]: the hexagonal close packing, its bonds and named elements.
//! - [`params`]: everything derived before a run: mass, wall stiffness, critical dt.
//! - [`switches`]: the one list of kernel features a scene compiles out.
//! - [`memory`]: the memory a scene needs, estimated before the run, against what is available.
//! - [`setup`]: a scene made ready to run (lattice, derived values, switches, seeds).
//! - [`servo`]: stress-controlled walls, their recorded path (beyond the paper).
//! - [`records`]: the records every layer passes: events, rows, a backend's state in its precision.
//! - [`real`]: the float type the kernels are generic over (f64 reference, f32 as the GPU).
//! - [`state`]: the state arrays both backends hold, with their WGSL twins.
//! - [`backend`]: which backend runs a scene, and the [`engine::Engine`] it opens.
//! - [`engine`]: what a backend does each compressive step (the trait), and the engines' shared helpers.
//! - [`drive`]: the one loading driver: move the walls, run the substeps, measure, guard.
//! - [`team`]: a fixed team of threads: shares of the items, the barrier between phases.
//! - [`cpu`]: the CPU twins of the WGSL kernels, one function per kernel; the time step as their calls; the twin engine.
//! - [`fast`]: the fast CPU path: the twins on structure of arrays, vectorised, bit for bit the same.
//! - [`device`]: the wgpu adapter and device, shared by the kernels and the frames.
//! - [`gpu`]: the WGSL kernels on wgpu: kernels, state buffers, recording, readback.
//! - [`quasi_static`]: the `quasi_static` cap check, one failure at a time on a settled state.
//! - [`measure`]: wall stresses, strains, energies and counts of a state.
//! - [`guard`]: the energy guard that stops a run-away loading.
//! - [`interrupt`]: Ctrl-C, SIGTERM and SIGHUP end a run at its compressive step.
//! - [`checkpoint`]: a run's state saved mid-run, and resumed from.
//! - [`files`]: files written whole through a temporary and a rename, read with errors naming them.
//! - [`snapshot`]: what a picture needs of one moment, saved for re-rendering.
//! - [`style`]: what a run's pictures show (the colours, the bonds, the width).
//! - [`band`]: the band measured: segments, arms, limbs, onset, tip (pure functions of events and geometry).
//! - [`render`]: frames (wgpu discs and plotters overlays), the GIF, the plots, the final order and analysis pictures.
//! - [`vtk`]: the VTK series of a run (`vtu/`, `run.pvd`) for ParaView.
//! - [`studies`]: runs of engines that measure: the error check, the lab, convergence, the tip's paths.
//! - [`output`]: the run folder's files, each writer beside its reader; its lock and disk estimate.
//! - [`provenance`]: the build (version, git commit) every checkpoint and summary carries.
//! - [`run_folder`]: a scene run into its folder: the driver with the folder's hooks.
//! - [`run_scene`]: the `run` command as one call, from a scene file or a checkpoint.
//! - [`reports`]: finished run folders compared: a sweep's report, the readings ranking, γ(k).
//! - [`sweep`]: many scenes, one per core (or GPU ensembles), into one folder with a report.
//! - [`sweep_file`]: a sweep as a table: a base scene and axes, expanded to named scenes.
//! - [`sweep_bench`]: one sweep timed four ways in one run (CPU f64/f32, GPU engines, GPU ensembles).
//! - [`slurm`]: a sweep as a Slurm job array, one scene per task.
//! - [`bench`]: element-steps per second of the backends.
//! - [`bench_as_run`]: `cbdem run` timed as a user runs it, frames included, in variants.
//! - [`observe`]: how the library reports progress and notes (it prints nothing).
//! - [`error`]: the error type; every message names its field, step or limit.

pub mod backend;
pub mod band;
pub mod bench;
pub mod bench_as_run;
pub mod checkpoint;
pub mod cpu;
pub mod device;
pub mod drive;
pub mod engine;
pub mod error;
pub mod fast;
pub mod files;
pub mod gpu;
pub mod guard;
pub mod interrupt;
pub mod lattice;
pub mod material;
pub mod measure;
pub mod memory;
pub mod observe;
pub mod output;
pub mod params;
pub mod provenance;
pub mod quasi_static;
pub mod readings;
pub mod real;
pub mod records;
pub mod render;
pub mod reports;
pub mod run_folder;
pub mod run_scene;
pub mod scene;
pub mod servo;
pub mod setup;
pub mod slurm;
pub mod snapshot;
pub mod state;
pub mod studies;
pub mod style;

pub mod sweep;
pub mod sweep_bench;
pub mod sweep_file;
pub mod switches;
pub mod team;
pub mod vtk;

pub use error::{Error, Result};
