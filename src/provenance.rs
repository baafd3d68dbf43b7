//! What built a result: cbdem's version and the git commit it was built from (by build.rs),
//! carried by every checkpoint and summary. A checkpoint of another build is refused unless
//! the user says otherwise (`--resume-any-version`): a change of physics between builds would
//! otherwise splice two models into one run unseen.

/// The crate's version.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The git commit of the build (12 hex digits), or "unknown" when built outside a git checkout.
pub const COMMIT: &str = env!("CBDEM_GIT_COMMIT");

/// "cbdem 0.1.0 (3f2a9c1d0b7e)": the build, as checkpoints and summaries record it.
pub fn build() -> String {
    format!("cbdem {VERSION} ({COMMIT})")
}

/// A backend history with `backend` appended where it is not already the last: the backends
/// a run went through, resumed from one to the next ("gpu f32 → cpu f32").
pub fn extend(mut history: Vec<String>, backend: &str) -> Vec<String> {
    if history.last().map(String::as_str) != Some(backend) {
        history.push(backend.to_string());
    }
    history
}

/// The history as one label: "gpu f32 → cpu f32".
pub fn label(history: &[String]) -> String {
    history.join(" → ")
}
