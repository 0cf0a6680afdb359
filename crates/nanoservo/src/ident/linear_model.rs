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

use super::checks;
use super::frf::{self, Estimator, FrfEstimate};
use super::record::Record;
use super::vector_fit::{self, VectorFitSettings};
use crate::error::{Error, Result, Setting};
use crate::lti::{C64, Discretised, StateSpace, Zpk, zoh};
use crate::model::ModelFile;
use std::f64::consts::PI;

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
    /// Found from the data with the model's orders ([`super::structure`]): every delay
    /// `0..=max` is tried with every order, and the simplest model that fits is kept. A
    /// high-order `G` can trade samples of delay against its own lag (well-damped poles
    /// above the band, or a lead network), a low-order one cannot, so the parsimonious
    /// choice is the delay the data show.
    Auto {
        /// Largest delay tried.
        max: u32,
    },
}

/// What to identify.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearSettings {
    /// Poles `N`; `None`: chosen from the data ([`super::structure`]).
    pub poles: Option<usize>,
    /// Zeros `M < N`; `None`: chosen from the data.
    pub zeros: Option<usize>,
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
    /// Median relative standard deviation of the estimate in the band (its noise).
    pub median_rel_std: f64,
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
    /// `Σ w² |G - H|²` of the model on every bin.
    pub weighted_sse: f64,
    /// Per delay tried, the smallest weighted squared error of any structure with it, on the
    /// selection's decimated bins (`(delay_samples, Σ w² |G - H|²)`).
    pub delay_candidates: Vec<(u32, f64)>,
    /// Every structure the selection fitted.
    pub structures: Vec<super::structure::Tried>,
    /// The selection's acceptance threshold on the weighted error.
    pub order_threshold: f64,
    /// A structure within the threshold was found (else the best tried was kept).
    pub order_converged: bool,
    /// The simplest clean structure the data support (poles, zeros), if found.
    pub supported_orders: Option<(usize, usize)>,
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

pub use crate::lti::CANCELLATION_THRESHOLD;

/// Near-cancelling pole-zero pairs of `zpk` (see [`Zpk::near_cancellations`]).
pub fn cancelling_pairs(zpk: &Zpk) -> Vec<CancellingPair> {
    zpk.near_cancellations(CANCELLATION_THRESHOLD)
        .into_iter()
        .map(|(p, _, effect)| CancellingPair {
            freq_hz: p.norm() / (2.0 * PI),
            zeta: -p.re / p.norm(),
            effect,
        })
        .collect()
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
    /// What makes the model less trustworthy ([`super::checks`]), each a sentence starting
    /// with the check's name.
    pub warnings: Vec<String>,
    /// RMS of the output over the record's leading rest (V): sensor noise and quantisation,
    /// when the record starts at rest.
    pub output_noise_rms_v: Option<f64>,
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
    ///     poles: Some(2),
    ///     zeros: Some(0),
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
    if s.poles == Some(0) {
        return Err(Error::Argument {
            setting: Setting::ModelPoles,
            value: "0".into(),
            reason: "need at least one pole".into(),
        });
    }
    if let Some(p) = s.poles.filter(|p| *p > MAX_POLES) {
        return Err(Error::Argument {
            setting: Setting::ModelPoles,
            value: p.to_string(),
            reason: format!("at most {MAX_POLES} (the fit is for stage models, not for filters)"),
        });
    }
    if let Some(z) = s.zeros {
        let bound = s.poles.unwrap_or(MAX_POLES);
        if z >= bound {
            return Err(Error::Argument {
                setting: Setting::ModelZeros,
                value: z.to_string(),
                reason: format!("must be fewer than the poles ({bound})"),
            });
        }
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

/// Estimate the frequency response of `record` in the band and fit the model, with the
/// checks of [`super::checks`] before and after (their warnings in
/// [`IdentifiedModel::warnings`]). `origin` names the record in errors.
///
/// # Errors
/// Bad settings, a record too short for the band, no model could be fitted, or a finding
/// that makes the record or the model unusable ([`Error::Unusable`]).
pub fn identify(record: &Record, s: &LinearSettings, origin: &str) -> Result<IdentifiedModel> {
    let fs = record.sample_rate_hz();
    check_settings(s, fs)?;
    // what no fit can repair is refused before fitting
    let mut findings = checks::record_findings(record, s);
    checks::verdict(&findings, origin)?;
    let est = frf::estimate(record, s.estimator, s.fmin_hz, s.fmax_hz, origin)?;
    findings.extend(checks::estimate_findings(&est, s));
    checks::verdict(&findings, origin)?;
    let mut m = fit_estimate(&est, fs, s, origin)?;
    findings.extend(checks::model_findings(&m, &est, s));
    m.warnings = checks::verdict(&findings, origin)?;
    m.output_noise_rms_v = frf::starts_and_ends_at_rest(record).then(|| {
        let rest = &record.y[..frf::rest_samples(record.len())];
        let mean = rest.iter().sum::<f64>() / rest.len() as f64;
        (rest.iter().map(|y| (y - mean).powi(2)).sum::<f64>() / rest.len() as f64).sqrt()
    });
    Ok(m)
}

/// Fit `n` poles and `m` zeros with `d` samples of delay to every `step`-th bin of `est`.
pub(super) fn fit_structure(
    est: &FrfEstimate,
    sample_rate_hz: f64,
    (n, m, d): (usize, usize, u32),
    step: usize,
    iterations: usize,
) -> std::result::Result<vector_fit::VectorFit, vector_fit::FitError> {
    let (om, g, w) = fit_data(est, sample_rate_hz, d, step);
    vector_fit::fit(
        &om,
        &g,
        &w,
        VectorFitSettings {
            poles: n,
            zeros: m,
            iterations,
            min_real_part: PI * est.resolution_hz,
        },
    )
}

/// Median relative error of `vf` (with `d` samples of delay) against the smoothed estimate on
/// every `step`-th bin.
pub(super) fn median_rel_error(
    est: &FrfEstimate,
    sample_rate_hz: f64,
    vf: &vector_fit::VectorFit,
    d: u32,
    step: usize,
) -> f64 {
    let Ok(z) = Zpk::new(vf.zeros.clone(), vf.poles.clone(), vf.gain) else {
        return f64::INFINITY;
    };
    let rel: Vec<f64> = (0..est.freq_hz.len())
        .step_by(step.max(1))
        .map(|i| {
            let f = est.freq_hz[i];
            let h = est.h_smooth[i];
            (z.freq_response_hz(f) * sampling_factor(f, sample_rate_hz, d) - h).norm()
                / h.norm().max(1e-300)
        })
        .collect();
    median(&rel)
}

/// [`vector_fit::refine`] of `start` on every bin of `est` with `d` samples of delay.
pub(super) fn refine_structure(
    est: &FrfEstimate,
    sample_rate_hz: f64,
    d: u32,
    start: &vector_fit::VectorFit,
) -> std::result::Result<vector_fit::VectorFit, vector_fit::FitError> {
    let (om, g, w) = fit_data(est, sample_rate_hz, d, 1);
    vector_fit::refine(
        &om,
        &g,
        &w,
        VectorFitSettings {
            poles: start.poles.len(),
            zeros: start.zeros.len(),
            iterations: 0,
            min_real_part: PI * est.resolution_hz,
        },
        &start.poles,
        &start.zeros,
    )
}

/// Angular frequencies, `H / (e^{-jωTd} Z(ω))` and weights on every `step`-th bin.
fn fit_data(
    est: &FrfEstimate,
    sample_rate_hz: f64,
    d: u32,
    step: usize,
) -> (Vec<f64>, Vec<C64>, Vec<f64>) {
    let idx: Vec<usize> = (0..est.freq_hz.len()).step_by(step.max(1)).collect();
    let unsample = |h: &[C64]| -> Vec<C64> {
        idx.iter()
            .map(|&i| h[i] / sampling_factor(est.freq_hz[i], sample_rate_hz, d))
            .collect()
    };
    let freq: Vec<f64> = idx.iter().map(|&i| est.freq_hz[i]).collect();
    let coh: Vec<f64> = idx.iter().map(|&i| est.coherence[i]).collect();
    // (|e^{-jωTd}| = 1: the weights, and so the errors, compare across delays)
    let w: Vec<f64> = weights(
        &freq,
        &unsample(&est.h_smooth),
        &coh,
        est.resolution_hz * step as f64,
    )
    .iter()
    .zip(&idx)
    .map(|(w, &i)| w * est.trust[i])
    .collect();
    let om = freq.iter().map(|f| 2.0 * PI * f).collect();
    (om, unsample(&est.h), w)
}

/// Fit a model to an H1 estimate (see [`identify`]): the structure (orders and delay) the
/// settings leave open is chosen by [`super::structure::select`], then the chosen structure is
/// fitted on every bin (fresh, and polished from the selection's fit; the better is kept).
///
/// # Errors
/// A record too short for the orders, or no model could be fitted.
pub fn fit_estimate(
    est: &FrfEstimate,
    sample_rate_hz: f64,
    s: &LinearSettings,
    origin: &str,
) -> Result<IdentifiedModel> {
    let n = est.freq_hz.len();
    let poles_needed = s.poles.unwrap_or(2);
    let need = 2 * poles_needed + 2;
    if n < need {
        return Err(Error::Record {
            file: origin.to_string(),
            line: None,
            message: format!(
                "record too short for the band: {n} frequency bins in [{}, {}] Hz at {:.4} Hz \
                 resolution, {poles_needed} poles need at least {need}",
                s.fmin_hz, s.fmax_hz, est.resolution_hz
            ),
        });
    }
    let sel = super::structure::select(est, sample_rate_hz, s, origin)?;
    let (poles, zeros, delay) = (sel.poles, sel.zeros, sel.delay_samples);
    let fresh = fit_structure(est, sample_rate_hz, (poles, zeros, delay), 1, s.iterations);
    let refined = refine_structure(est, sample_rate_hz, delay, &sel.start);
    // the polished selection keeps the selection's verdict (no root the data do not
    // determine); a fresh fit on every bin replaces it only if it is as clean and better
    let supported = |f: &vector_fit::VectorFit| {
        Zpk::new(f.zeros.clone(), f.poles.clone(), f.gain)
            .is_ok_and(|z| super::structure::unsupported_roots(&z, s.fmin_hz, s.fmax_hz) == 0)
    };
    let vf = match (fresh, refined) {
        (Ok(a), Ok(b)) => {
            let better = a.weighted_sse < b.weighted_sse;
            match (supported(&a), supported(&b)) {
                (true, false) => a,
                (false, true) => b,
                _ if better => a,
                _ => b,
            }
        }
        (Ok(a), Err(_)) | (Err(_), Ok(a)) => a,
        (Err(e), Err(_)) => {
            return Err(Error::Record {
                file: origin.to_string(),
                line: None,
                message: format!("fitting {poles} poles and {zeros} zeros: {e}"),
            });
        }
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
        bands: band_errors(est, &rel, s.fmin_hz, s.fmax_hz),
        points: n,
        estimator: est.estimator,
        segment_len: est.segment_len,
        segments: est.segments,
        resolution_hz: est.resolution_hz,
        iterations: vf.iterations,
        weighted_sse: vf.weighted_sse,
        delay_candidates: sel.delay_candidates(),
        structures: sel.tried.clone(),
        order_threshold: sel.threshold,
        order_converged: sel.converged,
        supported_orders: sel.parsimonious,
        cancelling_pairs: cancelling_pairs(&zpk),
    };
    Ok(IdentifiedModel {
        zpk,
        delay_samples: delay,
        sample_rate_hz,
        fmin_hz: s.fmin_hz,
        fmax_hz: s.fmax_hz,
        fit,
        warnings: Vec::new(),
        output_noise_rms_v: None,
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

fn band_errors(est: &FrfEstimate, rel: &[f64], fmin: f64, fmax: f64) -> Vec<BandError> {
    let (freq_hz, coherence) = (&est.freq_hz, &est.coherence);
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
                median_rel_std: median(&idx.iter().map(|&i| est.rel_std[i]).collect::<Vec<_>>()),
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
            warnings: m.warnings.clone(),
            output_noise_rms_v: m.output_noise_rms_v,
            fit: Some(crate::model::model_file::FitSummary {
                median_rel_error: m.fit.median_rel_error,
                max_rel_error: m.fit.max_rel_error,
                record: record.to_string(),
            }),
        }
    }
}
