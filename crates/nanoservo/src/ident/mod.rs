//! System identification (paper section 2.2, Fig. 1B, and section 3.2): open-loop experiments
//! on the virtual stage, records, frequency-response estimation, rational fitting, and
//! Bouc-Wen identification by differential evolution.

mod checks;
mod experiment;
mod fit;
mod frf;
mod hysteresis_fit;
mod identified;
mod linear_model;
mod record;
mod record_format;
mod settings;
mod structure;
mod time_grid;
mod vector_fit;

pub use experiment::{
    Chirp, HysteresisCycle, LEAD_IN_S, Sweep, rest_duration_s, run_chirp, run_chirp_with,
    run_hysteresis, run_open_loop,
};
pub use fit::sampling_factor;
pub use frf::{DANIELL_HALF_WIDTH, Estimator, FrfEstimate, estimate, output_drift};
pub use hysteresis_fit::{
    HysteresisFitReport, HysteresisModel, HysteresisSettings, element_errors_pct,
    identify_hysteresis, stage_element_in_record_units,
};
pub use identified::{
    BandError, CancellingPair, FitReport, IdentifiedModel, Tried, cancelling_pairs,
};
pub use linear_model::{fit_estimate, identify};
pub use record::Record;
pub use record_format::{ColumnRef, ColumnUse, Delimiter, ReadRecord, RecordFormat, RecordSource};
pub use settings::{DEFAULT_ITERATIONS, DelaySpec, LinearSettings, check_settings};
pub use vector_fit::{FitError, VectorFit, VectorFitSettings, fit as vector_fit};
