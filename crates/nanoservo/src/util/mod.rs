//! Crate-private utilities: file reading and writing with errors that name the file, and the
//! deterministic random numbers behind sensor noise and the searches, and the fingerprint of
//! a shipped result's inputs.

pub(crate) mod field_check;
pub(crate) mod file_io;
pub(crate) mod fingerprint;
pub(crate) mod rng;
