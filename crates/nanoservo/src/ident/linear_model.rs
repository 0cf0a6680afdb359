//! Identification of a linear model `G(s)` (zeros, poles, gain) from a chirp record.
//!
//! The record is sampled data: the command `u_k` reaches the DAC after `d` samples and is held
//! (zero-order hold) and the sensor is sampled. So the record's frequency response is
//!
//! ```text
//! H(e^{jωT}) = e^{-jωTd} Z(ω) G(jω) + (aliases),   Z(ω) = (1 - e^{-jωT}) / (jωT)
//! ```
//!
//! with `G` the continuous plant from the held command (amplifier input, V) to the sensor (V).
//! A rational `G` cannot represent the delay `e^{-jωTd}` nor the hold's half-sample lag, so
//! both known factors are divided out of the H1 estimate before the fit; the model keeps `d`
//! and the sample rate, and its sampled-data form is `z^-d ZOH{G}` (the aliases are below
//! 1e-3 of `|G|` in band for a plant that rolls off above its band, as stages do).
//!
//! Fit: vector fitting ([`super::vector_fit`]) with weights
//! `w = sqrt(Δf/f) / |H| * sqrt(γ²/(1 - γ² + 0.01))`: relative error (`1/|H|`), equal weight
//! per unit of log-frequency (`sqrt(Δf/f)` against the linear bin spacing), and the inverse of
//! the H1 estimate's relative standard deviation `sqrt((1-γ²)/γ²)`, floored at 10 % of the
//! best so that modelling error, not only noise, is spread over the band.

use super::frf::{self, Estimator, FrfEstimate};
use super::record::Record;
use super::vector_fit::{self, VectorFitSettings};
use crate::error::{Error, Result, Setting};
use crate::lti::{C64, Discretised, StateSpace, Zpk, zoh};
use crate::model::ModelFile;
use rayon::prelude::*;
use std::f64::consts::PI;

/// See [`DelaySpec::Auto`].
pub const AUTO_DELAY_TOLERANCE: f64 = 1.2;
/// Most bins (evenly decimated) on which the delays of [`DelaySpec::Auto`] are compared.
pub const DELAY_SCAN_POINTS: usize = 3000;

/// Floor of `1 - γ²` in the weights (see the module docs).
pub const COHERENCE_FLOOR: f64 = 0.01;
/// Default pole-relocation iterations.
pub const DEFAULT_ITERATIONS: usize = 30;
/// Sub-bands of the fit report (log-spaced across the band).
pub const REPORT_BANDS: usize = 4;

/// The computational delay of the record, in samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DelaySpec {
    /// Known: `u_k` reaches the DAC at sample `k + d`.
    Samples(u32),
    /// Fit every delay `0..=max` and keep the largest whose weighted error is within
    /// [`AUTO_DELAY_TOLERANCE`] of the smallest. In band a rational `G` trades samples of
    /// delay against its own lag (poles, non-minimum-phase zeros, or lag of the plant's
    /// out-of-band dynamics it leaves out), so several delays fit alike: the sampled model
    /// fits whichever is kept, but only the true delay makes `G` the continuous plant.
    Auto {
        /// Largest delay tried.
        max: u32,
    },
}

/// What to identify.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearSettings {
    /// Poles `N`.
    pub poles: usize,
    /// Zeros `M < N`.
    pub zeros: usize,
    /// Band (Hz).
    pub fmin_hz: f64,
    /// Band (Hz).
    pub fmax_hz: f64,
    /// Delay between the command column and the DAC.
    pub delay: DelaySpec,
    /// Vector-fitting iterations.
    pub iterations: usize,
    /// Frequency-response estimator.
    pub estimator: Estimator,
}

/// Fit error in one sub-band: `|model - H| / |H|` on the FFT bins of the band, `H` the
/// smoothed estimate.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct BandError {
    /// Lower edge (Hz).
    pub fmin_hz: f64,
    /// Upper edge (Hz).
    pub fmax_hz: f64,
    /// Bins in the band.
    pub points: usize,
    /// Median relative error.
    pub median_rel_error: f64,
    /// Largest relative error.
    pub max_rel_error: f64,
    /// Mean coherence of the estimate in the band.
    pub mean_coherence: f64,
}

/// How well the model fits the estimate, and how the estimate was made.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FitReport {
    /// Median relative error over the band's bins.
    pub median_rel_error: f64,
    /// Largest relative error over the band's bins.
    pub max_rel_error: f64,
    /// Per sub-band.
    pub bands: Vec<BandError>,
    /// FFT bins fitted.
    pub points: usize,
    /// Estimator used.
    pub estimator: Estimator,
    /// Segment length (samples; the whole record for the Fourier estimator).
    pub segment_len: usize,
    /// Segments averaged.
    pub segments: usize,
    /// Bin spacing (Hz).
    pub resolution_hz: f64,
    /// Vector-fitting iterations run.
    pub iterations: usize,
    /// Weighted squared error per delay tried (`(delay_samples, Σ w² |G - H|²)`; for
    /// `auto`, on at most [`DELAY_SCAN_POINTS`] decimated bins).
    pub delay_candidates: Vec<(u32, f64)>,
    /// Pole-zero pairs that nearly cancel (see [`cancelling_pairs`]).
    pub cancelling_pairs: Vec<CancellingPair>,
}

/// A pole and a zero (pairs, or real) closer than [`CANCELLATION_THRESHOLD`] of the pole's
/// `|Re|`: together they change `|G(jω)|` by at most about `|p - z|/|Re p|` anywhere, so the
/// data needed two (or one) fewer poles and zeros; a design model may drop them.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CancellingPair {
    /// Pole natural frequency (Hz).
    pub freq_hz: f64,
    /// Pole damping ratio.
    pub zeta: f64,
    /// `|p - z| / |Re p|`.
    pub effect: f64,
}

/// See [`CancellingPair`].
pub const CANCELLATION_THRESHOLD: f64 = 0.05;

/// Near-cancelling pole-zero pairs of `zpk` (each zero used once, nearest pole first).
pub fn cancelling_pairs(zpk: &Zpk) -> Vec<CancellingPair> {
    let mut used = vec![false; zpk.zeros().len()];
    let mut out = Vec::new();
    for p in zpk.poles().iter().filter(|p| p.im >= 0.0) {
        let best = zpk
            .zeros()
            .iter()
            .enumerate()
            .filter(|(i, z)| {
                !used[*i] && (z.im >= 0.0) == (p.im >= 0.0) && (z.im == 0.0) == (p.im == 0.0)
            })
            .map(|(i, z)| (i, (z - p).norm() / p.re.abs().max(1e-300)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((i, effect)) = best {
            if effect < CANCELLATION_THRESHOLD {
                used[i] = true;
                out.push(CancellingPair {
                    freq_hz: p.norm() / (2.0 * PI),
                    zeta: -p.re / p.norm(),
                    effect,
                });
            }
        }
    }
    out
}

/// An identified model.
#[derive(Clone, Debug, PartialEq)]
pub struct IdentifiedModel {
    /// Continuous plant (rad/s), amplifier-input V to sensor V.
    pub zpk: Zpk,
    /// Samples of delay before the hold.
    pub delay_samples: u32,
    /// Sample rate of the record (Hz).
    pub sample_rate_hz: f64,
    /// Band fitted (Hz).
    pub fmin_hz: f64,
    /// Band fitted (Hz).
    pub fmax_hz: f64,
    /// Fit quality.
    pub fit: FitReport,
}

/// The zero-order hold's factor `(1 - e^{-jωT})/(jωT)` at `f_hz`.
pub fn zoh_factor(f_hz: f64, sample_rate_hz: f64) -> C64 {
    let x = 2.0 * PI * f_hz / sample_rate_hz;
    if x == 0.0 {
        return C64::new(1.0, 0.0);
    }
    (C64::new(1.0, 0.0) - C64::new(0.0, -x).exp()) / C64::new(0.0, x)
}

/// `e^{-jωTd} Z(ω)`: delay and hold at `f_hz`.
pub fn sampling_factor(f_hz: f64, sample_rate_hz: f64, delay_samples: u32) -> C64 {
    let x = 2.0 * PI * f_hz / sample_rate_hz * f64::from(delay_samples);
    C64::new(0.0, -x).exp() * zoh_factor(f_hz, sample_rate_hz)
}

impl IdentifiedModel {
    /// The continuous model with its delay, `G(jω) e^{-jωTd}` (`Td` = delay samples / rate),
    /// at `f_hz`: what a continuous-time tool represents (with the delay as a Padé).
    pub fn delayed_response_hz(&self, f_hz: f64) -> C64 {
        let x = 2.0 * PI * f_hz / self.sample_rate_hz * f64::from(self.delay_samples);
        self.zpk.freq_response_hz(f_hz) * C64::new(0.0, -x).exp()
    }

    /// The sampled model from the command column to the output, `z^-d ZOH{G}(z)`: `G`
    /// discretised exactly (zero-order hold, matrix exponential of its modal realisation) at
    /// the record's rate, then the delay's shift register.
    ///
    /// ```
    /// # use nanoservo::ident::{Chirp, DelaySpec, LinearSettings, identify, run_chirp};
    /// # use nanoservo::ident::{frf::Estimator, linear_model::DEFAULT_ITERATIONS};
    /// # use nanoservo::stage::StageConfig;
    /// let chirp = Chirp { duration_s: 2.0, ..Chirp::paper() };
    /// let (record, _) = run_chirp(&StageConfig::reference(), 1, &chirp)?;
    /// let s = LinearSettings {
    ///     poles: 2,
    ///     zeros: 0,
    ///     fmin_hz: 10.0,
    ///     fmax_hz: 1500.0,
    ///     delay: DelaySpec::Samples(1),
    ///     iterations: DEFAULT_ITERATIONS,
    ///     estimator: Estimator::Auto,
    /// };
    /// let m = identify(&record, &s, "chirp")?;
    /// // far below the rate, the hold is a half-sample delay, as the fit's approximation says
    /// let d = m.sampled_model()?;
    /// let exact = d.freq_response_hz(20.0).unwrap();
    /// let approx = m.sampled_response_hz(20.0);
    /// assert!((exact - approx).norm() < 1e-4 * exact.norm(), "{exact} vs {approx}");
    /// # Ok::<(), nanoservo::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::Lti`]: the model cannot be realised (never for a model `identify` returns).
    pub fn sampled_model(&self) -> Result<Discretised> {
        let lti = |source| Error::Lti {
            context: "identified model".into(),
            source,
        };
        let d = zoh(&self.zpk.realise().map_err(lti)?, 1.0 / self.sample_rate_hz).map_err(lti)?;
        Ok(Discretised {
            ss: StateSpace::delay(self.delay_samples as usize)
                .series(&d.ss)
                .map_err(lti)?,
            sample_period_s: d.sample_period_s,
        })
    }

    /// The model's response as the record sees it: `e^{-jωTd} Z(ω) G(jω)`.
    pub fn sampled_response_hz(&self, f_hz: f64) -> C64 {
        self.zpk.freq_response_hz(f_hz)
            * sampling_factor(f_hz, self.sample_rate_hz, self.delay_samples)
    }
}

/// Highest model order `identify` fits.
pub const MAX_POLES: usize = 40;

/// Check orders and band against the record's sample rate; errors name the argument.
pub fn check_settings(s: &LinearSettings, sample_rate_hz: f64) -> Result<()> {
    let nyquist = 0.5 * sample_rate_hz;
    if s.poles == 0 {
        return Err(Error::Argument {
            setting: Setting::ModelPoles,
            value: "0".into(),
            reason: "need at least one pole".into(),
        });
    }
    if s.poles > MAX_POLES {
        return Err(Error::Argument {
            setting: Setting::ModelPoles,
            value: s.poles.to_string(),
            reason: format!("at most {MAX_POLES} (the fit is for stage models, not for filters)"),
        });
    }
    if s.zeros >= s.poles {
        return Err(Error::Argument {
            setting: Setting::ModelZeros,
            value: s.zeros.to_string(),
            reason: format!("must be fewer than the poles ({})", s.poles),
        });
    }
    if !(s.fmin_hz.is_finite() && s.fmin_hz > 0.0 && s.fmin_hz < nyquist) {
        return Err(Error::Argument {
            setting: Setting::BandLow,
            value: crate::error::show(s.fmin_hz),
            reason: format!("must lie in (0, Nyquist = {nyquist} Hz)"),
        });
    }
    if !(s.fmax_hz.is_finite() && s.fmax_hz > 0.0 && s.fmax_hz < nyquist) {
        return Err(Error::Argument {
            setting: Setting::BandHigh,
            value: crate::error::show(s.fmax_hz),
            reason: format!("must lie in (0, Nyquist = {nyquist} Hz)"),
        });
    }
    if s.fmin_hz >= s.fmax_hz {
        return Err(Error::Argument {
            setting: Setting::BandLow,
            value: crate::error::show(s.fmin_hz),
            reason: format!("must be below the upper band edge ({} Hz)", s.fmax_hz),
        });
    }
    Ok(())
}

/// Estimate the frequency response of `record` in the band and fit the model.
/// `origin` names the record in errors.
pub fn identify(record: &Record, s: &LinearSettings, origin: &str) -> Result<IdentifiedModel> {
    let fs = record.sample_rate_hz();
    check_settings(s, fs)?;
    let est = frf::estimate(record, s.estimator, s.fmin_hz, s.fmax_hz, origin)?;
    fit_estimate(&est, fs, s, origin)
}

/// Fit a model to an H1 estimate (see [`identify`]).
pub fn fit_estimate(
    est: &FrfEstimate,
    sample_rate_hz: f64,
    s: &LinearSettings,
    origin: &str,
) -> Result<IdentifiedModel> {
    let n = est.freq_hz.len();
    let need = 2 * s.poles + 2;
    if n < need {
        return Err(Error::Record {
            file: origin.to_string(),
            line: None,
            message: format!(
                "record too short for the band: {n} frequency bins in [{}, {}] Hz at {:.4} Hz \
                 resolution, {} poles need at least {need}",
                s.fmin_hz, s.fmax_hz, est.resolution_hz, s.poles
            ),
        });
    }
    let delays: Vec<u32> = match s.delay {
        DelaySpec::Samples(d) => vec![d],
        DelaySpec::Auto { max } => (0..=max).collect(),
    };
    let fit_with = |d: u32, step: usize| -> Result<vector_fit::VectorFit> {
        let idx: Vec<usize> = (0..n).step_by(step).collect();
        let unsample = |h: &[C64]| -> Vec<C64> {
            idx.iter()
                .map(|&i| h[i] / sampling_factor(est.freq_hz[i], sample_rate_hz, d))
                .collect()
        };
        let freq: Vec<f64> = idx.iter().map(|&i| est.freq_hz[i]).collect();
        let coh: Vec<f64> = idx.iter().map(|&i| est.coherence[i]).collect();
        let g = unsample(&est.h);
        // (|e^{-jωTd}| = 1: the weights, and so the errors, compare across delays)
        let w = weights(
            &freq,
            &unsample(&est.h_smooth),
            &coh,
            est.resolution_hz * step as f64,
        );
        let om: Vec<f64> = freq.iter().map(|f| 2.0 * PI * f).collect();
        vector_fit::fit(
            &om,
            &g,
            &w,
            VectorFitSettings {
                poles: s.poles,
                zeros: s.zeros,
                iterations: s.iterations,
                min_real_part: PI * est.resolution_hz,
            },
        )
        .map_err(|e| Error::Record {
            file: origin.to_string(),
            line: None,
            message: format!("fitting {} poles and {} zeros: {e}", s.poles, s.zeros),
        })
    };
    // several delays: compare them on at most DELAY_SCAN_POINTS bins, then fit the chosen on all
    let (delay, candidates) = if delays.len() == 1 {
        (delays[0], vec![])
    } else {
        let step = n.div_ceil(DELAY_SCAN_POINTS);
        let fits = delays
            .par_iter()
            .map(|&d| fit_with(d, step).map(|f| (d, f.weighted_sse)))
            .collect::<Vec<_>>()
            .into_iter()
            .collect::<Result<Vec<_>>>()?;
        let least = fits.iter().map(|c| c.1).fold(f64::INFINITY, f64::min);
        // the largest delay that fits (nearly) as well as the best
        let d = fits
            .iter()
            .filter(|c| c.1 <= AUTO_DELAY_TOLERANCE * least)
            .map(|c| c.0)
            .max()
            .unwrap_or(delays[0]);
        (d, fits)
    };
    let vf = fit_with(delay, 1)?;
    let candidates = if candidates.is_empty() {
        vec![(delay, vf.weighted_sse)]
    } else {
        candidates
    };

    let zpk = Zpk::new(vf.zeros.clone(), vf.poles.clone(), vf.gain).map_err(|e| Error::Lti {
        context: "identified model".into(),
        source: e,
    })?;
    // against the smoothed estimate, both sides with the record's delay and hold
    let rel: Vec<f64> = est
        .freq_hz
        .iter()
        .zip(&est.h_smooth)
        .map(|(&f, hm)| {
            let model = zpk.freq_response_hz(f) * sampling_factor(f, sample_rate_hz, delay);
            (model - hm).norm() / hm.norm().max(1e-300)
        })
        .collect();
    let fit = FitReport {
        median_rel_error: median(&rel),
        max_rel_error: rel.iter().cloned().fold(0.0, f64::max),
        bands: band_errors(&est.freq_hz, &rel, &est.coherence, s.fmin_hz, s.fmax_hz),
        points: n,
        estimator: est.estimator,
        segment_len: est.segment_len,
        segments: est.segments,
        resolution_hz: est.resolution_hz,
        iterations: vf.iterations,
        delay_candidates: candidates,
        cancelling_pairs: cancelling_pairs(&zpk),
    };
    Ok(IdentifiedModel {
        zpk,
        delay_samples: delay,
        sample_rate_hz,
        fmin_hz: s.fmin_hz,
        fmax_hz: s.fmax_hz,
        fit,
    })
}

/// Least-squares weights (see the module docs).
fn weights(freq_hz: &[f64], g: &[C64], coherence: &[f64], df: f64) -> Vec<f64> {
    freq_hz
        .iter()
        .zip(g)
        .zip(coherence)
        .map(|((&f, gm), &c)| {
            let mag = gm.norm();
            if mag > 0.0 {
                (df / f).sqrt() / mag * (c / (1.0 - c + COHERENCE_FLOOR)).sqrt()
            } else {
                0.0
            }
        })
        .collect()
}

/// Median of a non-empty slice (0 for an empty one).
pub fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

fn band_errors(
    freq_hz: &[f64],
    rel: &[f64],
    coherence: &[f64],
    fmin: f64,
    fmax: f64,
) -> Vec<BandError> {
    (0..REPORT_BANDS)
        .map(|b| {
            let lo = fmin * (fmax / fmin).powf(b as f64 / REPORT_BANDS as f64);
            let hi = fmin * (fmax / fmin).powf((b + 1) as f64 / REPORT_BANDS as f64);
            let idx: Vec<usize> = (0..freq_hz.len())
                .filter(|&i| {
                    freq_hz[i] >= lo
                        && (freq_hz[i] < hi || (b + 1 == REPORT_BANDS && freq_hz[i] <= hi))
                })
                .collect();
            let r: Vec<f64> = idx.iter().map(|&i| rel[i]).collect();
            BandError {
                fmin_hz: lo,
                fmax_hz: hi,
                points: idx.len(),
                median_rel_error: median(&r),
                max_rel_error: r.iter().cloned().fold(0.0, f64::max),
                mean_coherence: if idx.is_empty() {
                    0.0
                } else {
                    idx.iter().map(|&i| coherence[i]).sum::<f64>() / idx.len() as f64
                },
            }
        })
        .collect()
}

impl IdentifiedModel {
    /// As a model file; `record` names the data it came from.
    pub fn to_file(&self, record: &str) -> ModelFile {
        let m = self;
        ModelFile {
            sample_rate_hz: m.sample_rate_hz,
            delay_samples: m.delay_samples,
            fmin_hz: m.fmin_hz,
            fmax_hz: m.fmax_hz,
            gain: m.zpk.gain(),
            poles: crate::model::model_file::pairs(m.zpk.poles()),
            zeros: crate::model::model_file::pairs(m.zpk.zeros()),
            fit: Some(crate::model::model_file::FitSummary {
                median_rel_error: m.fit.median_rel_error,
                max_rel_error: m.fit.max_rel_error,
                record: record.to_string(),
            }),
        }
    }
}
