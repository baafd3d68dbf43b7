//! The harness of the tests that need a GPU adapter (libtest-mimic, `harness = false`): each
//! test is a trial that reports `ignored` with the reason where no adapter opens, and fails
//! where `CI` is set and none opens. One probe per test binary decides: where it opens an
//! adapter, any later failure to build a GPU engine is the test's own failure.

// Each test binary that includes this module uses a part of it.
#![allow(dead_code)]

use std::sync::OnceLock;

use cbdem::gpu::{GpuContext, GpuEngine};
use cbdem::model::setup::Setup;
use libtest_mimic::{Arguments, Completion, Trial};

/// A trial stopped because no adapter opened: the probe's message.
pub struct NoAdapter(pub String);

/// What a trial's body returns: `Err` where it needs an adapter and there is none.
pub type Outcome = Result<(), NoAdapter>;

/// Opens the adapter and device the engines would open (WGPU_BACKEND and WGPU_ADAPTER_NAME
/// apply), once per test binary: its description, or why it failed.
fn probe() -> &'static Result<String, String> {
    static PROBE: OnceLock<Result<String, String>> = OnceLock::new();
    PROBE.get_or_init(|| match GpuContext::new(None) {
        Ok(c) => Ok(c.describe()),
        Err(e) => Err(e.to_string()),
    })
}

/// `Ok` where an adapter opened; the reason to ignore the trial where none did; a panic (a
/// failed trial) where none did and `CI` is set.
pub fn adapter() -> Outcome {
    match probe() {
        Ok(_) => Ok(()),
        Err(e) if std::env::var_os("CI").is_some() => {
            panic!("CI is set but the GPU backend is unavailable: {e}")
        }
        Err(e) => Err(NoAdapter(e.clone())),
    }
}

/// A GPU engine for `setup` on the default adapter: `Err` where no adapter opened; a panic
/// where one did but the engine could not be built (a shader or a limit: the test fails).
pub fn gpu(setup: &Setup) -> Result<GpuEngine, NoAdapter> {
    adapter()?;
    Ok(GpuEngine::new(setup, None)
        .unwrap_or_else(|e| panic!("the adapter opened but the GPU engine did not: {e}")))
}

/// A trial named `name` that runs `body`: passed, failed (a panic) or ignored with the
/// reason where `body` found no adapter.
pub fn trial(name: &str, body: fn() -> Outcome) -> Trial {
    Trial::ignorable_test(name, move || match body() {
        Ok(()) => Ok(Completion::Completed),
        Err(NoAdapter(why)) => Ok(Completion::ignored_with(why)),
    })
}

/// Runs the trials with the command line's filters and options (`--test-threads`, `--ignored`,
/// `--list`, …) and exits with libtest's status.
pub fn run(trials: Vec<Trial>) -> ! {
    let args = Arguments::from_args();
    if !args.list {
        if let Ok(adapter) = probe() {
            eprintln!("GPU adapter: {adapter}");
        }
    }
    let failed = libtest_mimic::run(&args, trials).has_failed();
    use std::io::Write;
    let _ = std::io::stdout().flush();
    let _ = std::io::stderr().flush();
    // Leave without the C exit handlers: Mesa's (lavapipe) now and then free twice at exit
    // while its worker threads still run ("double free or corruption", SIGABRT after every
    // trial passed: seen once in a clean-clone .ci/run), which would fail a passing run.
    unsafe { _exit(if failed { 101 } else { 0 }) }
}

extern "C" {
    fn _exit(status: i32) -> !;
}

/// `trials![a, b]`: one trial per function, named after it (`#[macro_use] mod common;`).
macro_rules! trials {
    ($($f:ident),* $(,)?) => {
        vec![$($crate::common::trial(stringify!($f), $f)),*]
    };
}
