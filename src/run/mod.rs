//! Runs into folders. From the bottom up (each uses only those before it;
//! `tests/module_map.rs` checks):
//!
//! - [`folder`]: a scene run into its folder: the driver with the folder's hooks.
//! - [`request`]: the `run` command as one call, from a scene file or a checkpoint.
//! - [`slurm`]: a sweep as a Slurm job array, one scene per task.
//! - [`sweep_file`]: a sweep as a table: a base scene and axes, expanded to named scenes.
//! - [`sweep`]: many scenes, one per core (or GPU ensembles), into one folder with a report.

pub mod folder;
pub mod request;
pub mod slurm;
pub mod sweep;
pub mod sweep_file;
