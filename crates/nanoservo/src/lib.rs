//! # nanoservo
//!
//! The standard-library side of nanoservo: the virtual piezo stage, the closed-loop simulator,
//! the controllers' designs, identification, analysis, tuning and learning, and the request
//! layer every front end uses. The real-time parts (everything inside the 20 kHz loop) are
//! [`nanoservo_core`]; the paper's evaluation is the `nanoservo-paper` crate, the command
//! line `nanoservo-cli`. This crate knows no flag and draws nothing.
//!
//! Layers run one way; a module uses only those on its left (`tests/structure.rs` checks that
//! no import cycle exists):
//!
//! ```text
//! lti, optimize, error ─▶ model ─▶ stage ─▶ sim ─▶ control ─▶ analysis, ident, export ─▶ tune, learn ─▶ front
//! ```
//!
//! ```
//! use nanoservo::{ControllerKind, LoopBuilder, Params, RunSpec, StageConfig};
//!
//! // the paper's PID on the reference stage, tracking the paper's 50 Hz triangle
//! let params = Params::paper();
//! let stage = StageConfig::reference();
//! let lp = LoopBuilder::new(ControllerKind::Pid, &params, &stage).build()?;
//! let out = lp.run(&RunSpec::triangle(&params.reference, 50.0))?;
//! println!("MAX {:.2} %, RMS {:.2} %", out.metrics.max_pct, out.metrics.rms_pct);
//! assert!(out.metrics.rms_pct < out.metrics.max_pct);
//!
//! // and its linearised loop's margins
//! let margins = nanoservo::analysis::controller_margins(ControllerKind::Pid, &params, &stage)?;
//! assert!(margins.unwrap().iter().all(|m| m.stable()));
//! # Ok::<(), nanoservo::Error>(())
//! ```
//!
//! # The public surface
//!
//! Every public item, by module (methods are their types'; `tests/structure.rs` fails when an
//! item is public and not listed here, and keeps the whole under 400):
//!
//! | module | what | items |
//! |---|---|---|
//! | [`lti`] | transfer functions, realisations, exact discretisation | `C64`, `LtiError`, `CANCELLATION_THRESHOLD`, `Zpk`, `StateSpace`, `Section`, `dare_doubling`, `Modal`, `Discretised`, `zoh`, `FohBlocks`, `foh_blocks` |
//! | [`optimize`] | bounded search | `Optimum`, `Optimizer`, `DifferentialEvolution` |
//! | [`error`] | errors that name the setting, file and field | `Error`, `Setting`, `Result`, `show`, `sig`, `ParamContext` |
//! | [`io`] | reading and writing files with errors that name them | `io_error`, `read_text`, `write_text`, `parse_toml`, `load` |
//! | [`model`] | identified models as files | `FitSummary`, `ModelFile`, `LoopFitSummary`, `HysteresisFile` |
//! | [`stage`] | the stage file, the virtual stage, twins of identified models | `StageConfig`, `StageSections`, `Timing`, `Converter`, `Amplifier`, `Hysteresis`, `Mode`, `Mechanics`, `Sensor`, `OperatingPointConfig`, `VirtualStage`, `LinearPart`, `Quantizer`, `Faults`, `Datasheet`, `Twin`, `build`, `BAND_OVER_FIRST_MODE`, `IDEAL_SENSING_RATE_HZ`, `REFERENCE_STAGE_TOML`, `EXAMPLE_STAGES_TOML` |
//! | [`sim`] | the sampled closed loop and its references | `RunSpec`, `Trace`, `RunOutcome`, `run_samples`, `check_run`, `simulate`, `MAX_PERIODS`, `ReferenceConfig`, `Shape`, `Plant`, `StagePlant` |
//! | [`control`] | the controllers: one file each, one registry | `Params`, `SensingMode`, `ControllerKind`, `ControllerSpec`, `ControllerInfo`, `DesignContext`, `Built`, `Knob`, `DesignSource`, `Setup`, `NO_SOURCE`, `LoopBuilder`, `ClosedLoop`, `output_limits`, `DEFAULT_PARAMETERS_TOML`, `PidConfig`, `PpfIConfig`, `NotchPidConfig`, `LsmcConfig`, `IrcConfig`, `ProposedConfig`, `ReachingLawChoice`, `feedback` (each linear controller's), `reaching_params`, `reaching_law`; `scaling`: `StageScale`, `first_mode_hz`, `small_signal_gain`, `GAIN_BACK_OFF`; `smc`: `SmcConfig`, `OBSERVER_BACK_OFF`, `BETA_BACK_OFF`, `DisturbanceChoice`, `scale`, `SmcPlan`, `plan`, `design_order`, `DesignSummary`, `observer_tuning`, `ObserverTuning`, `ObserverMatrices`, `observer`, `observer_matrices`, `DesignSpec`, `stage_design`, `design_zeros`, `dominant_poles`, `core_design_model`, `ideal_linear_part` |
//! | [`analysis`] | margins, stability numbers, the sampled law, ensembles | `LoopReport`, `discrete_plant`, `analyse`, `analyse_plant`, `controller_margins`, `controller_margins_on`, `StabilityReport`, `stability_report`, `emulation_spectral_radius`, `LawPlant`, `LawSensing`, `SampledLaw`, `PoleInfo`, `SampledLawReport`, `SampledLoop`, `sampled_law`, `sampled_loop`, `standard_cases`, `EnsembleSpec`, `DrawnStage`, `draw_stage`, `draw_stages`, `SampleOutcome`, `EnsembleStats`, `quantile`, `Ensemble`, `NominalDesign`, `EnsemblePlan`, `run_ensemble` |
//! | [`ident`] | a stage from its records: FRF, rational model, Bouc-Wen | `Record`, `RecordFormat`, `ColumnRef`, `Delimiter`, `ColumnUse`, `RecordSource`, `ReadRecord`, `Chirp`, `HysteresisCycle`, `rest_duration_s`, `LEAD_IN_S`, `run_chirp`, `run_chirp_with`, `run_hysteresis`, `run_open_loop`, `Estimator`, `FrfEstimate`, `estimate`, `output_drift`, `DANIELL_HALF_WIDTH`, `sampling_factor`, `VectorFitSettings`, `VectorFit`, `FitError`, `fit`, `DEFAULT_ITERATIONS`, `DelaySpec`, `LinearSettings`, `check_settings`, `identify`, `fit_estimate`, `BandError`, `FitReport`, `Tried`, `CancellingPair`, `cancelling_pairs`, `IdentifiedModel`, `HysteresisSettings`, `HysteresisFitReport`, `HysteresisModel`, `identify_hysteresis`, `stage_element_in_record_units`, `element_errors_pct` |
//! | [`export`] | a designed loop for a target, its vectors and their replay | `deployment`, `learned_deployment`, `image`, `load`, `load_learned`, `Vectors`, `vectors`, `learned_vectors`, `learned_run_steps`, `write_vectors`, `read_vectors`, `Replay`, `replay`, `MAX_VECTOR_STEPS` |
//! | [`tune`] | numerical search of a controller's parameters | `TuneSpec`, `Objective`, `RobustSpec`, `RobustStatistic`, `Tuned`, `tune`, `check_budget`, `MIN_BUDGET`, `MAX_BUDGET`, `MAX_ROBUST_SAMPLES`, `MAX_TUNE_FREQUENCIES`, `Scored`, `score`, `robust_cost`, `FAILED_STAGE_COST_PCT`, `robust_variants`, `labelled_variants`, `probe_mode_frequencies_hz`, `ROBUST_GAIN`, `PROBE_MODE_FACTORS`, `PROBE_NYQUIST_FRACTION`, `PROBE_ANTIRESONANCE_RATIO`, `VariantFigure`, `variant_figures`, `SENSITIVITY_FACTOR`, `sensitivity_warnings`, `model_band_warnings`, `hz_list`, `StartingPoint`, `default_params`, `starting_params`, `HOLD_CHECK_FREQS_HZ`, `MAX_BACK_OFF` |
//! | [`learn`] | learned feedforward (ILC, repetitive control) on any controller | `LearnKind`, `LearnSpec`, `LearnOutcome`, `IterationStats`, `ModelSource`, `LearnedLoop`, `LearnDesign`, `CheckedModel`, `Convergence`, `design`, `design_loop`, `run`, `period_samples`, `models`, `q_filter`, `zero_phase_response`, `RHO_TARGET`; `process_sensitivity`: `ProcessSensitivity`, `analytic`, `simulated` |
//! | [`front`] | the one request layer of every front end, and the `--json` documents | `DesignRequest`, `Design`, `EnsembleRequest`, `TuneRequest`, `TuneReport`, `Variants`, `TrackSetup`, `Tracked`, `reference_run`, `run`; `json`: `document`, `failure`, `failure_status`, `labelled_margins`, `start`, `track`, `identify`, `hysteresis`, `ensemble` |
//!
//! At the root, for the common case: `ControllerKind`, `ControllerSpec`, `ClosedLoop`,
//! `LoopBuilder`, `Params`, `SensingMode`, `DesignSource`, `Error`, `Result`, `Setting`,
//! `Plant`, `RunOutcome`, `RunSpec`, `Shape`, `StageConfig`, `VirtualStage`. Behind the
//! `fuzz-checks` feature (test support, not API): `fuzz_checks`, the checks the fuzz targets
//! apply.
#![warn(missing_docs)]
// Index loops read like the equations in the numerical kernels; iterator rewrites would not.
#![allow(clippy::needless_range_loop)]

pub mod analysis;
pub mod control;
pub mod error;
pub mod export;
pub mod front;
#[cfg(feature = "fuzz-checks")]
pub mod fuzz_checks;
pub mod ident;
pub mod learn;
pub mod lti;
pub mod model;
pub mod optimize;
pub mod sim;
pub mod stage;
pub mod tune;
mod util;

/// Reading, writing and parsing files with errors that name the file.
pub use util::file_io as io;

pub use control::{
    ClosedLoop, ControllerKind, ControllerSpec, DesignSource, LoopBuilder, Params, SensingMode,
};
pub use error::{Error, Result, Setting};
pub use sim::{Plant, RunOutcome, RunSpec, Shape};
pub use stage::{StageConfig, VirtualStage};
