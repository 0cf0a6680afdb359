//! Identified models of a stage as files: the linear model (written by `identify`) and the Bouc-Wen
//! element (by `identify-hysteresis`). They are data, written by the identification and read
//! by the controller designs, so they sit below both.

mod hysteresis_file;
mod model_file;

pub use hysteresis_file::{HysteresisFile, LoopFitSummary};
pub(crate) use model_file::pairs;
pub use model_file::{FitSummary, ModelFile};
