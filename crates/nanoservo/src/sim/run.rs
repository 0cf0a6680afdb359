//! One closed-loop run: [`simulate`] a [`Plant`] under a [`Controller`] for a [`RunSpec`].
//!
//! The loop starts at the plant's operating point (bias command held since long before, see
//! [`Plant::settle`]) with the controller reset there (bumpless), and the reference is centred
//! on the measured starting position. Metrics use the measured position (what the paper's
//! experiments could see) over whole periods after a warm-up; the same metrics on the true
//! position are reported beside them.

use super::plant::Plant;
use super::reference::{REFERENCE_DERIVATIVES, Shape, wave};
use crate::error::{Error, Result, Setting};
use crate::stage::Faults;
use nanoservo_core::metrics::{ErrorAccumulator, ErrorMetrics};
use nanoservo_core::reference::ReferenceClock;
use nanoservo_core::{Controller, OperatingPoint, StepInput};

/// What to run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSpec {
    /// Waveform.
    pub shape: Shape,
    /// Fundamental frequency (Hz).
    pub freq_hz: f64,
    /// Peak amplitude about the starting position (m).
    pub amplitude_m: f64,
    /// Periods before the metrics window.
    pub warmup_periods: u32,
    /// Periods in the metrics window.
    pub measure_periods: u32,
    /// Noise seed.
    pub seed: u64,
    /// Keep the time series.
    pub record: bool,
}

impl RunSpec {
    /// The paper's experiment at `freq_hz`: a triangle of the parameters' amplitude, their
    /// warm-up and window, seed 1, no time series.
    pub fn triangle(reference: &super::reference::ReferenceConfig, freq_hz: f64) -> Self {
        Self {
            shape: Shape::Triangle,
            freq_hz,
            amplitude_m: reference.amplitude_um * 1e-6,
            warmup_periods: reference.warmup_periods,
            measure_periods: reference.measure_periods,
            seed: 1,
            record: false,
        }
    }
}

/// Time series of a run (SI units: s, m, m, m, V).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Time (s).
    pub t: Vec<f64>,
    /// Reference (m).
    pub y_ref: Vec<f64>,
    /// Measured position (m).
    pub y: Vec<f64>,
    /// Error `y - y_ref` (m), eq. (16).
    pub e: Vec<f64>,
    /// Command at the amplifier input (V).
    pub u: Vec<f64>,
    /// The sensor reading the controller was given (V, through the ADC): `y` is it over the
    /// nominal sensitivity.
    pub y_v: Vec<f64>,
    /// The true derivatives `y^(0..=n)` handed to the controller (m/s^k), when the plant
    /// offers them (ideal sensing); empty otherwise.
    pub derivatives: Vec<Vec<f64>>,
}

/// Outcome of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOutcome {
    /// eq. (57)-(58) on the measured position.
    pub metrics: ErrorMetrics,
    /// eq. (57)-(58) on the true position.
    pub metrics_true: ErrorMetrics,
    /// Fault counters over the whole run.
    pub faults: Faults,
    /// Samples in the whole run.
    pub samples: u64,
    /// Starting (operating-point) position (m).
    pub y0_m: f64,
    /// Command over the metrics window: mean and peak-to-peak (V).
    pub u_mean_v: f64,
    /// Peak-to-peak command over the metrics window (V).
    pub u_pp_v: f64,
    /// Time series, if requested.
    pub trace: Option<Trace>,
}

/// Most samples one run simulates: 500 s of loop at 20 kHz, 10 s at the ideal sensing's
/// 1 MHz, about 15 s of computing for the costliest controller (the order-10 law, 0.7 M
/// samples/s), so that no accepted run approaches a minute; beyond it a frequency is an
/// error, not a hang. (1e8 was accepted before, and took minutes.)
pub(crate) const MAX_RUN_SAMPLES: u64 = 10_000_000;

/// Most samples one batch of runs simulates (a tuning's evaluations over its stages and
/// frequencies, an ensemble): about ten minutes of computing on two cores, 15 times the
/// paper protocol's robust tuning (240 evaluations x 20 stages at 25, 50 and 100 Hz,
/// 6.7e7 samples). Beyond it a request is an error naming what to lower.
pub(crate) const MAX_BATCH_SAMPLES: f64 = 1e9;

/// Samples one run of `spec` simulates at `sample_rate_hz` (warm-up and metrics window).
pub fn run_samples(sample_rate_hz: f64, spec: &RunSpec) -> f64 {
    (f64::from(spec.warmup_periods) + f64::from(spec.measure_periods)) * sample_rate_hz
        / spec.freq_hz
}

/// Check a batch of `runs` runs of `per_run` samples each against [`MAX_BATCH_SAMPLES`];
/// `what` says what multiplies into `runs` (named in the error, with the fix).
///
/// # Errors
/// [`Error::Argument`] of `setting` when the batch is too large.
pub(crate) fn check_batch(setting: Setting, value: String, what: &str, samples: f64) -> Result<()> {
    if samples.is_finite() && samples <= MAX_BATCH_SAMPLES {
        return Ok(());
    }
    Err(Error::Argument {
        setting,
        value,
        reason: format!(
            "{what} would simulate {} samples, above the {} one command may (about ten \
             minutes): lower it",
            crate::error::show(samples),
            crate::error::show(MAX_BATCH_SAMPLES)
        ),
    })
}

/// Consecutive clipped ADC readings that count as divergence (1 ms at 20 kHz).
const ADC_CLIP_RUN_LIMIT_S: f64 = 1e-3;
/// Fraction of the metrics window with a saturated command that counts as divergence.
const SATURATION_LIMIT: f64 = 0.25;

/// Check a run against the loop's sampling rate before simulating it: frequency and amplitude
/// finite and positive, the frequency below a quarter of the sampling rate, a metrics window,
/// and at most 10 million samples.
///
/// # Errors
/// [`Error::Argument`] naming the setting at fault.
pub fn check_run(sample_rate_hz: f64, spec: &RunSpec) -> Result<()> {
    let freq = |reason: String| Error::Argument {
        setting: Setting::ReferenceFrequency,
        value: crate::error::show(spec.freq_hz),
        reason,
    };
    if !(spec.freq_hz.is_finite() && spec.freq_hz > 0.0) {
        return Err(freq("must be finite and > 0 Hz".into()));
    }
    if !(spec.amplitude_m.is_finite() && spec.amplitude_m > 0.0) {
        return Err(Error::Argument {
            setting: Setting::ReferenceAmplitude,
            value: format!("{} um", crate::error::show(spec.amplitude_m * 1e6)),
            reason: "must be finite and > 0".into(),
        });
    }
    if spec.freq_hz >= 0.25 * sample_rate_hz {
        return Err(freq(format!(
            "must be below a quarter of the sampling rate ({} Hz)",
            0.25 * sample_rate_hz
        )));
    }
    let periods = f64::from(spec.warmup_periods) + f64::from(spec.measure_periods);
    let samples = run_samples(sample_rate_hz, spec);
    if samples > MAX_RUN_SAMPLES as f64 {
        return Err(freq(format!(
            "{periods} periods at this frequency are {samples:.3e} samples at {sample_rate_hz} \
             Hz; at most {MAX_RUN_SAMPLES:e} are simulated in one run"
        )));
    }
    if spec.measure_periods == 0 {
        return Err(Error::Argument {
            setting: Setting::MeasurePeriods,
            value: "0".into(),
            reason: "the metrics window needs at least one period".into(),
        });
    }
    Ok(())
}

/// The loop's start: `plant` put at rest with its bias command held since long before, and
/// the operating point a controller resets to there (the noise-free sensor position, the
/// bias).
pub(crate) fn operating_point<P: Plant + ?Sized>(plant: &mut P) -> OperatingPoint {
    let bias = plant.bias_v();
    plant.settle(bias);
    OperatingPoint {
        y: plant.sensor_v() / plant.sensor_v_per_m(),
        u: bias,
    }
}

/// The reference of `spec` about `y0_m` on the clock of `plant` (its period and delay).
///
/// # Errors
/// The core refuses the reference (see [`super::reference::wave`]).
pub(crate) fn reference_clock<P: Plant + ?Sized>(
    plant: &P,
    spec: &RunSpec,
    y0_m: f64,
) -> Result<ReferenceClock> {
    let w = wave(spec.shape, y0_m, spec.amplitude_m, spec.freq_hz)?;
    ReferenceClock::new(w, plant.sample_period_s(), plant.delay_samples()).map_err(|e| {
        Error::Argument {
            setting: Setting::ReferenceFrequency,
            value: crate::error::show(spec.freq_hz),
            reason: e.to_string(),
        }
    })
}

/// Run `plant` (fresh, at rest) in closed loop with `controller` for `spec`, calling
/// `probe(t, controller)` after every control step (to read a controller's internals:
/// surfaces, disturbance estimate). The plant's derivative states, if it offers them, are
/// handed to the controller (ideal sensing).
///
/// # Errors
/// [`check_run`]'s, and [`Error::Diverged`] when the loop diverges: a controller fault, a
/// non-finite command, the error beyond the reference range, the sensor out of the ADC range
/// for 1 ms, or the command at its limits for more than a quarter of the window.
pub fn simulate<P: Plant + ?Sized, C: Controller + ?Sized>(
    plant: &mut P,
    controller: &mut C,
    spec: &RunSpec,
    probe: &mut dyn FnMut(f64, &C),
) -> Result<RunOutcome> {
    let dt = plant.sample_period_s();
    check_run(1.0 / dt, spec)?;
    let periods = f64::from(spec.warmup_periods) + f64::from(spec.measure_periods);
    let n_deriv = plant.derivative_order();
    let op = operating_point(plant);
    let s = plant.sensor_v_per_m();
    let y0 = op.y;
    controller.reset(op).map_err(|f| Error::Diverged {
        t_s: 0.0,
        reason: format!("the controller refused the operating point {op:?}: {f}"),
    })?;
    let clock = reference_clock(plant, spec, y0)?;

    let per_period = 1.0 / (spec.freq_hz * dt);
    let start = (f64::from(spec.warmup_periods) * per_period).round() as u64;
    let total = (periods * per_period).round() as u64;
    let clip_limit = (ADC_CLIP_RUN_LIMIT_S / dt).ceil() as u64;
    let mut window = Window::new(plant.command_range_v());
    let mut trace = spec.record.then(|| Trace::with_capacity(total as usize));
    let mut rbuf = [0.0; REFERENCE_DERIVATIVES];
    let mut rahead = [0.0; REFERENCE_DERIVATIVES];
    let mut dbuf = [0.0; REFERENCE_DERIVATIVES];
    for k in 0..total {
        let t = k as f64 * dt;
        let y_v = plant.read_sensor_v();
        let y_meas = y_v / s;
        clock.fill(k, &mut rbuf, &mut rahead);
        let derivatives = match n_deriv {
            Some(n) => {
                plant.derivatives(&mut dbuf[..=n]);
                Some(&dbuf[..=n])
            }
            None => None,
        };
        let u = controller.step(&StepInput {
            reference: &rbuf,
            y: y_meas,
            reference_ahead: Some(&rahead),
            derivatives,
        });
        probe(t, controller);
        check_command(&*controller, u, t)?;
        if k >= start {
            window.push(rbuf[0], y_meas, plant.position_m(), u);
            check_tracking(y_meas - rbuf[0], spec.amplitude_m, t)?;
        }
        if let Some(tr) = trace.as_mut() {
            tr.push(t, rbuf[0], y_meas, u, y_v, derivatives);
        }
        plant.step(u);
        if plant.faults().adc_clipped_run >= clip_limit || !plant.is_finite() {
            return Err(Error::Diverged {
                t_s: t,
                reason: "the sensor left the ADC range for 1 ms (or the plant state is not finite)"
                    .into(),
            });
        }
    }
    let (metrics, metrics_true, u_mean_v, u_pp_v) =
        window.finish(total - start, total as f64 * dt)?;
    Ok(RunOutcome {
        metrics,
        metrics_true,
        faults: plant.faults(),
        samples: total,
        y0_m: y0,
        u_mean_v,
        u_pp_v,
        trace,
    })
}

/// A controller fault or a non-finite command `u` at `t` is a divergence.
fn check_command<C: Controller + ?Sized>(controller: &C, u: f64, t: f64) -> Result<()> {
    if let Some(f) = controller.fault() {
        return Err(Error::Diverged {
            t_s: t,
            reason: format!("controller fault: {f}"),
        });
    }
    if !u.is_finite() {
        return Err(Error::Diverged {
            t_s: t,
            reason: format!("the controller returned a non-finite command ({u})"),
        });
    }
    Ok(())
}

/// A tracking error `e` at `t` beyond the reference's range (twice the amplitude) is a
/// divergence.
fn check_tracking(e: f64, amplitude_m: f64, t: f64) -> Result<()> {
    let range = 2.0 * amplitude_m;
    if e.abs() > range {
        return Err(Error::Diverged {
            t_s: t,
            reason: format!(
                "tracking lost: |error| = {:.3} um exceeds the reference range {:.3} um",
                e.abs() * 1e6,
                range * 1e6
            ),
        });
    }
    Ok(())
}

impl Trace {
    /// An empty trace with room for `samples` in its main series.
    fn with_capacity(samples: usize) -> Self {
        let mut tr = Trace::default();
        for v in [&mut tr.t, &mut tr.y_ref, &mut tr.y, &mut tr.e, &mut tr.u] {
            v.reserve(samples);
        }
        tr
    }

    /// One sample.
    fn push(&mut self, t: f64, r: f64, y: f64, u: f64, y_v: f64, derivatives: Option<&[f64]>) {
        self.t.push(t);
        self.y_ref.push(r);
        self.y.push(y);
        self.e.push(y - r);
        self.u.push(u);
        self.y_v.push(y_v);
        if let Some(d) = derivatives {
            self.derivatives.push(d.to_vec());
        }
    }
}

/// What the metrics window accumulates: the errors (measured and true) and the command's
/// mean, range and samples at its limits.
struct Window {
    acc: ErrorAccumulator,
    acc_true: ErrorAccumulator,
    u_sum: f64,
    u_min: f64,
    u_max: f64,
    /// Samples with the command at its limits.
    saturated: u64,
    /// The command's limits (V).
    lo: f64,
    hi: f64,
}

impl Window {
    /// An empty window for a command range `(lo, hi)`.
    fn new((lo, hi): (f64, f64)) -> Self {
        Window {
            acc: ErrorAccumulator::new(),
            acc_true: ErrorAccumulator::new(),
            u_sum: 0.0,
            u_min: f64::INFINITY,
            u_max: f64::NEG_INFINITY,
            saturated: 0,
            lo,
            hi,
        }
    }

    /// One sample: reference `r`, measured and true positions, command `u`.
    fn push(&mut self, r: f64, y_meas: f64, y_true: f64, u: f64) {
        self.acc.push(r, y_meas);
        self.acc_true.push(r, y_true);
        self.u_sum += u;
        self.u_min = self.u_min.min(u);
        self.u_max = self.u_max.max(u);
        self.saturated += u64::from(u <= self.lo || u >= self.hi);
    }

    /// The metrics (measured, true), the mean command and its peak-to-peak over `window`
    /// samples; a command at its limits in more than [`SATURATION_LIMIT`] of them, or no
    /// finite metrics, is a divergence at `t_end`.
    fn finish(self, window: u64, t_end: f64) -> Result<(ErrorMetrics, ErrorMetrics, f64, f64)> {
        let (lo, hi, sat_window) = (self.lo, self.hi, self.saturated);
        if sat_window as f64 > SATURATION_LIMIT * window as f64 {
            return Err(Error::Diverged {
                t_s: t_end,
                reason: format!(
                    "the command was at its limits ({lo} V / {hi} V) in {:.0} % of the metrics window",
                    100.0 * sat_window as f64 / window as f64
                ),
            });
        }
        let fin = |a: &ErrorAccumulator| {
            a.finish().ok_or(Error::Diverged {
                t_s: t_end,
                reason: "no finite metrics (empty window or non-finite error)".into(),
            })
        };
        Ok((
            fin(&self.acc)?,
            fin(&self.acc_true)?,
            self.u_sum / window as f64,
            self.u_max - self.u_min,
        ))
    }
}
