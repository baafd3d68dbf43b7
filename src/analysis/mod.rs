//! What a finished run means: band geometry and onset, lab-test fits, sweep reports.

pub mod arms;
pub mod band;
pub mod convergence;
pub mod error_check;
pub mod front_steps;
pub mod gamma_k;
pub mod lab;
pub mod limbs;
pub mod onset;
pub mod readings_report;
pub mod report_html;
pub mod run_band;
pub mod sweep_report;
pub mod tip;
pub mod tip_paths;
