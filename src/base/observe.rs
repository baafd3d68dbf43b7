//! How the library tells its caller what it is doing: it prints nothing itself, it reports
//! to an [`Observer`] (the CLI's draws progress bars and prints notes).

/// A task the library reports progress on.
#[derive(Debug, Clone, Copy)]
pub struct Task<'a> {
    /// The unit of progress ("compressive steps", "scenes").
    pub what: &'a str,
    pub total: u64,
    /// Units done before (a resumed run's checkpoint).
    pub first: u64,
    /// The work in each unit, for a rate (element-steps per compressive step; 0: none) …
    pub work_per_unit: f64,
    /// … and what that work is called ("element-steps").
    pub work: &'a str,
}

/// Receives progress and notes. Every method has a default that ignores it.
pub trait Observer: Sync {
    /// A task begins.
    fn begin(&self, _task: Task<'_>) {}
    /// `done` units are done; `label` says which, where there is something to say.
    fn progress(&self, _done: u64, _label: &str) {}
    /// The task has ended.
    fn end(&self) {}
    /// Something the user should read (a fallback, a skipped part).
    fn note(&self, _message: &str) {}
}

/// An observer that ignores everything.
pub struct Silent;
impl Observer for Silent {}
