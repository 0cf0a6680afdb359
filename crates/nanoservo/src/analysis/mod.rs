//! Analysis of designed loops: margins and closed-loop poles of the linear controllers on the
//! linearised sampled loop ([`controller_margins`], [`LoopReport`]), the sliding-mode laws'
//! sampled loop linearised ([`sampled_law`](fn@sampled_law)), the proposed controller's
//! stability numbers of section 4 ([`stability_report`]), and every controller over an
//! ensemble of plausible stages ([`run_ensemble`]).

pub(crate) mod ensemble;
mod loop_margins;
mod sampled_law;
mod smc_stability;

pub use ensemble::{
    DrawnStage, Ensemble, EnsemblePlan, EnsembleSpec, EnsembleStats, NominalDesign, SampleOutcome,
    draw_stage, draw_stages, quantile, run_ensemble,
};
pub use loop_margins::{
    LoopReport, analyse, analyse_plant, controller_margins, controller_margins_on, discrete_plant,
};
pub(crate) use loop_margins::{SlopePlants, analyse_over_hysteresis};
pub use sampled_law::{
    LawPlant, LawSensing, PoleInfo, SampledLaw, SampledLawReport, SampledLoop, sampled_law,
    sampled_loop, standard_cases,
};
pub use smc_stability::{StabilityReport, emulation_spectral_radius, stability_report};
