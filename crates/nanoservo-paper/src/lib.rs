//! The paper's application on top of the library: its evaluation protocol, Table 1, the
//! shipped results and, with the default feature `figures`, the figures, the report and the
//! one command that reproduces them all.
//!
//! | module | for |
//! |---|---|
//! | [`protocol`] | The evaluation protocol in one place (frequencies, increments, budgets, seeds) and the paper's printed Table 1 ([`protocol::paper_cell`]). |
//! | [`table1`] | Table 1: every controller at the paper's frequencies beside the paper's figures, as cells (JSON) and Markdown. |
//! | [`precomputed`] | The results that take minutes (tunings, robust tunings, ensembles, ablations), shipped with the fingerprints of their inputs: read, checked for staleness, re-run, regenerated. |
//! | [`ablations`] | The ablation variants: the proposed controller with one ingredient removed or replaced, the LSMC read both ways. |
//! | `reproduce` | Feature `figures`: every table and figure and the report into one directory (`nanoservo reproduce`). |
//!
//! Without `figures` (the Python package's configuration) the crate is the first four, without
//! a plotting stack. The figures (computed, then drawn in one shared style to PNG and SVG), the
//! report's template and the PPF+I limit are internal to `reproduce`.

#![warn(missing_docs)]
// Index loops read like the equations in the numerical kernels; iterator rewrites would not.
#![allow(clippy::needless_range_loop)]

pub mod ablations;
#[cfg(feature = "figures")]
mod figures;
mod fingerprint;
#[cfg(feature = "figures")]
mod plot;
#[cfg(feature = "figures")]
mod ppfi_limit;
pub mod precomputed;
pub mod protocol;
#[cfg(feature = "figures")]
mod report;
#[cfg(feature = "figures")]
pub mod reproduce;
pub mod table1;
