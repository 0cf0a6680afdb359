//! Analysis of designed loops: margins and closed-loop poles of the linear controllers on the
//! linearised sampled loop ([`loop_margins`]), and the proposed controller's stability numbers
//! of section 4 and the sampled-law check ([`smc_stability`]).

pub mod loop_margins;
pub mod smc_stability;

pub use loop_margins::{
    LoopReport, analyse, analyse_over_hysteresis, controller_margins, controller_margins_on,
    discrete_plant,
};
pub use smc_stability::{StabilityReport, emulation_spectral_radius, stability_report};
