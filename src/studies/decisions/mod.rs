//! Where k decides the band (`cbdem tip --decisions`): the run is replayed on the CPU reference
//! in float64 ([`replay`]), each compaction's compressive contacts are kept as the cap check
//! read them, and [`study`] finds the decision points, where the trigger and its runner-up were
//! close in cap ratio but unlike in shear, and the k\* at which their order flips
//! ([`contest`]); it asks, for every compaction, which contact would have won at other ks from
//! the same force state (the counterfactual k), and whether the front's next candidates race on
//! Fn alone. docs/model.md §11 explains what these say about γ(k).

pub mod contest;
pub mod replay;
pub mod report;
pub mod study;
