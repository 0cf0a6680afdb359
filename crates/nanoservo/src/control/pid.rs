//! The PID benchmark of section 5.3, `C(s) = kp + ki/s + kd s` (gains in sensor volts),
//! with nanoservo's derivative filter.

use super::scaling::{GAIN_BACK_OFF, StageScale, gain_back_off_rule, scale_pid_form};
use super::{
    AnyController, Built, ControllerInfo, ControllerSpec, DesignContext, Knob, Params,
    output_limits, param_err,
};
use crate::error::Result;
use crate::lti::StateSpace;
use crate::stage::StageConfig;
use crate::util::field_check::FieldCheck;
use nanoservo_core::linear::{Pid, PidParams};
use serde::{Deserialize, Serialize};

/// `[pid]`: `C(s) = kp + ki/s + kd s` (sensor volts in, amplifier volts out).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidConfig {
    /// Proportional gain (V/V).
    pub kp: f64,
    /// Integral gain (1/s).
    pub ki: f64,
    /// Derivative gain (s).
    pub kd: f64,
    /// Derivative filter corner (Hz), a nanoservo choice.
    pub derivative_cutoff_hz: f64,
}

impl PidConfig {
    /// Checks under `section` (the notch-PID embeds a PID section).
    pub(super) fn validate_as(&self, section: &str, c: &FieldCheck<'_>) -> Result<()> {
        c.non_negative(&format!("{section}.kp"), self.kp)?;
        c.non_negative(&format!("{section}.ki"), self.ki)?;
        c.non_negative(&format!("{section}.kd"), self.kd)?;
        c.positive(
            &format!("{section}.derivative_cutoff_hz"),
            self.derivative_cutoff_hz,
        )
    }

    /// The core's parameters for a stage; `context` names the section in errors.
    ///
    /// # Errors
    /// The core refuses a value (e.g. a derivative corner above Nyquist).
    pub fn core_params(&self, stage: &StageConfig, context: &str) -> Result<PidParams> {
        PidParams::new(
            self.kp,
            self.ki,
            self.kd,
            self.derivative_cutoff_hz,
            stage.sample_period_s(),
            stage.sensor_v_per_m(),
            output_limits(stage)?,
        )
        .map_err(param_err(context))
    }

    /// Scaled for another stage ([`scale_pid_form`]).
    pub(super) fn scale(&mut self, sc: &StageScale, stage: &StageConfig) {
        let corner = &mut self.derivative_cutoff_hz;
        scale_pid_form(
            [&mut self.kp, &mut self.ki, &mut self.kd, corner],
            sc,
            stage,
        );
    }

    /// One back-off step: every gain times [`GAIN_BACK_OFF`].
    pub(super) fn back_off(&mut self) {
        for g in [&mut self.kp, &mut self.ki, &mut self.kd] {
            *g *= GAIN_BACK_OFF;
        }
    }
}

/// Feedback part of a PID in sensor volts: `K = kp + I(z) + D(z)`, `u = -K y + ...`.
pub fn feedback(p: &PidParams) -> StateSpace {
    StateSpace::gain(p.kp())
        .parallel(&StateSpace::from_biquad(&p.integral_section()))
        .and_then(|k| k.parallel(&StateSpace::from_biquad(&p.derivative_section())))
        .expect("SISO sections")
}

/// The PID's knobs under `section` (`pid` or the notch-PID's), at the fields of that section.
macro_rules! pid_knobs {
    ($section:literal, $($field:ident).+) => {
        vec![
            super::knob!(concat!($section, ".kp"), $($field).+.kp, (0.25, 4.0)),
            super::knob!(concat!($section, ".ki"), $($field).+.ki, (0.25, 4.0)),
            super::knob!(concat!($section, ".kd"), $($field).+.kd, (0.25, 4.0)),
            super::knob!(
                concat!($section, ".derivative_cutoff_hz"),
                $($field).+.derivative_cutoff_hz,
                (0.2, 1.9)
            ),
        ]
    };
}
pub(super) use pid_knobs;

/// The PID's specification.
pub(crate) struct PidSpec;

/// The registry's entry.
pub(crate) static PID: PidSpec = PidSpec;

impl ControllerSpec for PidSpec {
    fn info(&self) -> &'static ControllerInfo {
        &ControllerInfo {
            name: "pid",
            label: "PID",
            summary: "PID, section 5.3: 1.5 + 6500/s + 0.0005 s with a 5 kHz derivative filter",
            paper_column: Some("pid"),
            sliding_mode: false,
            m7_instructions_per_step: [150, 150],
        }
    }
    fn build(&self, ctx: &DesignContext<'_>) -> Result<Built> {
        let p = ctx.params.pid.core_params(ctx.stage, "pid")?;
        Ok(Built {
            controller: AnyController::Pid(Pid::new(p)),
            order: None,
            design: None,
        })
    }
    fn feedback(&self, params: &Params, stage: &StageConfig) -> Result<Option<StateSpace>> {
        Ok(Some(feedback(&params.pid.core_params(stage, "pid")?)))
    }
    /// No warning: nothing the ranges and the stage checks do not already refuse.
    fn warnings(&self, _: &Params, _: &StageConfig) -> Vec<String> {
        Vec::new()
    }
    fn knobs(&self) -> Vec<Knob> {
        pid_knobs!("pid", pid)
    }
    fn validate(&self, params: &Params, file: &str) -> Result<()> {
        params.pid.validate_as("pid", &FieldCheck::new(file))
    }
    fn check_against(&self, params: &Params, stage: &StageConfig) -> Result<()> {
        params.pid.core_params(stage, "pid").map(drop)
    }
    fn scale(&self, params: &mut Params, sc: &StageScale, stage: &StageConfig) {
        params.pid.scale(sc, stage);
    }
    fn back_off(&self, params: &mut Params, _step: usize) -> String {
        params.pid.back_off();
        gain_back_off_rule()
    }
}
