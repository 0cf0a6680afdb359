//! Analysis of designed loops: margins and closed-loop poles of the linear controllers on the
//! linearised sampled loop ([`loop_margins`]), the sliding-mode laws' sampled loop linearised
//! ([`sampled_law`]), the proposed controller's stability numbers of section 4
//! ([`smc_stability`]), and every controller over an ensemble of plausible stages
//! ([`ensemble`]).

pub mod ensemble;
pub mod loop_margins;
pub mod sampled_law;
pub mod smc_stability;

pub use ensemble::{Ensemble, EnsemblePlan, EnsembleSpec, EnsembleStats, run_ensemble};
pub use loop_margins::{
    LoopReport, SlopePlants, analyse, analyse_over_hysteresis, analyse_plant,
    closed_loop_spectral_radius, controller_margins, controller_margins_on, discrete_plant,
    stable_over_hysteresis,
};
pub use sampled_law::{
    LawPlant, LawSensing, PoleInfo, SampledLaw, SampledLawReport, SampledLoop, law_designs,
    sampled_law, sampled_loop,
};
pub use smc_stability::{StabilityReport, emulation_spectral_radius, stability_report};
