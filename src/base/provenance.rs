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

/// A resumed run's history as its checkpoint's writer left it, its last backend marked with
/// the build that ran it where that is not this one (`--resume-any-version`): "cpu f64 under
/// cbdem 0.1.0 (3f2a9c1d0b7e) → cpu f64", so summary.json and resolved.toml say which build
/// ran which part.
pub fn under_build(mut history: Vec<String>, written_by: &str) -> Vec<String> {
    if written_by != build() {
        if let Some(last) = history.last_mut() {
            if !last.contains(" under ") {
                last.push_str(&format!(" under {written_by}"));
            }
        }
    }
    history
}

/// The history as one label: "gpu f32 → cpu f32".
pub fn label(history: &[String]) -> String {
    history.join(" → ")
}

/// This process's command line, each argument shell-quoted where it needs it: what a run
/// folder records as the command that made it ("cbdem run scenes/a.toml --steps 300").
pub fn command() -> String {
    std::env::args_os()
        .map(|a| shell_quoted(&a.to_string_lossy()))
        .collect::<Vec<_>>()
        .join(" ")
}

/// `arg` as a POSIX shell reads it back: bare where it holds only characters no shell treats
/// specially, else in single quotes (a single quote inside written '\'').
pub fn shell_quoted(arg: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c);
    if !arg.is_empty() && arg.chars().all(plain) {
        arg.to_string()
    } else {
        format!("'{}'", arg.replace('\'', r"'\''"))
    }
}

/// The system clock's time now, in UTC, as ISO 8601 to the second ("2026-12-14T09:30:05Z").
pub fn now_utc() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs() as i64);
    iso8601_utc(secs)
}

/// Seconds since 1970-01-01T00:00:00Z as ISO 8601 in UTC. The civil date is Howard Hinnant's
/// `civil_from_days` (<http://howardhinnant.github.io/date_algorithms.html>), exact for the
/// proleptic Gregorian calendar: days are counted in 400-year eras of 146,097 days from
/// 0000-03-01, so that the leap day falls at the end of each year of the count.
pub fn iso8601_utc(secs: i64) -> String {
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_are_the_calendars() {
        // Each checked against `date -u -d @SECS`.
        for (secs, iso) in [
            (0, "1970-01-01T00:00:00Z"),
            (951_782_399, "2000-02-28T23:59:59Z"),
            (951_782_400, "2000-02-29T00:00:00Z"),
            (951_868_800, "2000-03-01T00:00:00Z"),
            (4_107_542_400, "2100-03-01T00:00:00Z"),
            (1_798_012_800, "2026-12-23T08:00:00Z"),
            (-1, "1969-12-31T23:59:59Z"),
        ] {
            assert_eq!(iso8601_utc(secs), iso, "{secs}");
        }
    }

    #[test]
    fn arguments_read_back_as_given() {
        assert_eq!(shell_quoted("--steps"), "--steps");
        assert_eq!(shell_quoted("out/a b"), "'out/a b'");
        assert_eq!(shell_quoted("it's"), r"'it'\''s'");
        assert_eq!(shell_quoted(""), "''");
    }
}
