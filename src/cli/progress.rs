//! The command line's observer: an indicatif progress bar (hidden off a terminal or with
//! `--quiet`) and notes on stderr.

use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::Instant;

use cbdem::base::observe::{Observer, Task};

/// Progress of one task at a time, with its rate of work where the task has one.
pub struct Bar {
    bar: indicatif::ProgressBar,
    quiet: bool,
    /// The current task: when it began, the units it started after, its total, its work per
    /// unit and the work's name.
    task: Mutex<(Instant, u64, u64, f64, String)>,
}

impl Bar {
    pub fn new(quiet: bool) -> Bar {
        let shown = !quiet && std::io::stderr().is_terminal();
        Bar {
            bar: if shown {
                indicatif::ProgressBar::new(0)
            } else {
                indicatif::ProgressBar::hidden()
            },
            quiet,
            task: Mutex::new((Instant::now(), 0, 0, 0.0, String::new())),
        }
    }
}

impl Observer for Bar {
    fn begin(&self, t: Task<'_>) {
        *self.task.lock().expect("not poisoned") = (
            Instant::now(),
            t.first,
            t.total,
            t.work_per_unit,
            t.work.into(),
        );
        self.bar.set_length(t.total);
        self.bar.set_position(t.first);
        let what = t.what;
        self.bar.set_style(
            indicatif::ProgressStyle::with_template(&format!(
                "{{spinner}} [{{elapsed_precise}}] {{bar:40}} {{pos}}/{{len}} {what}, ETA {{eta}} {{msg}}"
            ))
            .expect("valid template"),
        );
    }

    fn progress(&self, done: u64, label: &str) {
        self.bar.set_position(done);
        let (start, first, total, per, work) = self.task.lock().expect("not poisoned").clone();
        if per > 0.0 {
            let rate =
                per * done.saturating_sub(first) as f64 / start.elapsed().as_secs_f64().max(1e-9);
            self.bar.set_message(format!("{rate:.2e} {work}/s"));
        } else if !label.is_empty() {
            self.bar.set_message(label.to_string());
            if self.bar.is_hidden() && !self.quiet {
                eprintln!("[{done}/{total}] {label}");
            }
        }
    }

    fn end(&self) {
        self.bar.finish_and_clear();
    }

    fn note(&self, message: &str) {
        self.bar.suspend(|| eprintln!("{message}"));
    }
}
