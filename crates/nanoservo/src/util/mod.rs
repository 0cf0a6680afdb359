//! Crate-private utilities: file reading and writing with errors that name the file, and the
//! deterministic random numbers behind sensor noise and the searches.

pub(crate) mod field_check;
pub mod file_io;
pub(crate) mod rng;
