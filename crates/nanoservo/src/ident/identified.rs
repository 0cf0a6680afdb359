//! An identified linear model and the report of its fit: what `linear_model::identify`
//! returns, its sampled-data form, and its model file.

use super::fit::sampling_factor;
use super::frf::Estimator;
use crate::error::{Error, Result};
use crate::lti::{C64, CANCELLATION_THRESHOLD, Discretised, StateSpace, Zpk, zoh};
use crate::model::ModelFile;
use std::f64::consts::PI;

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
    pub structures: Vec<Tried>,
    /// The selection's acceptance threshold on the weighted error.
    pub order_threshold: f64,
    /// A structure within the threshold was found (else the best tried was kept).
    pub order_converged: bool,
    /// The simplest clean structure the data support (poles, zeros), if found.
    pub supported_orders: Option<(usize, usize)>,
    /// Pole-zero pairs that nearly cancel (see [`cancelling_pairs`]).
    pub cancelling_pairs: Vec<CancellingPair>,
}

/// One structure the selection fitted.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Tried {
    /// Poles.
    pub poles: usize,
    /// Zeros.
    pub zeros: usize,
    /// Delay (samples).
    pub delay_samples: u32,
    /// `Σ w² |G - H|²` on the decimated bins (`None`: the fit failed).
    pub weighted_sse: Option<f64>,
    /// Median relative error against the estimate on the decimated bins.
    pub median_rel_error: Option<f64>,
    /// No near-cancelling pole-zero pair and no far root.
    pub clean: bool,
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
    /// What makes the model less trustworthy (the identification's checks), each a sentence
    /// starting with the check's name.
    pub warnings: Vec<String>,
    /// RMS of the output over the record's leading rest (V): sensor noise and quantisation,
    /// when the record starts at rest.
    pub output_noise_rms_v: Option<f64>,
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
    /// # use nanoservo::ident::{Chirp, DEFAULT_ITERATIONS, DelaySpec, Estimator, LinearSettings};
    /// # use nanoservo::ident::{identify, run_chirp};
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
            poles: crate::model::pairs(m.zpk.poles()),
            zeros: crate::model::pairs(m.zpk.zeros()),
            warnings: m.warnings.clone(),
            output_noise_rms_v: m.output_noise_rms_v,
            fit: Some(crate::model::FitSummary {
                median_rel_error: m.fit.median_rel_error,
                max_rel_error: m.fit.max_rel_error,
                record: record.to_string(),
            }),
        }
    }
}
