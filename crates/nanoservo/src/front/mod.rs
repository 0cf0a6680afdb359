//! The one request layer for every front end (the command line, the Python package): what a
//! user asked, resolved into what to run, and the documents of the results. A front end
//! parses its own syntax (flags, keywords) into these types, calls them, and prints; the
//! rules that decide what runs (the design stage and its parameters, the defaults, each
//! refusal) are written here once.
//!
//! | file | what |
//! |---|---|
//! | [`design`] | [`DesignRequest`] -> [`Design`]: the design stage and the parameters to design with; the ideal-sensing refusal of identified models |
//! | [`track`] | one tracking run ([`TrackSetup`] -> [`Tracked`]) |
//! | [`ensemble`] | [`EnsembleRequest`]: the stages, controllers and frequencies of an ensemble |
//! | [`tune`] | [`TuneRequest`] -> [`TuneReport`]: a tuning and what is known about its result |
//! | [`json`] | every `--json` document, one shape: `command`, `status`, `warnings`, then the result |

pub mod design;
pub mod ensemble;
pub mod json;
pub mod track;
pub mod tune;

pub use design::{Design, DesignRequest};
pub use ensemble::EnsembleRequest;
pub use track::{TrackSetup, Tracked};
pub use tune::{TuneReport, TuneRequest, Variants};
