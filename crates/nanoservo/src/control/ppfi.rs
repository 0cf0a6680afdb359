//! The PPF+I benchmark of section 5.3: positive position feedback damping in positive feedback
//! on the measured position, with integral tracking around it.

use super::scaling::{GAIN_BACK_OFF, StageScale, gain_back_off_rule};
use super::{
    AnyController, Built, ControllerInfo, ControllerSpec, DesignContext, Knob, Params, knob,
    output_limits, param_err,
};
use crate::error::Result;
use crate::lti::StateSpace;
use crate::stage::StageConfig;
use crate::util::field_check::{FieldCheck, toml_list};
use nanoservo_core::linear::{PpfI, PpfIParams};
use serde::{Deserialize, Serialize};

/// `[ppf_i]`: `C_PPF(s) = num(s)/den(s)` in positive feedback, integral gain `ki`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PpfIConfig {
    /// PPF numerator, descending powers of s (at most 3 coefficients).
    pub ppf_num: Vec<f64>,
    /// PPF denominator, descending powers of s (exactly 3 coefficients).
    pub ppf_den: Vec<f64>,
    /// Integral gain (1/s).
    pub ki: f64,
}

impl PpfIConfig {
    fn validate(&self, c: &FieldCheck<'_>) -> Result<()> {
        if self.ppf_num.is_empty() || self.ppf_num.len() > 3 {
            return Err(c.invalid(
                "ppf_i.ppf_num",
                toml_list(&self.ppf_num),
                "needs 1 to 3 coefficients",
            ));
        }
        if self.ppf_den.len() != 3 {
            return Err(c.invalid(
                "ppf_i.ppf_den",
                toml_list(&self.ppf_den),
                "needs exactly 3 coefficients",
            ));
        }
        for (i, v) in self.ppf_num.iter().enumerate() {
            c.finite(&format!("ppf_i.ppf_num[{i}]"), *v)?;
        }
        for (i, v) in self.ppf_den.iter().enumerate() {
            c.finite(&format!("ppf_i.ppf_den[{i}]"), *v)?;
        }
        c.non_negative("ppf_i.ki", self.ki)
    }

    /// Numerator right-aligned as `[n2, n1, n0]`.
    pub fn num3(&self) -> [f64; 3] {
        let mut out = [0.0; 3];
        let k = self.ppf_num.len().min(3);
        out[3 - k..].copy_from_slice(&self.ppf_num[self.ppf_num.len() - k..]);
        out
    }
    /// Denominator as `[d2, d1, d0]`.
    pub fn den3(&self) -> [f64; 3] {
        let mut out = [0.0; 3];
        out.copy_from_slice(&self.ppf_den[..3]);
        out
    }

    /// The core's parameters for a stage.
    ///
    /// # Errors
    /// The core refuses a value (a PPF denominator without positive coefficients).
    pub fn core_params(&self, stage: &StageConfig) -> Result<PpfIParams> {
        PpfIParams::new(
            self.num3(),
            self.den3(),
            self.ki,
            stage.sample_period_s(),
            stage.sensor_v_per_m(),
            output_limits(stage)?,
        )
        .map_err(param_err("ppf_i"))
    }
}

/// Feedback part of the PPF+I in sensor volts: `u = I (r - y) + P y`, so `K = I(z) - P(z)`.
pub fn feedback(p: &PpfIParams) -> StateSpace {
    StateSpace::from_biquad(&p.integral_section())
        .parallel(&StateSpace::from_biquad(&p.ppf_section()).scaled(-1.0))
        .expect("SISO sections")
}

/// The PPF+I's specification.
pub(crate) struct PpfISpec;

/// The registry's entry.
pub(crate) static PPFI: PpfISpec = PpfISpec;

impl ControllerSpec for PpfISpec {
    fn info(&self) -> &'static ControllerInfo {
        &ControllerInfo {
            name: "ppfi",
            label: "PPF+I",
            summary: "PPF damping + integral tracking, section 5.3",
            paper_column: Some("ppfi"),
            sliding_mode: false,
            m7_instructions_per_step: [150, 150],
        }
    }
    fn build(&self, ctx: &DesignContext<'_>) -> Result<Built> {
        let p = ctx.params.ppf_i.core_params(ctx.stage)?;
        Ok(Built {
            controller: AnyController::PpfI(PpfI::new(p)),
            order: None,
            design: None,
        })
    }
    fn feedback(&self, params: &Params, stage: &StageConfig) -> Result<Option<StateSpace>> {
        Ok(Some(feedback(&params.ppf_i.core_params(stage)?)))
    }
    /// No warning: nothing the ranges and the stage checks do not already refuse.
    fn warnings(&self, _: &Params, _: &StageConfig) -> Vec<String> {
        Vec::new()
    }
    fn knobs(&self) -> Vec<Knob> {
        vec![
            Knob {
                name: "ppf_i.ppf_num (gain)",
                get: |p| *p.ppf_i.ppf_num.last().unwrap_or(&1.0),
                set: |p, v| {
                    if let Some(x) = p.ppf_i.ppf_num.last_mut() {
                        *x = v
                    }
                },
                factors: (0.25, 4.0),
            },
            Knob {
                name: "ppf_i.ppf_den[1] (2 zeta w)",
                get: |p| p.ppf_i.ppf_den[1],
                set: |p, v| p.ppf_i.ppf_den[1] = v,
                factors: (0.25, 4.0),
            },
            Knob {
                name: "ppf_i.ppf_den[2] (w^2)",
                get: |p| p.ppf_i.ppf_den[2],
                set: |p, v| p.ppf_i.ppf_den[2] = v,
                factors: (0.25, 4.0),
            },
            knob!("ppf_i.ki", ppf_i.ki, (0.25, 4.0)),
        ]
    }
    fn validate(&self, params: &Params, file: &str) -> Result<()> {
        params.ppf_i.validate(&FieldCheck::new(file))
    }
    fn check_against(&self, params: &Params, stage: &StageConfig) -> Result<()> {
        params.ppf_i.core_params(stage).map(drop)
    }
    /// `C_PPF(s) = b/(s² + a1 s + a0)`: `ω² = a0` times `r_f²`, the static gain `b/a0` over
    /// `r_g`; `ki r_f/r_g`.
    fn scale(&self, params: &mut Params, sc: &StageScale, _stage: &StageConfig) {
        let (rf, rg) = (sc.first_mode_ratio, sc.gain_ratio);
        let c = &mut params.ppf_i;
        let den = &mut c.ppf_den;
        if den.len() == 3 {
            den[1] *= rf;
            den[2] *= rf * rf;
        }
        let n = c.ppf_num.len();
        for (i, b) in c.ppf_num.iter_mut().enumerate() {
            // coefficient of s^(n-1-i) against s^0 of the denominator
            *b *= rf.powi(2 - (n - 1 - i) as i32) / rg;
        }
        c.ki *= rf / rg;
    }
    fn back_off(&self, params: &mut Params, _step: usize) -> String {
        let c = &mut params.ppf_i;
        c.ki *= GAIN_BACK_OFF;
        for b in &mut c.ppf_num {
            *b *= GAIN_BACK_OFF;
        }
        gain_back_off_rule()
    }
}
