//! The `cbdem` command line: parse, call the library, print.

mod cli;

use anyhow::Result;
use clap::Parser;

use cli::args::{Cli, Command};
use cli::commands;

fn main() {
    // Die quietly on a closed pipe (`cbdem check … | head`) instead of panicking in println!.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    cbdem::base::interrupt::install();
    let code = match real_main() {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {}", chain(&e));
            1
        }
    };
    // Every output is written and closed by now (real_main's values are dropped). Leave without
    // the C exit handlers: Mesa's (lavapipe) now and then free twice at exit after a GPU run
    // (seen in a test binary: SIGABRT after all its work passed), which would turn a finished
    // run into a failed exit status.
    use std::io::Write;
    let _ = std::io::stdout().flush();
    let _ = std::io::stderr().flush();
    // SAFETY: _exit only ends the process; nothing of Rust's is left to run but destructors
    // of statics, which hold no unwritten output.
    unsafe { libc::_exit(code) }
}

/// The error and its causes, each once: a library error that names its I/O cause in its own
/// words ("cannot read scene file …: No such file …") is not followed by that cause again.
fn chain(e: &anyhow::Error) -> String {
    let mut msg = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if !msg.contains(&text) {
            if !msg.is_empty() {
                msg += ": ";
            }
            msg += &text;
        }
    }
    msg
}

fn real_main() -> Result<()> {
    match Cli::parse().command {
        Command::Run(a) => commands::run(a),
        Command::Check { scene } => commands::check(&scene),
        Command::Tip(a) => commands::tip(a),
        Command::Render(a) => commands::render(a),
        Command::Sweep(a) => commands::sweep(a),
        Command::Lab(a) => commands::lab(a),
        Command::Readings(a) => commands::readings(a),
        Command::Convergence(a) => commands::convergence(a),
        Command::Info => commands::info(),
        Command::Bench(a) => commands::bench(a),
    }
}
