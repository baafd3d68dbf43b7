//! The model a scene becomes before it runs. From the bottom up (each uses only those before
//! it; `tests/module_map.rs` checks):
//!
//! - [`lattice`]: the hexagonal close packing, its bonds and named elements.
//! - [`params`]: everything derived before a run: mass, wall stiffness, critical dt.
//! - [`state`]: the state arrays every backend holds, with their WGSL twins.
//! - [`switches`]: the one list of kernel features a scene compiles out.
//! - [`records`]: the records every layer passes: events, rows, a backend's state in its precision.
//! - [`memory`]: the memory a scene needs, estimated before the run, against what is available.
//! - [`servo`]: stress-controlled walls, their recorded path (beyond the paper).
//! - [`setup`]: a scene made ready to run (lattice, derived values, switches, seeds).
//! - [`measure`]: wall stresses, strains, energies and counts of a state.
//! - [`snapshot`]: what a picture needs of one moment, saved for re-rendering.

pub mod lattice;
pub mod measure;
pub mod memory;
pub mod params;
pub mod records;
pub mod servo;
pub mod setup;
pub mod snapshot;
pub mod state;
pub mod switches;
