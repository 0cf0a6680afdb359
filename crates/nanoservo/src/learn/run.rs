//! A learning run: the design's models, the design, and the closed loop with the learner.

use super::design::{self, CheckedModel, LearnDesign};
use super::process_sensitivity::{self, ProcessSensitivity};
use super::{LearnKind, LearnSpec};
use crate::control::{
    ClosedLoop, ControllerKind, DesignSource, LoopBuilder, Params, SensingMode, output_limits,
};
use crate::error::{Error, Result, Setting};
use crate::sim::{self, RunOutcome, RunSpec};
use crate::stage::StageConfig;
use nanoservo_core::learn::{LearnForm, Learned, MAX_PERIOD};
use nanoservo_core::{AnyController, OutputLimits};
use rayon::prelude::*;

/// Where the design's closed-loop models came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelSource {
    /// `P / (1 + K P)` from the stage description and the controller's `K(z)`.
    Analytic,
    /// Identified by simulating the loop on a noise-free twin of the design stage.
    Simulated,
}

/// Highest frequency the models describe (Hz): the Q-filter passes nothing above it.
const MODEL_TOP_FRACTION: f64 = 0.4;

/// One iteration's error and feedforward.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct IterationStats {
    /// 0: before learning; `j`: the feedforward after `j` updates.
    pub iteration: u32,
    /// eq. (58) over the period (%).
    pub max_pct: f64,
    /// eq. (57) over the period (%).
    pub rms_pct: f64,
    /// Largest `|f|` (V).
    pub peak_feedforward_v: f64,
}

/// What a learning run gives.
#[derive(Clone, Debug)]
pub struct LearnOutcome {
    /// The design.
    pub design: LearnDesign,
    /// Where its models came from.
    pub model_source: ModelSource,
    /// Error per iteration, 0 (no learning) to the last.
    pub iterations: Vec<IterationStats>,
    /// The metrics window after the last iteration (the usual eq. 57-58, faults, command).
    pub run: RunOutcome,
    /// Smallest and largest command over the window (V).
    pub command_range_v: (f64, f64),
    /// Largest `|f|` over the window (V).
    pub peak_feedforward_v: f64,
    /// Samples, over the whole run, where the feedforward was clipped to its bound.
    pub clipped_samples: u64,
}

impl LearnOutcome {
    /// What could make the result misleading, in words.
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        if let (Some(first), Some(last)) = (self.iterations.first(), self.iterations.last()) {
            if self.iterations.len() > 1 && last.max_pct > first.max_pct {
                w.push(format!(
                    "learning did not reduce the error: MAX {:.3} % after the last iteration, \
                     {:.3} % before learning",
                    last.max_pct, first.max_pct
                ));
            }
        }
        let c = &self.design.convergence;
        if c.max_worst > super::RHO_TARGET {
            w.push(format!(
                "slow convergence: the slowest bin contracts only by {:.3} per iteration ({:.0} \
                 Hz, model '{}'); a Q-filter bandwidth below it stops learning there",
                c.max_worst, c.worst_hz, c.worst_model
            ));
        }
        if self.clipped_samples > 0 {
            w.push(format!(
                "the feedforward reached its bound in {} samples",
                self.clipped_samples
            ));
        }
        let f = self.run.faults;
        if f.dac_clipped > 0 || f.amplifier_saturated > 0 {
            w.push(format!(
                "the command saturated (DAC clipped {}, amplifier saturated {} samples)",
                f.dac_clipped, f.amplifier_saturated
            ));
        }
        w
    }
}

/// Samples per period of `freq_hz` at `sample_rate_hz`, which must be a whole number within
/// the learner's capacity.
///
/// # Errors
/// [`Setting::LearnPeriod`] otherwise.
pub fn period_samples(sample_rate_hz: f64, freq_hz: f64) -> Result<usize> {
    let x = sample_rate_hz / freq_hz;
    let n = x.round();
    let bad = |reason: String| Error::Argument {
        setting: Setting::LearnPeriod,
        value: format!("{} Hz", crate::error::show(freq_hz)),
        reason,
    };
    if !(x.is_finite() && (x - n).abs() <= 1e-9 * n) {
        return Err(bad(format!(
            "a learned period must be a whole number of samples: {sample_rate_hz} Hz / \
             {freq_hz} Hz = {x:.4}; choose a frequency that divides the loop rate"
        )));
    }
    if !(2.0..=MAX_PERIOD as f64).contains(&n) {
        return Err(bad(format!(
            "{n} samples per period; the learner holds 2 to {MAX_PERIOD} ({:.2} Hz and faster \
             at this rate)",
            sample_rate_hz / MAX_PERIOD as f64
        )));
    }
    Ok(n as usize)
}

/// The closed-loop models the design is checked on: nominal (the design stage), the first
/// mode shifted by `∓ uncertainty` and `∓ uncertainty / 2` (none for 0), then the hysteresis
/// slope at both ends of its range where it differs from the nominal one by more than 0.1 %
/// (analytic models only: a simulated twin has the hysteresis itself).
///
/// # Errors
/// A controller that cannot be built or a twin run that diverges.
#[allow(clippy::too_many_arguments)]
pub fn models(
    kind: ControllerKind,
    params: &Params,
    design_stage: &StageConfig,
    source: &DesignSource,
    spec: &RunSpec,
    n: usize,
    uncertainty_pct: f64,
) -> Result<(Vec<CheckedModel>, ModelSource)> {
    let rate = design_stage.timing.sample_rate_hz;
    let m_max = process_sensitivity::bins_up_to(n, rate, MODEL_TOP_FRACTION * rate);
    let mut stages = vec![("nominal".to_string(), design_stage.clone())];
    if uncertainty_pct > 0.0 {
        let u = uncertainty_pct;
        for d in [-u, -0.5 * u, 0.5 * u, u] {
            stages.push((
                format!("first mode {d:+} %"),
                design_stage.with_mode1_shift(d)?,
            ));
        }
    }
    let linear = kind.spec().feedback(params, design_stage)?;
    let one = |st: &StageConfig| -> Result<ProcessSensitivity> {
        match &linear {
            Some(k) => process_sensitivity::analytic(st, k, st.hysteresis_slopes().1, n, m_max),
            None => {
                let twin = process_sensitivity::identification_twin(st)?;
                let lp = LoopBuilder::new(kind, params, &twin)
                    .design_stage(design_stage)
                    .design_source(source)
                    .build()?;
                process_sensitivity::simulated(&lp, spec, n, m_max)
            }
        }
    };
    let ps: Vec<ProcessSensitivity> = stages
        .par_iter()
        .map(|(_, st)| one(st))
        .collect::<Result<_>>()?;
    let mut out: Vec<CheckedModel> = stages
        .iter()
        .zip(ps)
        .map(|((label, _), p)| CheckedModel {
            label: label.clone(),
            p,
        })
        .collect();
    if let Some(k) = &linear {
        let (lo, _, hi) = design_stage.hysteresis_slopes();
        for (label, slope) in [
            ("lowest hysteresis slope", lo),
            ("highest hysteresis slope", hi),
        ] {
            // a slope within 0.1 % of the nominal one is the nominal model again
            let mid = design_stage.hysteresis_slopes().1;
            if (slope - mid).abs() > 1e-3 * mid.abs() {
                out.push(CheckedModel {
                    label: label.into(),
                    p: process_sensitivity::analytic(design_stage, k, slope, n, m_max)?,
                });
            }
        }
    }
    let src = if linear.is_some() {
        ModelSource::Analytic
    } else {
        ModelSource::Simulated
    };
    Ok((out, src))
}

/// A designed loop with its learner: the feedback loop as [`LoopBuilder`] builds it (at rest)
/// and the learner designed for it, ready to run ([`run`](fn@run)) or export
/// ([`crate::export`]).
#[derive(Clone, Debug)]
pub struct LearnedLoop {
    /// The feedback loop (controller at rest, plant).
    pub lp: ClosedLoop,
    /// The learner's design (its parameters in `design.params`).
    pub design: LearnDesign,
    /// Where the design's models came from.
    pub model_source: ModelSource,
    /// The limits of the learned command (the actuator's range).
    pub limits: OutputLimits,
    /// The learning settings.
    pub learn: LearnSpec,
}

impl LearnedLoop {
    /// Periods of the run [`run`](fn@run) simulates for `spec`: the warm-up, the learning
    /// iterations, the metrics window.
    pub fn run_periods(&self, spec: &RunSpec) -> u32 {
        spec.warmup_periods + self.learn.iterations + spec.measure_periods
    }

    /// The controller with its learner, at rest (boxed: the learner's banks are large).
    pub fn controller(&self) -> Box<Learned<AnyController>> {
        Box::new(Learned::new(
            self.lp.controller.clone(),
            self.design.params,
            self.limits,
        ))
    }
}

/// Design a learner for `kind` (designed for `design_stage`) on the loop that runs on
/// `stage` tracking `spec`, the learner starting after `spec.warmup_periods`.
///
/// # Errors
/// Ideal sensing (its 1 MHz loop exceeds the learner's period capacity at these
/// frequencies; [`Setting::Sensing`]), a period that is not a whole number of samples, a
/// design that cannot meet the convergence condition, or the loop's own errors.
#[allow(clippy::too_many_arguments)]
pub fn design_loop(
    kind: ControllerKind,
    params: &Params,
    stage: &StageConfig,
    design_stage: &StageConfig,
    source: &DesignSource,
    sensing: SensingMode,
    spec: &RunSpec,
    learn: &LearnSpec,
) -> Result<LearnedLoop> {
    learn.check()?;
    if sensing == SensingMode::Ideal {
        return Err(Error::Argument {
            setting: Setting::Sensing,
            value: "ideal".into(),
            reason: "learning runs on the deployable loop (measured sensing): the 1 MHz loop \
                     of ideal sensing is the paper's analysis setting"
                .into(),
        });
    }
    let rate = stage.timing.sample_rate_hz;
    let n = period_samples(rate, spec.freq_hz)?;
    sim::check_run(rate, spec)?;
    let (models, model_source) = models(
        kind,
        params,
        design_stage,
        source,
        spec,
        n,
        learn.mode_uncertainty_pct,
    )?;
    let limits = output_limits(stage)?;
    let form = match learn.kind {
        LearnKind::Ilc => LearnForm::Ilc {
            iterations: learn.iterations,
        },
        LearnKind::Rc => LearnForm::Rc,
    };
    let design = design::design(
        &models,
        form,
        spec.warmup_periods,
        learn.gain,
        learn.q_bandwidth_hz,
        limits.max() - limits.min(),
    )?;
    let lp = LoopBuilder::new(kind, params, stage)
        .design_stage(design_stage)
        .design_source(source)
        .build()?;
    Ok(LearnedLoop {
        lp,
        design,
        model_source,
        limits,
        learn: learn.clone(),
    })
}

/// Design a learner for `kind` (designed for `design_stage`), run it on `stage` tracking
/// `spec`: `spec.warmup_periods` without learning, then `learn.iterations` iterations, then
/// the usual metrics window (iterative learning frozen, repetitive control still learning).
///
/// # Errors
/// [`design_loop`]'s, and the run's own.
#[allow(clippy::too_many_arguments)]
pub fn run(
    kind: ControllerKind,
    params: &Params,
    stage: &StageConfig,
    design_stage: &StageConfig,
    source: &DesignSource,
    sensing: SensingMode,
    spec: &RunSpec,
    learn: &LearnSpec,
) -> Result<LearnOutcome> {
    let ll = design_loop(
        kind,
        params,
        stage,
        design_stage,
        source,
        sensing,
        spec,
        learn,
    )?;
    let n = ll.design.params.period();
    let (lp, design, model_source) = (&ll.lp, ll.design.clone(), ll.model_source);
    let mut plant = lp.plant.instantiate(spec.seed)?;
    let mut c = ll.controller();
    let run_spec = RunSpec {
        warmup_periods: spec.warmup_periods + learn.iterations,
        ..spec.clone()
    };
    let range = 2.0 * spec.amplitude_m;
    let window_start = u64::from(run_spec.warmup_periods) * n as u64;
    let mut iterations = Vec::with_capacity(learn.iterations as usize + 1);
    let mut last_seen = None;
    let (mut k, mut u_lo, mut u_hi, mut f_peak) = (0u64, f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    let mut clipped = 0u64;
    let run = sim::simulate(&mut plant, c.as_mut(), &run_spec, &mut |_, c| {
        let s = c.learner().last_period();
        if s != last_seen {
            if let Some(s) = s {
                clipped += u64::from(s.clipped_samples);
                let j = s.period.checked_sub(spec.warmup_periods);
                if let Some(j) = j.filter(|&j| j <= learn.iterations) {
                    iterations.push(IterationStats {
                        iteration: j,
                        max_pct: 100.0 * s.max_abs_error_m / range,
                        rms_pct: 100.0 * s.rms_error_m / range,
                        peak_feedforward_v: s.peak_feedforward_v,
                    });
                }
                if u64::from(s.period) * n as u64 >= window_start {
                    f_peak = f_peak.max(s.peak_feedforward_v);
                }
            }
            last_seen = s;
        }
        if k >= window_start {
            u_lo = u_lo.min(c.command());
            u_hi = u_hi.max(c.command());
        }
        k += 1;
    })?;
    Ok(LearnOutcome {
        design,
        model_source,
        iterations,
        run,
        command_range_v: (u_lo, u_hi),
        peak_feedforward_v: f_peak,
        clipped_samples: clipped,
    })
}
