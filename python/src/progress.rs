//! The library's progress and notes, told to Python while a run holds no GIL: a line on
//! `sys.stderr` (so that a notebook shows it), or a callable's `(done, total)`.

use std::sync::Mutex;
use std::time::{Duration, Instant};

use pyo3::prelude::*;

use cbdem::base::observe::{Observer, Task};

/// Lines no more often than this: a short run's steps come far faster than a terminal wants.
const EVERY: Duration = Duration::from_millis(250);

struct Current {
    what: String,
    total: u64,
    first: u64,
    work_per_unit: f64,
    work: String,
    start: Instant,
    /// When the last line was written (None: none yet for this task).
    shown: Option<Instant>,
}

pub struct Progress {
    line: bool,
    callback: Option<Py<PyAny>>,
    current: Mutex<Current>,
    /// The callback's first exception, raised once the run is over (the library's observer
    /// cannot fail).
    pub failed: Mutex<Option<PyErr>>,
}

impl Progress {
    /// `progress` as `cbdem.run` takes it: a callable, or whether to show a line.
    pub fn new(progress: &Bound<'_, PyAny>) -> PyResult<Progress> {
        let callback = progress.is_callable().then(|| progress.clone().unbind());
        let line = callback.is_none() && progress.is_truthy()?;
        Ok(Progress {
            line,
            callback,
            current: Mutex::new(Current {
                what: String::new(),
                total: 0,
                first: 0,
                work_per_unit: 0.0,
                work: String::new(),
                start: Instant::now(),
                shown: None,
            }),
            failed: Mutex::new(None),
        })
    }

    fn write(text: &str) {
        Python::attach(|py| {
            // A closed or replaced stderr loses the line, never the run.
            if let Ok(err) = py.import("sys").and_then(|s| s.getattr("stderr")) {
                let _ = err.call_method1("write", (text,));
                let _ = err.call_method0("flush");
            }
        });
    }

    fn keep_first(&self, e: PyErr) {
        let mut f = self.failed.lock().expect("not poisoned");
        if f.is_none() {
            *f = Some(e);
        }
    }
}

impl Observer for Progress {
    fn begin(&self, t: Task<'_>) {
        *self.current.lock().expect("not poisoned") = Current {
            what: t.what.into(),
            total: t.total,
            first: t.first,
            work_per_unit: t.work_per_unit,
            work: t.work.into(),
            start: Instant::now(),
            shown: None,
        };
    }

    fn progress(&self, done: u64, _label: &str) {
        // Ctrl-C while the run holds no GIL: Python's handler has only set its flag. Seen
        // here, it asks the run to stop at the end of its compressive step, with every output
        // written and the folder `interrupted`, and the KeyboardInterrupt is raised after.
        if let Err(e) = Python::attach(|py| py.check_signals()) {
            cbdem::base::interrupt::request();
            self.keep_first(e);
        }
        let total = self.current.lock().expect("not poisoned").total;
        if let Some(cb) = &self.callback {
            let interrupted = Python::attach(|py| match cb.call1(py, (done, total)) {
                Ok(_) => false,
                Err(e) => {
                    // Ctrl-C that Python delivered inside the callback: a stop, as above.
                    let ctrl_c = e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py);
                    self.keep_first(e);
                    ctrl_c
                }
            });
            if interrupted {
                cbdem::base::interrupt::request();
            }
            return;
        }
        if !self.line {
            return;
        }
        let text = {
            let mut c = self.current.lock().expect("not poisoned");
            let due = c.shown.is_none_or(|t| t.elapsed() >= EVERY) || done == c.total;
            if !due {
                return;
            }
            c.shown = Some(Instant::now());
            let rate = c.work_per_unit * done.saturating_sub(c.first) as f64
                / c.start.elapsed().as_secs_f64().max(1e-9);
            let rate = if c.work_per_unit > 0.0 {
                format!(", {rate:.2e} {}/s", c.work)
            } else {
                String::new()
            };
            format!("\r{done}/{} {}{rate}   ", c.total, c.what)
        };
        Progress::write(&text);
    }

    fn end(&self) {
        let shown = self.current.lock().expect("not poisoned").shown.take();
        if self.line && shown.is_some() {
            Progress::write("\n");
        }
    }

    fn note(&self, message: &str) {
        Progress::write(&format!("{message}\n"));
    }
}
