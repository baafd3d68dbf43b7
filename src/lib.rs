//! cbdem: a bonded close-packed lattice DEM with an elliptical yield cap, for compaction bands in porous sandstone.
//!
//! Follow a scene from [`scene`] (TOML → validated scene) through [`setup`]
//! (lattice, derived parameters, switches) and [`step`] (one time step, the
//! kernels of [`cpu`] in order) to [`run`] (the loading protocol) and
//! [`report`] (the output folder).

pub mod analysis;
pub mod bench;
pub mod checkpoint;
pub mod cpu;
pub mod engine;
pub mod error;
pub mod gpu;
pub mod interrupt;
pub mod lattice;
pub mod material;
pub mod measure;
pub mod params;
pub mod pipeline;
pub mod quasi_static;
pub mod readings;
pub mod real;
pub mod render;
pub mod report;
pub mod run;
pub mod scene;
pub mod setup;
pub mod snapshot;
pub mod state;
pub mod step;
pub mod sweep;
pub mod switches;
pub mod vtk;

pub use error::{Error, Result};
