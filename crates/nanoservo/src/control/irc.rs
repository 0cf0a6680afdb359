//! IRC with integral tracking, beyond the paper: the damping-plus-tracking baseline of the
//! nanopositioning literature (Aphale, Fleming & Moheimani 2007; Fleming, Aphale & Moheimani
//! 2010; see [`nanoservo_core::linear::irc`] for the formulation and the citations), beside
//! the PPF+I of section 5.3.

use super::scaling::{GAIN_BACK_OFF, StageScale, gain_back_off_rule};
use super::{
    AnyController, Built, ControllerInfo, ControllerSpec, DesignContext, Knob, Params, knob,
    output_limits, param_err,
};
use crate::error::Result;
use crate::lti::StateSpace;
use crate::stage::StageConfig;
use crate::util::field_check::FieldCheck;
use nanoservo_core::linear::{Irc, IrcParams};
use serde::{Deserialize, Serialize};

/// `[irc]`: `u = F(s) [y + (kp + ki/s)(r - y)]`, `F(s) = k/(s + k |D|)` (sensor volts).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IrcConfig {
    /// `k` of the damping integrator `C(s) = -k/s` (rad/s).
    pub damping_gain: f64,
    /// Feedthrough `D` (V/V, negative; `G(0) + D < 0` at every hysteresis slope).
    pub feedthrough: f64,
    /// Tracking proportional gain (V/V): with `ki/kp` at the pole the damping loop induces,
    /// `k (|D| - G(0))`, its zero cancels that pole (Russell, Fleming & Aphale 2014).
    pub kp: f64,
    /// Tracking integral gain (1/s).
    pub ki: f64,
}

impl IrcConfig {
    fn validate(&self, c: &FieldCheck<'_>) -> Result<()> {
        c.positive("irc.damping_gain", self.damping_gain)?;
        c.finite("irc.feedthrough", self.feedthrough)?;
        if self.feedthrough >= 0.0 {
            return Err(c.invalid(
                "irc.feedthrough",
                crate::error::show(self.feedthrough),
                "must be negative (IRC needs G(0) + D < 0)",
            ));
        }
        c.non_negative("irc.kp", self.kp)?;
        c.non_negative("irc.ki", self.ki)
    }

    /// The core's parameters for a stage.
    ///
    /// # Errors
    /// The core refuses a value (a damping corner above Nyquist).
    pub fn core_params(&self, stage: &StageConfig) -> Result<IrcParams> {
        IrcParams::new(
            self.damping_gain,
            self.feedthrough,
            self.kp,
            self.ki,
            stage.sample_period_s(),
            stage.sensor_v_per_m(),
            output_limits(stage)?,
        )
        .map_err(param_err("irc"))
    }
}

/// Feedback part in sensor volts: `u = F (1 - T) y + F T r` with the tracking controller
/// `T = kp + I`, so `K = F (T - 1)`.
pub fn feedback(p: &IrcParams) -> StateSpace {
    StateSpace::from_biquad(&p.integral_section())
        .parallel(&StateSpace::gain(p.kp() - 1.0))
        .and_then(|k| k.series(&StateSpace::from_biquad(&p.damping_section())))
        .expect("SISO sections")
}

/// The IRC's specification.
pub(crate) struct IrcSpec;

/// The registry's entry.
pub(crate) static IRC: IrcSpec = IrcSpec;

impl ControllerSpec for IrcSpec {
    fn info(&self) -> &'static ControllerInfo {
        &ControllerInfo {
            name: "irc",
            label: "IRC+I",
            summary: "beyond the paper: integral resonant control with integral tracking (Aphale, Fleming & Moheimani)",
            paper_column: None,
            sliding_mode: false,
            m7_instructions_per_step: [250, 250],
        }
    }
    fn build(&self, ctx: &DesignContext<'_>) -> Result<Built> {
        let p = ctx.params.irc.core_params(ctx.stage)?;
        Ok(Built {
            controller: AnyController::Irc(Irc::new(p)),
            order: None,
            design: None,
        })
    }
    fn feedback(&self, params: &Params, stage: &StageConfig) -> Result<Option<StateSpace>> {
        Ok(Some(feedback(&params.irc.core_params(stage)?)))
    }
    fn warnings(&self, params: &Params, stage: &StageConfig) -> Vec<String> {
        let g0 = stage
            .chain_zpk(stage.hysteresis_slopes().2)
            .eval(crate::lti::C64::new(0.0, 0.0))
            .re;
        let d = params.irc.feedthrough;
        if g0 + d < 0.0 {
            return vec![];
        }
        vec![format!(
            "irc.feedthrough = {}: G(0) + D = {:.3} >= 0 at the highest hysteresis slope \
             (G(0) = {g0:.3}): the damping loop is unstable on its own, outside IRC's regime; \
             the loop holds only through the tracking controller",
            crate::error::show(d),
            g0 + d
        )]
    }
    fn knobs(&self) -> Vec<Knob> {
        vec![
            knob!("irc.damping_gain", irc.damping_gain, (0.1, 10.0)),
            Knob {
                name: "irc.feedthrough (magnitude)",
                get: |p| -p.irc.feedthrough,
                set: |p, v| p.irc.feedthrough = -v,
                factors: (0.5, 2.0),
            },
            knob!("irc.kp", irc.kp, (0.25, 4.0)),
            knob!("irc.ki", irc.ki, (0.25, 4.0)),
        ]
    }
    fn validate(&self, params: &Params, file: &str) -> Result<()> {
        params.irc.validate(&FieldCheck::new(file))
    }
    fn check_against(&self, params: &Params, stage: &StageConfig) -> Result<()> {
        params.irc.core_params(stage).map(drop)
    }
    /// The damping loop `-k/s` on `G + D` keeps its shape with `k` times `r_f/r_g` and `D`
    /// times `r_g`; the pole it induces, `k (|D| - G(0))`, then moves by `r_f`, and `ki`
    /// with it (`kp` is V/V of the damped loop, unchanged).
    fn scale(&self, params: &mut Params, sc: &StageScale, _stage: &StageConfig) {
        let (rf, rg) = (sc.first_mode_ratio, sc.gain_ratio);
        let c = &mut params.irc;
        c.damping_gain *= rf / rg;
        c.feedthrough *= rg;
        c.ki *= rf;
    }
    fn back_off(&self, params: &mut Params, _step: usize) -> String {
        let c = &mut params.irc;
        for g in [&mut c.damping_gain, &mut c.kp, &mut c.ki] {
            *g *= GAIN_BACK_OFF;
        }
        gain_back_off_rule()
    }
}
