//! The sweep report's table as report.md and report.html both show it: its columns, the
//! legend above it, a row and its status cell.

/// Columns of the sweep table (report.md and report.html).
pub const COLUMNS: [&str; 17] = [
    "scene",
    "status",
    "k",
    "Ff/Fs0",
    "Fb factor",
    "arms γ",
    "limbs γ (limbs, turns at wall)",
    "γ of each segment",
    "thickness",
    "band elements (share compacted twice)",
    "central onset σyy (MPa)",
    "boundary first",
    "σxx at propagation (MPa)",
    "compactions",
    "breaks",
    "wall time (s)",
    "element-steps/s",
];

/// What the report says above its table.
pub const LEGEND: &str = "γ: angle of each band segment to σ1 (90° = perpendicular to σ1), longest first, with its length. \
    Band elements: compacted elements connected to the seeds, none at a wall; in brackets the share \
    compacted twice. Arms: γ of the first 48 non-seed compactions about the seeds. Limbs: length-weighted \
    γ of the band skeleton's straight limbs, with their count and the turns at a wall. Central onset: σyy when \
    the band first grows past the seeds (boundary compactions apart); σxx: confinement just before the first \
    regular interior compaction.";
/// A run's status as the table shows it: `complete`, or the status in bold with how far it
/// got ("**interrupted** at 818/1500"), so that a cut run never reads as a result.
pub fn status_cell(status: Option<&str>, done: Option<u64>, total: u64) -> String {
    match (status, done) {
        (Some("complete"), _) => "complete".into(),
        (Some(st), Some(done)) => format!("**{st}** at {done}/{total}"),
        (Some(st), None) => format!("**{st}**"),
        (None, _) => "**not run**".into(),
    }
}

/// One scene of a sweep report: its table row, or why its folder could not be read.
pub struct ReportRow {
    pub name: String,
    /// The run folder's status (`None`: no summary.json, the scene did not run).
    pub status: Option<String>,
    pub cells: std::result::Result<Vec<String>, String>,
}

impl ReportRow {
    /// Whether the row is a finished result.
    pub fn complete(&self) -> bool {
        self.status.as_deref() == Some("complete")
    }

    /// The status cell of a row whose folder could not be read.
    pub fn status_text(&self) -> String {
        status_cell(self.status.as_deref(), None, 0)
    }
}
