//! The closed loop as the learner sees it: the process sensitivity `P_cl` from a feedforward
//! added to the command (V) to the measured position (m), at the bins of the reference's
//! period (the only frequencies a periodic learner acts on).
//!
//! - Linear controllers: analytic, `P_cl = P / (1 + K P)` with `P` the stage linearised at a
//!   hysteresis slope and discretised exactly with its delay ([`discrete_plant`]) and `K` the
//!   controller's own `K(z)` ([`crate::control::ControllerSpec::feedback`]).
//! - Any controller (the sliding-mode ones have no `K(z)`): identified by simulation on a
//!   noise-free twin of the design stage tracking the reference, one bin at a time (a single
//!   small sine added to the command, one settling and one measured period per bin, the
//!   difference from the same loop without it). One bin at a time because the twin has
//!   hysteresis: a multisine rich enough to cover every bin at once reverses the stack
//!   voltage at every sample and measures the minor-loop slope, not the slope the learned
//!   feedforward meets along the scan; the amplitude is held below half the scan's own
//!   command rate for the same reason.

use crate::analysis::discrete_plant;
use crate::control::{AnyController, ClosedLoop};
use crate::error::{Error, Result};
use crate::lti::{C64, StateSpace};
use crate::sim::{self, RunSpec};
use crate::stage::StageConfig;
use nanoservo_core::{Controller, Fault, OperatingPoint, StepInput};
use rayon::prelude::*;
use std::f64::consts::PI;

/// `P_cl` at bins `m f0`, `m = 1..=bins.len()`.
#[derive(Clone, Debug, PartialEq)]
pub struct ProcessSensitivity {
    /// Samples per period `N`.
    pub period_samples: usize,
    /// Loop rate (Hz).
    pub sample_rate_hz: f64,
    /// `P_cl(e^{j 2π m / N})` (m/V) for `m = 1, 2, ...`.
    pub values: Vec<C64>,
}

impl ProcessSensitivity {
    /// Frequency of bin `m` (Hz).
    pub fn bin_hz(&self, m: usize) -> f64 {
        m as f64 * self.sample_rate_hz / self.period_samples as f64
    }

    /// `P_cl` at bin `m >= 1`, if measured.
    pub fn at(&self, m: usize) -> Option<C64> {
        m.checked_sub(1).and_then(|i| self.values.get(i)).copied()
    }
}

/// Bins `1..=m_max` of a period of `n` samples up to `f_top_hz` (and below Nyquist).
pub(crate) fn bins_up_to(n: usize, sample_rate_hz: f64, f_top_hz: f64) -> usize {
    let m = (f_top_hz * n as f64 / sample_rate_hz).floor() as usize;
    m.min((n - 1) / 2)
}

/// Analytic `P_cl` of a linear feedback `K(z)` (sensor V to command V, `u = -K y + ...`) on
/// `stage` linearised at `hysteresis_slope_m_per_v`, at bins `1..=m_max` of `n` samples.
///
/// # Errors
/// The plant cannot be discretised or a response is not finite.
pub fn analytic(
    stage: &StageConfig,
    feedback: &StateSpace,
    hysteresis_slope_m_per_v: f64,
    n: usize,
    m_max: usize,
) -> Result<ProcessSensitivity> {
    let plant = discrete_plant(stage, hysteresis_slope_m_per_v)?;
    let lti = |source| Error::Lti {
        context: "process sensitivity".into(),
        source,
    };
    let s = stage.sensor_v_per_m();
    let values = (1..=m_max)
        .map(|m| {
            let w = 2.0 * PI * m as f64 / n as f64;
            let z = C64::new(w.cos(), w.sin());
            let p = plant.ss.eval(z).map_err(lti)?;
            let k = feedback.eval(z).map_err(lti)?;
            Ok(p / (1.0 + k * p) / s)
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(ProcessSensitivity {
        period_samples: n,
        sample_rate_hz: stage.timing.sample_rate_hz,
        values,
    })
}

/// The twin the simulated identification runs on: `stage` without sensor noise and with
/// 24-bit converters, so that a sine of a millivolt is measured cleanly and two runs differ
/// only by what the sine caused.
///
/// # Errors
/// None in practice (no noise and finer converters stay in range); the stage's validation says
/// otherwise.
pub(crate) fn identification_twin(stage: &StageConfig) -> crate::error::Result<StageConfig> {
    stage.with("the noise-free identification twin", |t| {
        t.sensor.noise_rms_nm = 0.0;
        t.dac.bits = 24;
        t.adc.bits = 24;
    })
}

/// Largest excitation (V at the command).
const MAX_EXCITATION_V: f64 = 0.01;
/// Periods of the loop settling before the first bin.
const SETTLE_PERIODS: u32 = 2;
/// Bins per simulated run (the runs go in parallel).
const BINS_PER_RUN: usize = 24;

/// `P_cl` identified by simulating `lp` (built on a noise-free, 24-bit twin of its stage)
/// tracking `spec`, at bins `1..=m_max` of the period (`spec`'s period in samples of `lp`'s
/// loop, `n`).
///
/// # Errors
/// A run diverges, or `n` is not the period of `spec` at the loop's rate.
pub fn simulated(
    lp: &ClosedLoop,
    spec: &RunSpec,
    n: usize,
    m_max: usize,
) -> Result<ProcessSensitivity> {
    let rate = lp.stage().timing.sample_rate_hz;
    let bins: Vec<usize> = (1..=m_max).collect();
    let chunks: Vec<&[usize]> = bins.chunks(BINS_PER_RUN).collect();
    let longest = chunks.iter().map(|c| c.len()).max().unwrap_or(0);
    let run_spec = RunSpec {
        warmup_periods: SETTLE_PERIODS,
        measure_periods: 2 * longest.max(1) as u32,
        record: true,
        ..spec.clone()
    };
    let run = |schedule: Vec<(usize, f64)>| -> Result<sim::Trace> {
        let mut plant = lp.plant.instantiate(spec.seed)?;
        let mut c = Excited {
            inner: lp.controller.clone(),
            schedule,
            n,
            k: 0,
        };
        let out = sim::simulate(&mut plant, &mut c, &run_spec, &mut |_, _| {})?;
        Ok(out.trace.expect("recorded"))
    };
    let base = run(Vec::new())?;
    // the scan's own command rate bounds the sine's: no extra reversal of the stack voltage
    let from = SETTLE_PERIODS as usize * n;
    let u = &base.u[from..from + n];
    let u_pp = u.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
        - u.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    let f0 = rate / n as f64;
    let scan_rate_v_per_s = (2.0 * u_pp * f0).max(1e-3);
    let amplitude =
        |m: usize| (0.5 * scan_rate_v_per_s / (2.0 * PI * m as f64 * f0)).min(MAX_EXCITATION_V);
    let values: Vec<Vec<C64>> = chunks
        .par_iter()
        .map(|chunk| {
            let schedule: Vec<(usize, f64)> = chunk.iter().map(|&m| (m, amplitude(m))).collect();
            let tr = run(schedule.clone())?;
            Ok(schedule
                .iter()
                .enumerate()
                .map(|(i, &(m, a))| {
                    // window i: periods SETTLE + 2i (settling) and SETTLE + 2i + 1 (measured)
                    let start = (SETTLE_PERIODS as usize + 2 * i + 1) * n;
                    let mut y = C64::new(0.0, 0.0);
                    for k in 0..n {
                        let w = -2.0 * PI * (m * k) as f64 / n as f64;
                        y += C64::new(w.cos(), w.sin()) * (tr.y[start + k] - base.y[start + k]);
                    }
                    // the sine a cos(2π m k / N) has the DFT a N / 2 at bin m
                    y / (0.5 * a * n as f64)
                })
                .collect())
        })
        .collect::<Result<_>>()?;
    Ok(ProcessSensitivity {
        period_samples: n,
        sample_rate_hz: rate,
        values: values.into_iter().flatten().collect(),
    })
}

/// A controller with a scheduled sine added to its command: bin `schedule[i].0` at amplitude
/// `schedule[i].1` during periods `SETTLE + 2i` and `SETTLE + 2i + 1`.
#[derive(Clone, Debug)]
struct Excited {
    inner: AnyController,
    schedule: Vec<(usize, f64)>,
    n: usize,
    k: usize,
}

impl Controller for Excited {
    fn step(&mut self, input: &StepInput<'_>) -> f64 {
        let u = self.inner.step(input);
        let (period, j) = (self.k / self.n, self.k % self.n);
        self.k += 1;
        let window = period.checked_sub(SETTLE_PERIODS as usize).map(|p| p / 2);
        match window.and_then(|i| self.schedule.get(i)) {
            Some(&(m, a)) => u + a * (2.0 * PI * (m * j) as f64 / self.n as f64).cos(),
            None => u,
        }
    }
    fn reset(&mut self, op: OperatingPoint) -> Result<(), Fault> {
        self.inner.reset(op)?;
        self.k = 0;
        Ok(())
    }
    fn fault(&self) -> Option<Fault> {
        self.inner.fault()
    }
    fn last_step_fault(&self) -> Option<Fault> {
        self.inner.last_step_fault()
    }
}
