//! The run folder's files: one module per file, its writer and its reader side by side, so
//! the schema of each file is written down once.
//!
//! | file | module |
//! |---|---|
//! | resolved.toml | [`resolved`] |
//! | stress_strain.csv | [`stress_strain`] |
//! | events.csv | [`events`] |
//! | summary.json | [`summary`] |
//! | the two CSVs while a run goes | [`stream`] |
//! | which files make a folder a run's | [`folder`] |
//! | the folder's owner while a run uses it (`.cbdem.lock`) | [`lock`] |
//! | what the run will write, against the free space | [`disk`] |

pub mod disk;
pub mod events;
pub mod folder;
pub mod lock;
pub mod resolved;
pub mod snapshots;
pub mod stream;
pub mod stress_strain;
pub mod summary;
pub mod vtk;

pub use crate::base::files::{
    create_dir, is_temp, sweep_temps, temp_beside, write, write_bytes, TEMP_SUFFIX,
};
pub(crate) use crate::base::files::{read, read_error, RUN_FILE};
