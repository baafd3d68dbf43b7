//! Studies: they run engines through the loading driver ([`crate::drive`]) and measure what
//! comes out: the run's own error check, the virtual laboratory, the convergence study, the
//! tip's force-state paths.

pub mod convergence;
pub mod error_check;
pub mod lab;
pub mod tip_paths;
pub mod tip_plot;
