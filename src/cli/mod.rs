//! The command line's own parts (not in the library): its arguments, its progress bars, what
//! it prints.

pub mod args;
pub mod commands;
pub mod print;
pub mod progress;
