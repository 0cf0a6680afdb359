//! Open-loop identification experiments on the virtual stage: a chirp for the frequency
//! response (paper section 2.2, Fig. 1B) and a slow cycle of growing amplitude for the
//! hysteresis (section 3.2).
//!
//! A run settles the stage at the first command (virgin loading curve, mechanics at rest), then
//! per sample `k`: read the ADC (`y_k`), write the command `u_k`, step the stage over
//! `[kT, (k+1)T)` — the order of the closed-loop simulator. So `u → y` is exactly
//! [`crate::analysis::discrete_plant`]: the computational delay, the DAC's hold, the stage.

use super::record::Record;
use crate::error::{Error, Result, Setting};
use crate::stage::{Faults, StageConfig, VirtualStage};
use std::f64::consts::PI;

/// Chirp sweep law (the core's: the firmware's generator uses the same phase law).
pub use nanoservo_core::chirp::Sweep;

/// A swept sine `u = bias + A sin(phi(t))` from `fmin_hz` to `fmax_hz` over `duration_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chirp {
    /// Start frequency (Hz).
    pub fmin_hz: f64,
    /// End frequency (Hz).
    pub fmax_hz: f64,
    /// Amplitude at the amplifier input (V).
    pub amplitude_v: f64,
    /// Sweep duration (s).
    pub duration_s: f64,
    /// Sweep law.
    pub sweep: Sweep,
}

impl Chirp {
    /// The paper's chirp: 10-1500 Hz, 0.2 V at the amplifier input; here 12 s, linear.
    pub fn paper() -> Self {
        Self {
            fmin_hz: 10.0,
            fmax_hz: 1500.0,
            amplitude_v: 0.2,
            duration_s: 12.0,
            sweep: Sweep::Linear,
        }
    }

    /// Phase (rad) at time `t_s` ([`nanoservo_core::chirp::phase`]).
    pub fn phase(&self, t_s: f64) -> f64 {
        nanoservo_core::chirp::phase(self.sweep, self.fmin_hz, self.fmax_hz, self.duration_s, t_s)
    }

    /// Instantaneous frequency (Hz) at `t_s`.
    pub fn frequency_hz(&self, t_s: f64) -> f64 {
        nanoservo_core::chirp::frequency_hz(
            self.sweep,
            self.fmin_hz,
            self.fmax_hz,
            self.duration_s,
            t_s,
        )
    }

    /// Commands about `bias_v`, one per sample at `sample_rate_hz`.
    pub fn commands(&self, bias_v: f64, sample_rate_hz: f64) -> Vec<f64> {
        let n = (self.duration_s * sample_rate_hz).round() as usize;
        (0..n)
            .map(|k| bias_v + self.amplitude_v * self.phase(k as f64 / sample_rate_hz).sin())
            .collect()
    }

    /// Check the chirp against the stage: positive finite values, a band inside
    /// `(0, Nyquist)`, and `bias ± amplitude` inside the stage's command range.
    pub fn validate(&self, stage: &StageConfig) -> Result<()> {
        let nyquist = 0.5 * stage.timing.sample_rate_hz;
        let arg = |setting, value: f64, reason: String| Error::Argument {
            setting,
            value: value.to_string(),
            reason,
        };
        if !(self.fmin_hz.is_finite() && self.fmin_hz > 0.0) {
            return Err(arg(Setting::BandLow, self.fmin_hz, "must be > 0 Hz".into()));
        }
        if !(self.fmax_hz.is_finite() && self.fmax_hz > self.fmin_hz && self.fmax_hz < nyquist) {
            return Err(arg(
                Setting::BandHigh,
                self.fmax_hz,
                format!(
                    "must lie in (fmin = {} Hz, Nyquist = {nyquist} Hz)",
                    self.fmin_hz
                ),
            ));
        }
        if !(self.duration_s.is_finite() && self.duration_s * self.fmin_hz >= 2.0) {
            return Err(arg(
                Setting::Duration,
                self.duration_s,
                format!(
                    "must be finite and at least two periods of fmin ({} s)",
                    2.0 / self.fmin_hz
                ),
            ));
        }
        check_samples(
            Setting::Duration,
            crate::error::show(self.duration_s),
            self.duration_s * stage.timing.sample_rate_hz,
        )?;
        check_amplitude(stage, self.amplitude_v)
    }
}

/// Longest record an experiment writes (samples; 4e6 is 200 s at 20 kHz, about 100 MB in
/// memory and 200 MB of CSV).
pub(crate) const MAX_RECORD_SAMPLES: f64 = 4e6;

fn check_samples(setting: Setting, value: String, samples: f64) -> Result<()> {
    if samples <= MAX_RECORD_SAMPLES {
        Ok(())
    } else {
        Err(Error::Argument {
            setting,
            value,
            reason: format!(
                "the record would have {} samples; at most {MAX_RECORD_SAMPLES:e}",
                if samples.is_finite() {
                    format!("{samples:.3e}")
                } else {
                    "more than can be counted".to_string()
                }
            ),
        })
    }
}

fn check_amplitude(stage: &StageConfig, amplitude_v: f64) -> Result<()> {
    let (lo, hi) = stage.command_range();
    let b = stage.operating_point.bias_v;
    if !(amplitude_v.is_finite()
        && amplitude_v > 0.0
        && b - amplitude_v >= lo
        && b + amplitude_v <= hi)
    {
        return Err(Error::Argument {
            setting: Setting::ExcitationAmplitude,
            value: crate::error::show(amplitude_v),
            reason: format!(
                "must be > 0 V with bias {b} V ± amplitude inside the stage's command range \
                 [{lo} V, {hi} V]"
            ),
        });
    }
    Ok(())
}

/// Quasi-static hysteresis cycle: sine periods about the bias at growing amplitudes
/// `A/levels, 2A/levels, ..., A`, `periods_per_level` periods each, the amplitude stepping up
/// where the sine crosses the bias (so the command is continuous). The first period at each
/// level is a first-order reversal from the previous extremes; the following ones are closed
/// minor loops nested inside the next.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HysteresisCycle {
    /// Largest amplitude about the bias (V).
    pub amplitude_v: f64,
    /// Period of one cycle (s).
    pub period_s: f64,
    /// Number of amplitude levels.
    pub levels: u32,
    /// Periods at each level.
    pub periods_per_level: u32,
}

impl HysteresisCycle {
    /// Default for a stage: 90 % of the room about the bias (0.5-9.5 V on the reference stage),
    /// 1 s periods (the first mode is 700 times faster), 4 levels of 2 periods: 8 s.
    pub fn for_stage(stage: &StageConfig) -> Self {
        let (lo, hi) = stage.command_range();
        let b = stage.operating_point.bias_v;
        Self {
            amplitude_v: 0.9 * (b - lo).min(hi - b),
            period_s: 1.0,
            levels: 4,
            periods_per_level: 2,
        }
    }

    /// Total duration (s).
    pub fn duration_s(&self) -> f64 {
        self.period_s * f64::from(self.levels) * f64::from(self.periods_per_level)
    }

    /// Commands about `bias_v`, one per sample.
    pub fn commands(&self, bias_v: f64, sample_rate_hz: f64) -> Vec<f64> {
        let n = (self.duration_s() * sample_rate_hz).round() as usize;
        let per_level = self.period_s * f64::from(self.periods_per_level);
        (0..n)
            .map(|k| {
                let t = k as f64 / sample_rate_hz;
                let level = ((t / per_level).floor() as u32).min(self.levels - 1) + 1;
                let a = self.amplitude_v * f64::from(level) / f64::from(self.levels);
                bias_v + a * (2.0 * PI * t / self.period_s).sin()
            })
            .collect()
    }

    /// Check against the stage (amplitude inside the command range, positive period, >= 1
    /// level and period).
    pub fn validate(&self, stage: &StageConfig) -> Result<()> {
        if !(self.period_s.is_finite() && self.period_s > 0.0) {
            return Err(Error::Argument {
                setting: Setting::CyclePeriod,
                value: crate::error::show(self.period_s),
                reason: "must be a finite period > 0 s".into(),
            });
        }
        if self.levels == 0 || self.periods_per_level == 0 {
            return Err(Error::Argument {
                setting: Setting::CycleLevels,
                value: format!("{} x {}", self.levels, self.periods_per_level),
                reason: "need at least one level of at least one period".into(),
            });
        }
        let fs = stage.timing.sample_rate_hz;
        if self.period_s * fs < 20.0 {
            return Err(Error::Argument {
                setting: Setting::CyclePeriod,
                value: crate::error::show(self.period_s),
                reason: format!("needs at least 20 samples per period ({} s)", 20.0 / fs),
            });
        }
        check_samples(
            Setting::CycleLevels,
            format!(
                "{} (of {} periods of {} s)",
                self.levels,
                self.periods_per_level,
                crate::error::show(self.period_s)
            ),
            self.duration_s() * fs,
        )?;
        check_amplitude(stage, self.amplitude_v)
    }
}

/// Rest at the bias before and after the recorded sweep (s): ten time constants `1/(ζω)` of
/// the stage's slowest mode, within 0.25-2 s, so that the ringing has decayed to `e^-10`.
pub fn rest_duration_s(stage: &StageConfig) -> f64 {
    let tau = stage
        .mechanics
        .modes
        .iter()
        .map(|m| 1.0 / (m.zeta * 2.0 * PI * m.freq_hz))
        .fold(0.0, f64::max);
    (10.0 * tau).clamp(0.25, 2.0)
}

/// Recorded rest before the sweep (s): marks the record as starting at rest.
pub const LEAD_IN_S: f64 = 0.25;

/// The chirp experiment. Protocol:
/// 1. settle at the bias (virgin loading curve);
/// 2. precondition, unrecorded: the sweep once, so the hysteresis settles onto the minor loop
///    the sweep itself cycles (thousands of reversals centre it; otherwise the output drifts
///    by up to `α1/(α2+α3)` during the first second and biases the lowest frequencies), then
///    rest for [`rest_duration_s`];
/// 3. record: [`LEAD_IN_S`] at the bias, the sweep, [`rest_duration_s`] at the bias.
///
/// The record starts and ends at rest, so its whole-record Fourier transform relates `u` and
/// `y` exactly for the linear part (the whole-record estimator, [`Estimator::Fourier`]).
///
/// [`Estimator::Fourier`]: super::Estimator::Fourier
pub fn run_chirp(stage: &StageConfig, seed: u64, chirp: &Chirp) -> Result<(Record, Faults)> {
    run_chirp_with(stage, seed, chirp, true)
}

/// [`run_chirp`], or with `precondition` false the same record straight after settling (no
/// preconditioning sweep and rest: the hysteresis state then drifts through the record, as on
/// a lab's stage driven without one).
///
/// # Errors
/// As [`run_chirp`].
pub fn run_chirp_with(
    stage: &StageConfig,
    seed: u64,
    chirp: &Chirp,
    precondition: bool,
) -> Result<(Record, Faults)> {
    chirp.validate(stage)?;
    let fs = stage.timing.sample_rate_hz;
    let bias = stage.operating_point.bias_v;
    let sweep = chirp.commands(bias, fs);
    let rest = vec![bias; (rest_duration_s(stage) * fs).round() as usize];
    let lead = vec![bias; (LEAD_IN_S * fs).round() as usize];
    let pre: Vec<f64> = if precondition {
        sweep.iter().chain(&rest).copied().collect()
    } else {
        vec![]
    };
    let rec: Vec<f64> = lead.iter().chain(&sweep).chain(&rest).copied().collect();
    run_open_loop(stage, seed, bias, &pre, &rec)
}

/// The hysteresis experiment: settle at the bias, then record `cycle` (no preconditioning:
/// the record starts on the virgin loading curve at the bias).
pub fn run_hysteresis(
    stage: &StageConfig,
    seed: u64,
    cycle: &HysteresisCycle,
) -> Result<(Record, Faults)> {
    cycle.validate(stage)?;
    let bias = stage.operating_point.bias_v;
    let cmds = cycle.commands(bias, stage.timing.sample_rate_hz);
    run_open_loop(stage, seed, bias, &[], &cmds)
}

/// Settle the stage at `settle_v`, run `preamble` unrecorded, then run `commands` and record
/// `t, u, y` (noise seed `seed`; `t = 0` at the first recorded sample). Also returns the
/// stage's fault counters over the recorded part (clipping spoils an identification).
pub fn run_open_loop(
    stage: &StageConfig,
    seed: u64,
    settle_v: f64,
    preamble: &[f64],
    commands: &[f64],
) -> Result<(Record, Faults)> {
    let mut vs = VirtualStage::new(stage, seed)?;
    vs.settle(settle_v);
    let t = stage.sample_period_s();
    for (k, &u) in preamble.iter().enumerate() {
        vs.read_adc();
        vs.step(u);
        if !vs.is_finite() {
            return Err(Error::Diverged {
                t_s: (k as f64 - preamble.len() as f64) * t,
                reason: "non-finite stage state in an open-loop experiment".into(),
            });
        }
    }
    let before = vs.faults();
    let mut y = Vec::with_capacity(commands.len());
    for (k, &u) in commands.iter().enumerate() {
        y.push(vs.read_adc());
        vs.step(u);
        if !vs.is_finite() {
            return Err(Error::Diverged {
                t_s: k as f64 * t,
                reason: "non-finite stage state in an open-loop experiment".into(),
            });
        }
    }
    let after = vs.faults();
    let faults = Faults {
        dac_clipped: after.dac_clipped - before.dac_clipped,
        amplifier_saturated: after.amplifier_saturated - before.amplifier_saturated,
        adc_clipped: after.adc_clipped - before.adc_clipped,
        adc_clipped_run: after.adc_clipped_run,
    };
    let record = Record {
        t0_s: 0.0,
        sample_period_s: t,
        u: commands.to_vec(),
        y,
    };
    Ok((record, faults))
}
