//! What a finished run means: band geometry and onset, lab-test fits, sweep reports.

pub mod band;
pub mod convergence;
pub mod error_check;
pub mod lab;
pub mod readings_report;
pub mod run_band;
pub mod sweep_report;
