//! `cbdem bench --scenes SCENE --as-run`: the command as a user runs it, timed from outside.
//!
//! Each variant is `cbdem run SCENE` in a child process, frames and all, into a scratch
//! folder, repeated and interleaved (variant after variant, round after round), so that a
//! drift of the machine spreads over every variant alike. Optionally with a competing busy
//! process: a child spinning on one core for the whole measurement, as a neighbour's job on a
//! shared node would. The README's headline time is the median of the first variant.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Instant;

use crate::base::error::{Error, Result};
use crate::base::observe::Observer;

/// One way of running the scene: its name and the flags added to `cbdem run`.
#[derive(Debug, Clone)]
pub struct Variant {
    pub name: String,
    pub flags: Vec<String>,
}

/// The README's command (default threads and frames) and the variants of issue 23's table.
pub fn variants() -> Vec<Variant> {
    let v = |name: &str, flags: &[&str]| Variant {
        name: name.into(),
        flags: flags.iter().map(|s| s.to_string()).collect(),
    };
    vec![
        v("default (the README's command)", &[]),
        v("--renderer gpu", &["--renderer", "gpu"]),
        v("--renderer cpu", &["--renderer", "cpu"]),
        v("--threads 2", &["--threads", "2"]),
        v(
            "--threads 2 --frames-every 0",
            &["--threads", "2", "--frames-every", "0"],
        ),
        v("--threads 1", &["--threads", "1"]),
        v(
            "--threads 1 --frames-every 0",
            &["--threads", "1", "--frames-every", "0"],
        ),
    ]
}

/// A variant's wall times.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Timed {
    pub variant: String,
    pub flags: Vec<String>,
    pub busy: bool,
    pub seconds: Vec<f64>,
    /// Compressive steps the runs put on one thread and on the team, where the engine picked
    /// (summary.json's `thread_steps`, summed over the rounds).
    pub thread_steps: Option<[u64; 2]>,
}

impl Timed {
    fn sorted(&self) -> Vec<f64> {
        let mut s = self.seconds.clone();
        s.sort_by(f64::total_cmp);
        s
    }
    pub fn median(&self) -> f64 {
        let s = self.sorted();
        let n = s.len();
        if n % 2 == 1 {
            s[n / 2]
        } else {
            0.5 * (s[n / 2 - 1] + s[n / 2])
        }
    }
    pub fn min(&self) -> f64 {
        self.sorted()[0]
    }
    pub fn max(&self) -> f64 {
        *self.sorted().last().unwrap_or(&f64::NAN)
    }
}

/// A child that spins on one core until killed (this executable, `cbdem bench --spin`).
struct Spinner(Child);

impl Spinner {
    fn start(exe: &Path) -> Result<Spinner> {
        Command::new(exe)
            .args(["bench", "--spin"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .map(Spinner)
            .map_err(|e| Error::Output {
                path: exe.to_path_buf(),
                source: e,
            })
    }
}

impl Drop for Spinner {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Spins until the process is killed: the competing busy process of [`time_as_run`].
pub fn spin() -> ! {
    let mut x = 0u64;
    loop {
        x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
    }
}

/// Times `cbdem run scene` under each of `variants`, `repeat` rounds, into folders under
/// `scratch`, with and without (`busy`) a competing spinning process.
pub fn time_as_run(
    scene: &Path,
    variants: &[Variant],
    repeat: usize,
    busy: &[bool],
    scratch: &Path,
    observer: &dyn Observer,
) -> Result<Vec<Timed>> {
    let exe = std::env::current_exe().map_err(|e| Error::Output {
        path: PathBuf::from("cbdem"),
        source: e,
    })?;
    let mut out = Vec::new();
    for &b in busy {
        let _spinner = if b { Some(Spinner::start(&exe)?) } else { None };
        let mut timed: Vec<Timed> = variants
            .iter()
            .map(|v| Timed {
                variant: v.name.clone(),
                flags: v.flags.clone(),
                busy: b,
                seconds: Vec::new(),
                thread_steps: None,
            })
            .collect();
        for round in 0..repeat.max(1) {
            for (v, t) in variants.iter().zip(&mut timed) {
                let dir = scratch.join(format!("as_run_{}", round % 2));
                let _ = std::fs::remove_dir_all(&dir);
                let start = Instant::now();
                let o = Command::new(&exe)
                    .arg("run")
                    .arg(scene)
                    .arg("--out")
                    .arg(&dir)
                    .arg("--quiet")
                    .args(&v.flags)
                    .stdout(Stdio::null())
                    .stderr(Stdio::piped())
                    .output()
                    .map_err(|e| Error::Output {
                        path: exe.clone(),
                        source: e,
                    })?;
                let s = start.elapsed().as_secs_f64();
                if !o.status.success() {
                    return Err(Error::Output {
                        path: scene.to_path_buf(),
                        source: std::io::Error::other(format!(
                            "cbdem run {} failed: {}",
                            v.flags.join(" "),
                            String::from_utf8_lossy(&o.stderr)
                        )),
                    });
                }
                observer.note(&format!(
                    "{}{}: round {} {s:.2} s",
                    v.name,
                    if b { " (busy neighbour)" } else { "" },
                    round + 1
                ));
                t.seconds.push(s);
                if let Some([one, team]) = thread_steps(&dir) {
                    let [a, b] = t.thread_steps.unwrap_or([0, 0]);
                    t.thread_steps = Some([a + one, b + team]);
                }
            }
        }
        out.extend(timed);
    }
    let _ = std::fs::remove_dir_all(scratch.join("as_run_0"));
    let _ = std::fs::remove_dir_all(scratch.join("as_run_1"));
    Ok(out)
}

/// summary.json's `thread_steps` in the run folder `dir`, where the engine picked.
fn thread_steps(dir: &Path) -> Option<[u64; 2]> {
    let text = std::fs::read_to_string(dir.join(crate::output::summary::FILE)).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    let t = v.get("thread_steps")?.as_array()?;
    Some([t.first()?.as_u64()?, t.get(1)?.as_u64()?])
}

/// The timings as a markdown table, with the share of compressive steps the engine put on
/// one thread where it picked.
pub fn table(rows: &[Timed]) -> String {
    let mut s = String::from(
        "| command | competing busy process | runs | median (s) | min–max (s) | max/min | steps on one thread (picked) |\n|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let picked = r.thread_steps.map_or("—".to_string(), |[one, team]| {
            format!("{:.0} %", 100.0 * one as f64 / (one + team).max(1) as f64)
        });
        s += &format!(
            "| `cbdem run SCENE {}` | {} | {} | {:.2} | {:.2}–{:.2} | {:.2} | {picked} |\n",
            r.flags.join(" "),
            if r.busy { "yes" } else { "no" },
            r.seconds.len(),
            r.median(),
            r.min(),
            r.max(),
            r.max() / r.min()
        );
    }
    s
}
