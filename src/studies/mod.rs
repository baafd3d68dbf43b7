//! Studies: they run engines through the loading driver ([`crate::engine::drive`]) and measure what
//! comes out: the run's own error check, the virtual laboratory and its yield envelope, the convergence study, the
//! tip's force-state paths.

pub mod convergence;
pub mod decisions;
pub mod envelope;
pub mod envelope_plot;
pub mod error_check;
pub mod lab;
pub mod tip_paths;
pub mod tip_plot;
