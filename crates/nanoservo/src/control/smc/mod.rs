//! The design the two sliding-mode controllers share ([`plan`]): design model, observer,
//! inverse hysteresis and the core parameters, for one stage and sensing mode; and the
//! `[smc]` section of the parameters, nanoservo's choices where the paper is silent.
//!
//! Everything here runs once, before the loop; the result feeds a `nanoservo_core::smc`
//! controller that only runs.

pub mod design_model;
pub mod observer;

pub use design_model::{
    DesignSpec, core_design_model, design_zeros, dominant_poles, ideal_linear_part, stage_design,
};
pub use observer::{ObserverMatrices, ObserverTuning, observer, observer_matrices};

use super::{Params, SensingMode, knob, output_limits, param_err};
use crate::error::Result;
use crate::stage::StageConfig;
use crate::util::field_check::FieldCheck;
use nanoservo_core::smc::{
    DisturbanceEstimate, InverseHysteresis, MAX_ORDER, Sensing, SmcCoreParams,
};
use serde::{Deserialize, Serialize};

/// `[smc]`: nanoservo's choices for the sliding-mode controllers (see
/// `data/default_parameters.toml` for each one's reason).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SmcConfig {
    /// Length unit of errors and surfaces under ideal sensing (m).
    pub ideal_position_unit_m: f64,
    /// Length unit of errors and surfaces under measured sensing (m).
    pub measured_position_unit_m: f64,
    /// Design order under measured sensing.
    pub measured_order: usize,
    /// `β` (s) under measured sensing (the printed `β` belongs to order 10).
    pub measured_beta: f64,
    /// Oustaloup band `[low, high]` (Hz).
    pub oustaloup_band_hz: [f64; 2],
    /// Oustaloup `N` (2N + 1 sections).
    pub oustaloup_n: usize,
    /// `φ3` of eq. (26), the comparison law only.
    pub phi3: f64,
    /// Observer: disturbance random-walk step (nm per sample).
    pub observer_disturbance_step_nm: f64,
    /// Observer: model-state process noise (nm per sample).
    pub observer_state_step_nm: f64,
    /// Inverse-hysteresis feedforward from the configured Bouc-Wen parameters.
    pub inverse_hysteresis: bool,
    /// Where the lumped disturbance `Δ̂` of eq. (32) comes from.
    #[serde(default)]
    pub disturbance_estimate: DisturbanceChoice,
}

/// `smc.disturbance_estimate`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DisturbanceChoice {
    /// eq. (12), the paper's time-delay estimation; under measured sensing it is the
    /// observer's disturbance estimate one sample old (see [`DisturbanceEstimate`]).
    #[default]
    Tde,
    /// The observer's current estimate (measured sensing only; an ablation).
    Observer,
    /// No disturbance estimate (an ablation).
    Off,
}

impl DisturbanceChoice {
    /// The core's choice.
    pub fn core(self) -> DisturbanceEstimate {
        match self {
            DisturbanceChoice::Tde => DisturbanceEstimate::Tde,
            DisturbanceChoice::Observer => DisturbanceEstimate::Observer,
            DisturbanceChoice::Off => DisturbanceEstimate::Off,
        }
    }
}

impl SmcConfig {
    pub(super) fn validate(&self, c: &FieldCheck<'_>, proposed_terms: usize) -> Result<()> {
        c.positive("smc.ideal_position_unit_m", self.ideal_position_unit_m)?;
        c.positive(
            "smc.measured_position_unit_m",
            self.measured_position_unit_m,
        )?;
        let terms = proposed_terms;
        if !(2..=MAX_ORDER).contains(&self.measured_order) || self.measured_order > terms + 1 {
            return Err(c.invalid(
                "smc.measured_order",
                self.measured_order,
                &format!(
                    "must be between 2 and {} (proposed.p has {terms} exponents)",
                    (terms + 1).min(MAX_ORDER),
                ),
            ));
        }
        c.positive("smc.measured_beta", self.measured_beta)?;
        let [lo, hi] = self.oustaloup_band_hz;
        c.positive("smc.oustaloup_band_hz[0]", lo)?;
        c.positive("smc.oustaloup_band_hz[1]", hi)?;
        if lo >= hi {
            return Err(c.invalid(
                "smc.oustaloup_band_hz",
                format!("[{lo}, {hi}]"),
                "needs low < high",
            ));
        }
        let max_n = nanoservo_core::filter::fractional::MAX_OUSTALOUP_N;
        if !(1..=max_n).contains(&self.oustaloup_n) {
            return Err(c.invalid(
                "smc.oustaloup_n",
                self.oustaloup_n,
                &format!("must be between 1 and {max_n}"),
            ));
        }
        c.non_negative("smc.phi3", self.phi3)?;
        c.positive(
            "smc.observer_disturbance_step_nm",
            self.observer_disturbance_step_nm,
        )?;
        c.non_negative("smc.observer_state_step_nm", self.observer_state_step_nm)
    }
}

/// The shared `[smc]` section scaled for another stage, once for both sliding-mode
/// controllers: the measured-sensing surface's `β / r_f` (its bandwidth follows the first
/// mode; `first_mode_ratio` is `r_f`, the stage's first mode over the reference's).
pub fn scale(choices: &mut SmcConfig, first_mode_ratio: f64) {
    choices.measured_beta /= first_mode_ratio;
}

/// Factor on a sliding-mode controller's observer disturbance step per back-off step (the
/// observer's bandwidth is what an unmodelled in-band mode destabilises first).
pub const OBSERVER_BACK_OFF: f64 = 0.4;
/// Factor on a sliding-mode controller's `β` every third back-off step.
pub const BETA_BACK_OFF: f64 = 1.5;

/// Back-off step `step` (from 1) of a sliding-mode controller: the observer's disturbance
/// step times [`OBSERVER_BACK_OFF`], and every third step `β` times [`BETA_BACK_OFF`];
/// returns the rule, for the notes.
pub(super) fn back_off(choices: &mut SmcConfig, step: usize) -> String {
    choices.observer_disturbance_step_nm *= OBSERVER_BACK_OFF;
    if step % 3 == 0 {
        choices.measured_beta *= BETA_BACK_OFF;
    }
    format!("observer disturbance step x {OBSERVER_BACK_OFF}, beta x {BETA_BACK_OFF} every third")
}

/// Everything a sliding-mode controller needs, for one stage and sensing mode.
#[derive(Clone, Debug)]
pub struct SmcPlan {
    /// `β` of the surfaces for this order (s).
    pub beta: f64,
    /// Design model.
    pub spec: DesignSpec,
    /// Shared core parameters.
    pub core: SmcCoreParams,
    /// What the design used.
    pub summary: DesignSummary,
}

/// The observer's tuning for `stage`: measurement noise from the sensor noise and the ADC's
/// quantisation, process noise from the `[smc]` choices.
pub fn observer_tuning(stage: &StageConfig, choices: &SmcConfig) -> ObserverTuning {
    let lsb_nm = (stage.adc.max_v - stage.adc.min_v)
        / (1u64 << stage.adc.bits) as f64
        / stage.sensor_v_per_m()
        * 1e9;
    ObserverTuning {
        noise_nm: (stage.sensor.noise_rms_nm.powi(2) + lsb_nm * lsb_nm / 12.0)
            .sqrt()
            .max(1e-3),
        disturbance_step_nm: choices.observer_disturbance_step_nm,
        state_step_nm: choices.observer_state_step_nm,
    }
}

/// Design order of the sliding-mode controllers: the paper's (one more than the printed
/// exponents) under ideal sensing, `smc.measured_order` under measured sensing.
pub fn design_order(params: &Params, sensing: SensingMode) -> usize {
    match sensing {
        SensingMode::Ideal => params.proposed.p.len() + 1,
        SensingMode::Measured => params.smc.measured_order,
    }
}

/// The shared design for `sensing` on the design stage `stage` (its mechanics, delay,
/// converters, limits and hysteresis element; identified models come as a twin, see
/// [`super::DesignSource`]). The design order is the paper's 10 under ideal sensing,
/// `smc.measured_order` under measured sensing.
///
/// # Errors
/// A design order the stage cannot give, a hysteresis element with no inverse, or a parameter
/// the core refuses.
pub fn plan(params: &Params, stage: &StageConfig, sensing: SensingMode) -> Result<SmcPlan> {
    let choices = &params.smc;
    let n = design_order(params, sensing);
    let spec = stage_design(stage, n)?;
    let t = stage.sample_period_s();
    let design = core_design_model(&spec, t)?;
    let delay = stage.timing.computational_delay_samples as usize;
    let sense = match sensing {
        SensingMode::Ideal => Sensing::Ideal,
        SensingMode::Measured => Sensing::Measured {
            observer: observer(&spec, t, delay, &observer_tuning(stage, choices))?,
            predict_steps: delay,
        },
    };
    let inverse = if choices.inverse_hysteresis {
        Some(InverseHysteresis {
            element: stage
                .bouc_wen_params()
                .map_err(param_err("stage hysteresis"))?,
            amp_gain: stage.amplifier.gain_v_per_v,
        })
    } else {
        None
    };
    if let Some(inv) = inverse {
        nanoservo_core::bouc_wen::InverseBoucWen::new(inv.element, 0.0).map_err(param_err(
            "inverse of the design stage's hysteresis element (set `[smc] inverse_hysteresis = \
             false` in a parameter file to run without it)",
        ))?;
    }
    let core = SmcCoreParams::new(design, output_limits(stage)?, sense, delay, inverse)
        .and_then(|c| {
            c.with_position_unit(match sensing {
                SensingMode::Ideal => choices.ideal_position_unit_m,
                SensingMode::Measured => choices.measured_position_unit_m,
            })
        })
        .and_then(|c| c.with_disturbance_estimate(choices.disturbance_estimate.core()))
        .map_err(param_err("sliding-mode core"))?;
    let beta = match sensing {
        SensingMode::Ideal => params.proposed.beta,
        SensingMode::Measured => choices.measured_beta,
    };
    let summary = DesignSummary::of(&spec, delay);
    Ok(SmcPlan {
        beta,
        spec,
        core,
        summary,
    })
}

/// What a sliding-mode design used, for reports (`track --json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DesignSummary {
    /// Design order `n`.
    pub order: usize,
    /// Poles `[re, im]` (rad/s), conjugates listed.
    pub poles: Vec<[f64; 2]>,
    /// Zeros of `B(s)` `[re, im]` (rad/s), conjugates listed.
    pub zeros: Vec<[f64; 2]>,
    /// Static gain of the compensated plant, linearised command (V) to position (m).
    pub static_gain_m_per_v: f64,
    /// The loop's delay the TDE and the prediction use (samples).
    pub delay_samples: usize,
    /// Time scale `ω_s` (rad/s).
    pub time_scale_rad_s: f64,
}

impl DesignSummary {
    fn of(spec: &DesignSpec, delay: usize) -> Self {
        let pairs = |v: &[crate::lti::C64]| v.iter().map(|r| [r.re, r.im]).collect();
        Self {
            order: spec.order,
            poles: pairs(spec.model.poles()),
            zeros: pairs(spec.model.zeros()),
            static_gain_m_per_v: spec.model.eval(crate::lti::C64::new(0.0, 0.0)).re,
            delay_samples: delay,
            time_scale_rad_s: spec.time_scale,
        }
    }
}

/// The sliding-mode controllers' shared knob: `β` of the measured-sensing design.
pub(super) fn beta_knob() -> super::Knob {
    knob!("smc.measured_beta", smc.measured_beta, (0.25, 4.0))
}

/// The sliding-mode controllers' shared knob: the observer's disturbance random walk.
pub(super) fn observer_knob() -> super::Knob {
    knob!(
        "smc.observer_disturbance_step_nm",
        smc.observer_disturbance_step_nm,
        (0.25, 4.0)
    )
}
