//! The paper's application on top of the library: its evaluation protocol
//! ([`protocol`]: frequencies, increments, budgets in one annotated file), Table 1
//! ([`table1`]), the figures ([`figures`], computed, then drawn by [`plot`]), the report from a
//! template ([`report`]), and [`reproduce`], which runs them all.

pub mod ablations;
pub mod figures;
pub mod plot;
pub mod ppfi_limit;
pub mod precomputed;
pub mod protocol;
pub mod report;
pub mod reproduce;
pub mod table1;
