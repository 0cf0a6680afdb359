//! Notch-PID, beyond the paper: the PID followed by up to two notches on the stage's modes,
//! the configuration of commercial nanopositioning controllers (PI E-727 and its kind).
//!
//! The notches are placed from the design stage's model: on its lightly damped modes below
//! Nyquist, lowest first, skipping a mode that an anti-resonance within 15 % nearly cancels
//! (the rule [`super::smc::dominant_poles`] uses). Each notch's zeros take the mode's damping
//! times `notch_depth` (1: the mode's peak is cancelled exactly) and its poles `notch_damping`
//! (the width).

use super::pid::{self, PidConfig, pid_knobs};
use super::scaling::{GAIN_BACK_OFF, StageScale, gain_back_off_rule, scale_pid_form};
use super::{
    AnyController, Built, ControllerInfo, ControllerSpec, DesignContext, Knob, Params, param_err,
};
use crate::error::Result;
use crate::lti::StateSpace;
use crate::stage::StageConfig;
use crate::util::field_check::FieldCheck;
use nanoservo_core::linear::notch_pid::MAX_NOTCHES;
use nanoservo_core::linear::{Notch, NotchPid, NotchPidParams};
use serde::{Deserialize, Serialize};

/// `[notch_pid]`: the PID's gains, and how the notches are placed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NotchPidConfig {
    /// Proportional gain (V/V).
    pub kp: f64,
    /// Integral gain (1/s).
    pub ki: f64,
    /// Derivative gain (s).
    pub kd: f64,
    /// Derivative filter corner (Hz).
    pub derivative_cutoff_hz: f64,
    /// Most notches (0 to 2).
    pub max_notches: usize,
    /// Damping of each notch's poles: its width.
    pub notch_damping: f64,
    /// Damping of each notch's zeros as a multiple of the mode's (1: cancels the peak).
    pub notch_depth: f64,
}

impl NotchPidConfig {
    fn validate(&self, c: &FieldCheck<'_>) -> Result<()> {
        self.pid().validate_as("notch_pid", c)?;
        if self.max_notches > MAX_NOTCHES {
            return Err(c.invalid(
                "notch_pid.max_notches",
                self.max_notches,
                &format!("at most {MAX_NOTCHES}"),
            ));
        }
        c.positive("notch_pid.notch_damping", self.notch_damping)?;
        if self.notch_damping > 1.0 {
            return Err(c.invalid(
                "notch_pid.notch_damping",
                crate::error::show(self.notch_damping),
                "must be <= 1 (a notch's poles are a damped pair)",
            ));
        }
        c.non_negative("notch_pid.notch_depth", self.notch_depth)
    }

    /// Its PID part.
    pub fn pid(&self) -> PidConfig {
        PidConfig {
            kp: self.kp,
            ki: self.ki,
            kd: self.kd,
            derivative_cutoff_hz: self.derivative_cutoff_hz,
        }
    }

    /// The notches for `stage` (see the module's placement rule).
    pub fn notches(&self, stage: &StageConfig) -> Vec<Notch> {
        let nyquist = 0.5 * stage.timing.sample_rate_hz;
        let m = &stage.mechanics;
        let mut modes: Vec<_> = m
            .modes
            .iter()
            .filter(|md| md.freq_hz < nyquist)
            .filter(|md| {
                !m.antiresonances
                    .iter()
                    .any(|z| (z.freq_hz - md.freq_hz).abs() < 0.15 * md.freq_hz)
            })
            .collect();
        modes.sort_by(|a, b| a.freq_hz.total_cmp(&b.freq_hz));
        modes
            .into_iter()
            .take(self.max_notches)
            .map(|md| Notch {
                freq_hz: md.freq_hz,
                zeta_zero: (md.zeta * self.notch_depth).min(self.notch_damping),
                zeta_pole: self.notch_damping,
            })
            .collect()
    }

    /// The core's parameters for a stage.
    ///
    /// # Errors
    /// The core refuses the PID or a notch.
    pub fn core_params(&self, stage: &StageConfig) -> Result<NotchPidParams> {
        let pid = self.pid().core_params(stage, "notch_pid")?;
        NotchPidParams::new(pid, &self.notches(stage), stage.sample_period_s())
            .map_err(param_err("notch_pid"))
    }
}

/// Feedback part in sensor volts: the notches after the PID's `kp + I(z) + D(z)`.
pub fn feedback(p: &NotchPidParams) -> StateSpace {
    p.notch_sections()
        .iter()
        .fold(pid::feedback(p.pid()), |k, n| {
            k.series(&StateSpace::from_biquad(n))
                .expect("SISO sections")
        })
}

/// The notch-PID's specification.
pub(crate) struct NotchPidSpec;

/// The registry's entry.
pub(crate) static NOTCH_PID: NotchPidSpec = NotchPidSpec;

impl ControllerSpec for NotchPidSpec {
    fn info(&self) -> &'static ControllerInfo {
        &ControllerInfo {
            name: "notch-pid",
            label: "notch-PID",
            summary: "beyond the paper: the PID followed by notches on the stage's modes (as in the PI E-727)",
            paper_column: None,
            sliding_mode: false,
            m7_instructions_per_step: [250, 250],
        }
    }
    fn build(&self, ctx: &DesignContext<'_>) -> Result<Built> {
        let p = ctx.params.notch_pid.core_params(ctx.stage)?;
        Ok(Built {
            controller: AnyController::NotchPid(NotchPid::new(p)),
            order: None,
            design: None,
        })
    }
    fn feedback(&self, params: &Params, stage: &StageConfig) -> Result<Option<StateSpace>> {
        Ok(Some(feedback(&params.notch_pid.core_params(stage)?)))
    }
    /// No warning: nothing the ranges and the stage checks do not already refuse.
    fn warnings(&self, _: &Params, _: &StageConfig) -> Vec<String> {
        Vec::new()
    }
    fn knobs(&self) -> Vec<Knob> {
        let mut k = pid_knobs!("notch_pid", notch_pid);
        k.push(Knob {
            name: "notch_pid.notch_damping",
            get: |p| p.notch_pid.notch_damping,
            set: |p, v| p.notch_pid.notch_damping = v.min(1.0),
            factors: (0.1, 2.0),
        });
        k
    }
    fn validate(&self, params: &Params, file: &str) -> Result<()> {
        params.notch_pid.validate(&FieldCheck::new(file))
    }
    fn check_against(&self, params: &Params, stage: &StageConfig) -> Result<()> {
        params.notch_pid.core_params(stage).map(drop)
    }
    fn scale(&self, params: &mut Params, sc: &StageScale, stage: &StageConfig) {
        let c = &mut params.notch_pid;
        let corner = &mut c.derivative_cutoff_hz;
        scale_pid_form([&mut c.kp, &mut c.ki, &mut c.kd, corner], sc, stage);
    }
    fn back_off(&self, params: &mut Params, _step: usize) -> String {
        let c = &mut params.notch_pid;
        for g in [&mut c.kp, &mut c.ki, &mut c.kd] {
            *g *= GAIN_BACK_OFF;
        }
        gain_back_off_rule()
    }
}
