//! Reports: they read finished run folders and write what a reader compares across runs: a
//! sweep's report.md, report.html, summary.csv and contact sheet, the readings ranking, γ(k).

pub mod gamma_k;
pub mod readings_report;
pub mod report_html;
pub mod report_table;
pub mod summary_csv;
pub mod sweep_report;
