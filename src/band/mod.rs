//! What a run's band is, measured: pure functions of its events, its snapshots and the lattice's
//! geometry (docs/model.md §6). Nothing here runs an engine or writes a file.
//!
//! | measure | module |
//! |---|---|
//! | band segments and their angle γ to σ1 | [`segments`] |
//! | the arms about the seeds, quadrant by quadrant | [`arms`] |
//! | the band's straight limbs | [`limbs`] |
//! | the directions the front advanced in | [`front_steps`] |
//! | the onset: when the band grew past the seeds | [`onset`] |
//! | how localised the compaction is: a band or a scatter | [`localisation`] |
//! | all of them for one finished run | [`run_band`] |
//! | the band tip, compaction by compaction | [`tip`] |

pub mod arms;
pub mod front_steps;
pub mod limbs;
pub mod localisation;
pub mod onset;
pub mod run_band;
pub mod segments;
pub mod tip;
