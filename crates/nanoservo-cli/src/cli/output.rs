//! Every write of the command line goes through here, checked.
//!
//! - Standard output: a failed write is an error ([`CliError::Output`], exit status 1 with a
//!   message on stderr), so output lost to a full disk or a closed file is never reported as
//!   a success; a closed pipe (`nanoservo table1 | head -1`) is [`CliError::BrokenPipe`]: the
//!   run stops quietly with status 141 (128 + SIGPIPE, what `cat` or `yes` report there), so
//!   `set -o pipefail` still sees that the output was cut.
//! - Standard error: progress lines and messages. A failed write there is ignored (there is
//!   nowhere left to report it; the exit status still tells), and never panics, from any
//!   thread (`eprintln!` panics on a failed write, and a panic in a worker thread of
//!   `reproduce` aborted the process).

use super::{CliError, CliResult};
use std::fmt::Arguments;
use std::io::Write;

/// Write `args` and a newline to stdout.
///
/// # Errors
/// [`CliError::BrokenPipe`] on a closed pipe, [`CliError::Output`] on any other failure.
pub fn line(args: Arguments<'_>) -> CliResult {
    let mut o = std::io::stdout().lock();
    o.write_fmt(args)
        .and_then(|()| o.write_all(b"\n"))
        .map_err(CliError::from_stdout)
}

/// Write `args` to stdout, no newline.
///
/// # Errors
/// As [`line`].
pub fn raw(args: Arguments<'_>) -> CliResult {
    std::io::stdout()
        .lock()
        .write_fmt(args)
        .map_err(CliError::from_stdout)
}

/// Flush stdout (at exit: what a line buffer still holds).
///
/// # Errors
/// As [`line`].
pub fn flush() -> CliResult {
    std::io::stdout()
        .lock()
        .flush()
        .map_err(CliError::from_stdout)
}

/// Write `args` and a newline to stderr, ignoring a failure (see the module's notes).
pub fn err_line(args: Arguments<'_>) {
    let mut e = std::io::stderr().lock();
    let _ = e.write_fmt(args).and_then(|()| e.write_all(b"\n"));
}

impl CliError {
    fn from_stdout(e: std::io::Error) -> Self {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            CliError::BrokenPipe
        } else {
            CliError::Output(e)
        }
    }
}
