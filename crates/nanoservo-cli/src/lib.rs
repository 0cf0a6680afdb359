//! The `nanoservo` command line: the only place that knows flag names ([`main`] parses them
//! once into the library's types), and the step-cost replay behind `nanoservo bench`
//! ([`bench`]), shared with the criterion benchmark and the tests.

pub mod bench;
mod cli;

pub use cli::main;
