//! Learned feedforward for periodic scans, designed from the model: iterative learning
//! control (ILC) or repetitive control (RC) on top of any feedback controller (the core's
//! [`nanoservo_core::learn`] runs it; this module designs it and runs it in closed loop).
//!
//! 1. [`process_sensitivity`]: the closed loop as the learner sees it, `P_cl`, at the bins of
//!    the period: analytic for the linear controllers, identified on a twin for the others.
//! 2. [`q_filter`] and [`design`](fn@design): a zero-phase Q-filter and the learning filter,
//!    the model's inverse over the band the Q-filter passes (at each bin the minimax inverse
//!    over a set of models: nominal, hysteresis extremes, first mode ±5 and ±10 %; `γ / P_cl`
//!    for one), the convergence condition `|Q (1 - L P_cl)| < 1` checked on the set, the
//!    Q-bandwidth chosen as the highest that keeps [`RHO_TARGET`], refusal with the reason when
//!    it cannot hold.
//! 3. [`run`](fn@run): the loop with the learner, error per iteration and after the last.
//!
//! ```
//! use nanoservo::control::{ControllerKind, DesignSource, Params, SensingMode};
//! use nanoservo::learn::{self, LearnKind, LearnSpec};
//! use nanoservo::sim::RunSpec;
//! use nanoservo::stage::StageConfig;
//!
//! // the paper's PID at 100 Hz, 30 iterations of learning on top of it
//! let (params, stage) = (Params::paper(), StageConfig::reference());
//! let spec = RunSpec::triangle(&params.reference, 100.0);
//! let o = learn::run(
//!     ControllerKind::Pid, &params, &stage, &stage, &DesignSource::default(),
//!     SensingMode::Measured, &spec, &LearnSpec::new(LearnKind::Ilc),
//! )?;
//! assert!(o.design.convergence.max_worst < 1.0);
//! assert!(o.run.metrics.max_pct < 0.1 * o.iterations[0].max_pct);
//! # Ok::<(), nanoservo::Error>(())
//! ```
//!
//! # Export
//! [`design_loop`] is the design [`run`](fn@run) uses; [`crate::export::learned_deployment`]
//! takes the same [`LearnedLoop`] to the target: the image (format version 2) carries the
//! learner's [`nanoservo_core::learn::LearnerParams`] as a section
//! ([`nanoservo_core::deploy::learner_section`]) that the core reads back exactly into a
//! [`nanoservo_core::deploy::LearnedDeployment`], and
//! [`crate::export::learned_vectors`] records the run [`run`](fn@run) simulates.

mod design;
mod filters;
pub mod process_sensitivity;
mod run;

pub use design::{CheckedModel, Convergence, LearnDesign, RHO_TARGET, design};
pub use filters::{q_filter, zero_phase_response};
pub use run::{
    IterationStats, LearnOutcome, LearnedLoop, ModelSource, design_loop, models, period_samples,
    run,
};

use crate::error::{Error, Result, Setting};

/// Iterative learning or repetitive control.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LearnKind {
    /// Trial by trial, frozen after the iterations.
    Ilc,
    /// Internal model of the period, never stops.
    Rc,
}

impl LearnKind {
    /// Both.
    pub const ALL: [LearnKind; 2] = [LearnKind::Ilc, LearnKind::Rc];

    /// Name as on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            LearnKind::Ilc => "ilc",
            LearnKind::Rc => "rc",
        }
    }
}

/// How to learn.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LearnSpec {
    /// ILC or RC.
    pub kind: LearnKind,
    /// Learning iterations (periods) before the metrics window.
    pub iterations: u32,
    /// Learning gain `γ` (`L = γ / P_cl`; 1 would cancel the nominal error in one update).
    pub gain: f64,
    /// Q-filter bandwidth (Hz, `Q = 1/2`); `None`: the highest that meets the target.
    pub q_bandwidth_hz: Option<f64>,
    /// First-mode shift (%) the design must survive, both ways (0: nominal model only).
    pub mode_uncertainty_pct: f64,
}

/// Most iterations of one run.
pub(crate) const MAX_ITERATIONS: u32 = 5000;

impl LearnSpec {
    /// `kind` with 30 iterations, gain 0.5, automatic Q-bandwidth, ±10 % first-mode
    /// uncertainty.
    pub fn new(kind: LearnKind) -> Self {
        Self {
            kind,
            iterations: 30,
            gain: 0.5,
            q_bandwidth_hz: None,
            mode_uncertainty_pct: 10.0,
        }
    }

    /// Each setting in its range.
    ///
    /// # Errors
    /// [`Error::Argument`] naming the setting.
    pub fn check(&self) -> Result<()> {
        let arg = |setting, value: String, reason: &str| {
            Err(Error::Argument {
                setting,
                value,
                reason: reason.into(),
            })
        };
        if self.iterations == 0 || self.iterations > MAX_ITERATIONS {
            return arg(
                Setting::LearnIterations,
                self.iterations.to_string(),
                &format!("must be in 1..={MAX_ITERATIONS}"),
            );
        }
        if !(self.gain.is_finite() && self.gain > 0.0 && self.gain < 2.0) {
            return arg(
                Setting::LearnGain,
                crate::error::show(self.gain),
                "must be in (0, 2): with an exact model the error contracts by |1 - gain| per iteration",
            );
        }
        if let Some(f) = self.q_bandwidth_hz {
            if !(f.is_finite() && f > 0.0) {
                return arg(
                    Setting::QBandwidth,
                    crate::error::show(f),
                    "must be a finite frequency > 0 Hz",
                );
            }
        }
        if !(self.mode_uncertainty_pct.is_finite()
            && (0.0..50.0).contains(&self.mode_uncertainty_pct))
        {
            return arg(
                Setting::Mode1Shift,
                crate::error::show(self.mode_uncertainty_pct),
                "the design's first-mode uncertainty must be in [0, 50) %",
            );
        }
        Ok(())
    }
}
