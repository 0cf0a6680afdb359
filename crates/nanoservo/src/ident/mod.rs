//! System identification (paper section 2.2, Fig. 1B, and section 3.2): open-loop experiments
//! on the virtual stage, records, frequency-response estimation, rational fitting, and
//! Bouc-Wen identification by differential evolution.

pub mod checks;
pub mod experiment;
pub mod fit;
pub mod frf;
pub mod hysteresis_fit;
pub mod identified;
pub mod linear_model;
pub mod record;
pub mod record_format;
pub mod settings;
pub mod structure;
pub mod time_grid;
pub mod vector_fit;

pub use experiment::{Chirp, HysteresisCycle, Sweep, run_chirp, run_hysteresis, run_open_loop};
pub use hysteresis_fit::{HysteresisModel, HysteresisSettings, identify_hysteresis};
pub use linear_model::{DelaySpec, IdentifiedModel, LinearSettings, identify};
pub use record::Record;
pub use record_format::{ColumnRef, ReadRecord, RecordFormat, RecordSource};
