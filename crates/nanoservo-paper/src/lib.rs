//! The paper's application on top of the library: its evaluation protocol
//! ([`protocol`]: frequencies, increments, budgets in one annotated file), Table 1
//! ([`table1`]), the figures ([`figures`], computed, then drawn by [`plot`]), the report from a
//! template ([`report`]), and [`reproduce`], which runs them all.

#![warn(missing_docs)]
// Index loops read like the equations in the numerical kernels; iterator rewrites would not.
#![allow(clippy::needless_range_loop)]

pub mod ablations;
#[cfg(feature = "figures")]
pub mod figures;
mod fingerprint;
#[cfg(feature = "figures")]
pub mod plot;
pub mod ppfi_limit;
pub mod precomputed;
pub mod protocol;
#[cfg(feature = "figures")]
pub mod report;
#[cfg(feature = "figures")]
pub mod reproduce;
pub mod table1;
