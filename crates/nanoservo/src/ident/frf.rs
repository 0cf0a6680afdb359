//! Frequency-response estimation from a record, by two estimators.
//!
//! **Welch H1** (any excitation): record means removed (the command's DC bias and the output's
//! operating point), each segment detrended by a least-squares line (a slow output drift would
//! otherwise leak into the lowest bins) and weighted by a periodic Hann window, segments
//! overlapping by at least half and spread over the whole record;
//!
//! ```text
//! H1(f) = S_uy(f) / S_uu(f),   γ²(f) = |S_uy|² / (S_uu S_yy),   S_ab = Σ_m conj(A_m) B_m
//! ```
//!
//! H1 is unbiased by output noise (the command is known exactly). Windowing a segment cuts
//! the transient response of a lightly damped mode that a sweep excites, which biases H1 at
//! the resonance by about 2 % for the reference stage's 716 Hz mode (ζ = 0.008) with 1.6 s
//! segments, and a sweep's first and last frequencies fall where the windows vanish.
//!
//! **Whole-record Fourier transform** (a record that starts and ends at rest, as
//! `nanoservo experiment chirp` writes): with the system at rest at both ends, the DFT of the
//! record relates input and output exactly, `Y_k = G(e^{jω_k T}) U_k` (no window, no leakage,
//! no bias at resonances, band edges as good as the middle), so `H_k = Y_k/U_k` per bin (the
//! paper's "FRF by Fourier transform"). The output's drift below the band is removed first
//! ([`output_drift`], a Gaussian smoother whose response at `fmin` is 1e-4): a hysteresis
//! state that walks to its minor loop during an unconditioned sweep (or a sensor that
//! drifts) moves the output between the rests, and its step would otherwise leak into every
//! bin (on the reference stage's unconditioned record: 4.5 % median, 130 % max error of a
//! 10/4 model against the true plant; 0.6 % and 1.5 % with the drift removed). A smoothed estimate and a coherence, for weights and reports, come from a local linear
//! least-squares fit `Y_j ≈ (a + b (j - k)) U_j` over [`DANIELL_HALF_WIDTH`] bins either side
//! of bin `k` (the local polynomial method of Pintelon et al., without its transient term):
//! `a` is the smoothed `H`, `γ² = 1 - residual/Σ|Y_j|²` the coherence, and the residual its
//! standard deviation. Unlike a plain Daniell average it does not read the slope of `H`
//! across a resonance as noise.

use super::record::Record;
use crate::error::{Error, Result, Setting};
use crate::lti::C64;
use realfft::RealFftPlanner;

/// Overlap of consecutive segments (fraction of a segment).
pub(crate) const OVERLAP: f64 = 0.5;
/// Fewest segments the automatic segment length allows.
pub(crate) const MIN_SEGMENTS: usize = 8;
/// The lowest frequency of the band must be at least this many bins above DC (the Hann main
/// lobe is ±2 bins wide).
pub(crate) const MIN_BINS_BELOW_FMIN: f64 = 4.0;

/// Welch settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct WelchSettings {
    /// Samples per segment.
    pub segment_len: usize,
    /// Number of segments.
    pub segments: usize,
}

/// Segments of length `l` overlapping by at least [`OVERLAP`] that cover `n` samples.
fn covering_segments(n: usize, l: usize) -> usize {
    if n < l {
        0
    } else {
        let hop = ((1.0 - OVERLAP) * l as f64) as usize;
        (n - l).div_ceil(hop.max(1)) + 1
    }
}

impl WelchSettings {
    /// Longest power-of-two segment that still gives [`MIN_SEGMENTS`] segments overlapping by
    /// at least half (fine resolution keeps lightly damped resonances unbiased), provided it
    /// resolves `fmin_hz` ([`MIN_BINS_BELOW_FMIN`] bins above DC). The segments are spread
    /// evenly from the first sample to the last, so every sample is used. Errors name the
    /// record's length and what the band needs.
    pub(crate) fn for_record(
        n: usize,
        sample_rate_hz: f64,
        fmin_hz: f64,
        origin: &str,
    ) -> Result<Self> {
        // in f64 first: a tiny fmin must give "too short", not a wrapped length
        let need = (MIN_BINS_BELOW_FMIN * sample_rate_hz / fmin_hz).ceil();
        let min_len = if need.is_finite() && need <= n as f64 {
            (need as usize).next_power_of_two().max(16)
        } else {
            // longer than the record: reported below, computed without overflow
            let l = need.log2().ceil().exp2().max(16.0);
            let need_n = l + (MIN_SEGMENTS - 1) as f64 * (l / 2.0);
            return Err(Error::Record {
                file: origin.to_string(),
                line: None,
                message: format!(
                    "record too short for fmin = {} Hz: {n} samples ({:.3} s); the band needs \
                     {MIN_SEGMENTS} half-overlapping segments of {l:.3e} samples, i.e. at least \
                     {need_n:.3e} samples",
                    crate::error::show(fmin_hz),
                    n as f64 / sample_rate_hz,
                ),
            });
        };
        let mut len = min_len;
        if covering_segments(n, len) < MIN_SEGMENTS {
            let need_n = min_len + (MIN_SEGMENTS - 1) * (min_len / 2);
            return Err(Error::Record {
                file: origin.to_string(),
                line: None,
                message: format!(
                    "record too short for fmin = {fmin_hz} Hz: {n} samples ({:.3} s); the band \
                     needs {MIN_SEGMENTS} half-overlapping segments of {min_len} samples, i.e. \
                     at least {need_n} samples ({:.3} s)",
                    n as f64 / sample_rate_hz,
                    need_n as f64 / sample_rate_hz
                ),
            });
        }
        while covering_segments(n, 2 * len) >= MIN_SEGMENTS {
            len *= 2;
        }
        Ok(Self {
            segment_len: len,
            segments: covering_segments(n, len),
        })
    }

    /// First sample of segment `m` in a record of `n` samples (evenly spread, the last segment
    /// ending at the last sample).
    pub(crate) fn segment_start(&self, m: usize, n: usize) -> usize {
        if self.segments <= 1 {
            0
        } else {
            ((n - self.segment_len) as f64 * m as f64 / (self.segments - 1) as f64).round() as usize
        }
    }
}

/// Bins either side of a bin in the whole-record estimator's local fit.
pub const DANIELL_HALF_WIDTH: usize = 4;

/// Which estimator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Estimator {
    /// Whole-record Fourier transform when the record starts and ends at rest, else Welch.
    Auto,
    /// Welch-averaged H1.
    Welch,
    /// Whole-record Fourier transform (the record must start and end at rest).
    Fourier,
}

impl Estimator {
    /// Every value.
    pub const ALL: [Estimator; 3] = [Estimator::Auto, Estimator::Welch, Estimator::Fourier];

    /// Name as on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Estimator::Auto => "auto",
            Estimator::Welch => "welch",
            Estimator::Fourier => "fourier",
        }
    }
}

/// An estimated frequency response on the FFT bins inside a band.
#[derive(Clone, Debug, PartialEq)]
pub struct FrfEstimate {
    /// Bin frequencies (Hz).
    pub freq_hz: Vec<f64>,
    /// Estimate per bin (output units per input unit).
    pub h: Vec<C64>,
    /// Smoothed estimate (the same as `h` for Welch; Daniell-smoothed H1 for the whole-record
    /// estimator), for weights and reports.
    pub h_smooth: Vec<C64>,
    /// Magnitude-squared coherence in `[0, 1]`.
    pub coherence: Vec<f64>,
    /// Relative standard deviation of `h_smooth` from the noise the estimate saw.
    pub rel_std: Vec<f64>,
    /// Power of the command per bin (`|U_k|²`, or the Welch auto-spectrum), for the check that
    /// the command excites the whole band.
    pub input_power: Vec<f64>,
    /// How far each bin can be trusted to show the settled plant (1: fully; 0 where the
    /// output's drift below the band stands out against the response there), a factor of the
    /// fit's weights.
    pub trust: Vec<f64>,
    /// Estimator used (`Welch` or `Fourier`).
    pub estimator: Estimator,
    /// Samples per segment (the whole record for `Fourier`).
    pub segment_len: usize,
    /// Segments averaged (1 for `Fourier`).
    pub segments: usize,
    /// Bin spacing (Hz).
    pub resolution_hz: f64,
}

/// Samples the command must stay at its first (last) value for a record to count as starting
/// (ending) at rest: 0.5 % of the record, at least 64.
pub(crate) fn rest_samples(n: usize) -> usize {
    (n / 200).max(64)
}

/// The command is held at its first value over the first [`rest_samples`] and at its last
/// value over the last ones.
pub(crate) fn starts_and_ends_at_rest(record: &Record) -> bool {
    let n = record.len();
    let m = rest_samples(n);
    if n < 4 * m {
        return false;
    }
    let held = |v: &[f64]| v.iter().all(|&x| x == v[0]);
    held(&record.u[..m]) && held(&record.u[n - m..])
}

/// Estimate with `estimator` (see [`Estimator`]); `origin` names the record in errors.
pub fn estimate(
    record: &Record,
    estimator: Estimator,
    fmin_hz: f64,
    fmax_hz: f64,
    origin: &str,
) -> Result<FrfEstimate> {
    let fourier = match estimator {
        Estimator::Auto => starts_and_ends_at_rest(record),
        Estimator::Welch => false,
        Estimator::Fourier => {
            if !starts_and_ends_at_rest(record) {
                return Err(Error::Record {
                    file: origin.to_string(),
                    line: None,
                    message: format!(
                        "the whole-record estimator needs a record that starts and ends at \
                         rest: column `u` held for the first and last {} samples",
                        rest_samples(record.len())
                    ),
                });
            }
            true
        }
    };
    if fourier {
        estimate_fourier(record, fmin_hz, fmax_hz, origin)
    } else {
        let settings =
            WelchSettings::for_record(record.len(), record.sample_rate_hz(), fmin_hz, origin)?;
        estimate_welch(record, settings, fmin_hz, fmax_hz)
    }
}

/// Whole-record estimate of a record that starts and ends at rest (see the module docs).
pub(crate) fn estimate_fourier(
    record: &Record,
    fmin_hz: f64,
    fmax_hz: f64,
    origin: &str,
) -> Result<FrfEstimate> {
    let n = record.len();
    let fs = record.sample_rate_hz();
    let df = fs / n as f64;
    if fmin_hz < MIN_BINS_BELOW_FMIN * df * 2.0 {
        return Err(Error::Record {
            file: origin.to_string(),
            line: None,
            message: format!(
                "record too short for fmin = {fmin_hz} Hz: {n} samples ({:.3} s) resolve {df:.3} Hz; \
                 need at least {:.3} s",
                n as f64 / fs,
                2.0 * MIN_BINS_BELOW_FMIN / fmin_hz
            ),
        });
    }
    let u0 = record.u[0];
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(n);
    let transform = |x: &[f64], offset: f64| -> Result<Vec<C64>> {
        let mut buf: Vec<f64> = x.iter().map(|v| v - offset).collect();
        let mut out = fft.make_output_vec();
        fft.process(&mut buf, &mut out).map_err(|e| Error::Record {
            file: origin.to_string(),
            line: None,
            message: e.to_string(),
        })?;
        Ok(out)
    };
    let uf = transform(&record.u, u0)?;
    // the output's slow drift (a hysteresis state walking to its minor loop, a sensor
    // drifting) is not a response to the command: removed below the band (see DRIFT_SIGMA_CYCLES)
    let drift = output_drift(record, fmin_hz);
    let detrended: Vec<f64> = record.y.iter().zip(&drift).map(|(y, d)| y - d).collect();
    let yf = transform(&detrended, 0.0)?;
    let trust_of = drift_trust(&drift, &detrended, &uf, fs);
    let bins = uf.len();
    let lo = (fmin_hz / df).ceil() as usize;
    let hi = ((fmax_hz / df).floor() as usize).min(bins - 1);
    let w = DANIELL_HALF_WIDTH as isize;
    let (mut freq_hz, mut h, mut h_smooth, mut coherence) = (vec![], vec![], vec![], vec![]);
    let (mut rel_std, mut input_power, mut trust) = (vec![], vec![], vec![]);
    for k in lo..=hi {
        if uf[k].norm_sqr() == 0.0 {
            continue;
        }
        let (a, c, var_a) = local_fit(&uf, &yf, k, w);
        freq_hz.push(k as f64 * df);
        h.push(yf[k] / uf[k]);
        h_smooth.push(a);
        coherence.push(c);
        rel_std.push(var_a.sqrt() / a.norm().max(1e-300));
        input_power.push(uf[k].norm_sqr());
        trust.push(trust_of.as_ref().map_or(1.0, |t| t[k]));
    }
    Ok(FrfEstimate {
        freq_hz,
        h,
        h_smooth,
        coherence,
        rel_std,
        input_power,
        trust,
        estimator: Estimator::Fourier,
        segment_len: n,
        segments: 1,
        resolution_hz: df,
    })
}

/// The local linear fit of `H` over the Daniell window of half-width `w` about bin `k`
/// (`Y_j ≈ (a + b (j - k)) U_j`, least squares): `a`, the coherence, and the variance of `a`.
fn local_fit(uf: &[C64], yf: &[C64], k: usize, w: isize) -> (C64, f64, f64) {
    let bins = uf.len();
    // local linear H over the window: Y_j ≈ (a + b (j - k)) U_j, least squares
    let (mut g00, mut g01, mut g11) = (0.0, 0.0, 0.0);
    let (mut r0, mut r1) = (C64::new(0.0, 0.0), C64::new(0.0, 0.0));
    let mut syy = 0.0;
    let mut count = 0;
    for d in -w..=w {
        let j = k as isize + d;
        if j < 1 || j as usize >= bins {
            continue;
        }
        let (u, y) = (uf[j as usize], yf[j as usize]);
        let x = d as f64;
        let uu = u.norm_sqr();
        g00 += uu;
        g01 += x * uu;
        g11 += x * x * uu;
        r0 += u.conj() * y;
        r1 += u.conj() * y * x;
        syy += y.norm_sqr();
        count += 1;
    }
    let det = g00 * g11 - g01 * g01;
    let linear = count >= 3 && det > 1e-12 * g00 * g11;
    let (a, b) = if linear {
        ((r0 * g11 - r1 * g01) / det, (r1 * g00 - r0 * g01) / det)
    } else {
        (r0 / g00, C64::new(0.0, 0.0))
    };
    // residual energy Σ|Y - (a + b x) U|² = Σ|Y|² - Re(conj(a) r0 + conj(b) r1)
    let explained = (a.conj() * r0 + b.conj() * r1).re;
    let c = if syy > 0.0 {
        (explained / syy).clamp(0.0, 1.0)
    } else {
        0.0
    };
    // standard deviation of `a`: residual variance per bin times [(Φ^H Φ)^-1]_00
    let unknowns = if linear { 2 } else { 1 };
    let sigma2 = (syy - explained).max(0.0) / (count - unknowns).max(1) as f64;
    let var_a = sigma2 * if linear { g11 / det } else { 1.0 / g00 };
    (a, c, var_a)
}

/// Welch H1 and coherence of `record` on the bins in `[fmin_hz, fmax_hz]`.
pub(crate) fn estimate_welch(
    record: &Record,
    settings: WelchSettings,
    fmin_hz: f64,
    fmax_hz: f64,
) -> Result<FrfEstimate> {
    let n = record.len();
    let l = settings.segment_len;
    let segments = settings.segments;
    if segments == 0 || l < 4 || n < l {
        return Err(Error::Argument {
            setting: Setting::SegmentLength,
            value: l.to_string(),
            reason: format!("needs a record of at least that many samples (have {n})"),
        });
    }
    let (suu, syy, suy) = welch_spectra(record, settings)?;
    let bins = l / 2 + 1;
    let df = record.sample_rate_hz() / l as f64;
    let (mut freq_hz, mut h, mut coherence, mut input_power) = (vec![], vec![], vec![], vec![]);
    for k in 0..bins {
        let f = k as f64 * df;
        if f < fmin_hz || f > fmax_hz {
            continue;
        }
        freq_hz.push(f);
        input_power.push(suu[k]);
        if suu[k] > 0.0 {
            h.push(suy[k] / suu[k]);
            let c = if syy[k] > 0.0 {
                suy[k].norm_sqr() / (suu[k] * syy[k])
            } else {
                0.0
            };
            coherence.push(c.clamp(0.0, 1.0));
        } else {
            h.push(C64::new(0.0, 0.0));
            coherence.push(0.0);
        }
    }
    let n_bins = freq_hz.len();
    // Bendat & Piersol: std of |H1| / |H1| = sqrt((1 - γ²) / (2 n γ²)) for n averages
    let rel_std = coherence
        .iter()
        .map(|&c| ((1.0 - c) / (2.0 * segments as f64 * c.max(1e-12))).sqrt())
        .collect();
    Ok(FrfEstimate {
        freq_hz,
        h_smooth: h.clone(),
        h,
        coherence,
        rel_std,
        input_power,
        trust: vec![1.0; n_bins],
        estimator: Estimator::Welch,
        segment_len: l,
        segments,
        resolution_hz: df,
    })
}

/// Welch's averaged auto- and cross-spectra `(S_uu, S_yy, S_uy)` of `record`'s segments
/// (Hann window, each segment's mean and trend removed).
fn welch_spectra(
    record: &Record,
    settings: WelchSettings,
) -> Result<(Vec<f64>, Vec<f64>, Vec<C64>)> {
    let n = record.len();
    let l = settings.segment_len;
    let segments = settings.segments;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (mu, my) = (mean(&record.u), mean(&record.y));
    let window: Vec<f64> = (0..l)
        .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / l as f64).cos())
        .collect();
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(l);
    let bins = l / 2 + 1;
    let (mut suu, mut syy) = (vec![0.0; bins], vec![0.0; bins]);
    let mut suy = vec![C64::new(0.0, 0.0); bins];
    let mut buf = fft.make_input_vec();
    let (mut spec_u, mut spec_y) = (fft.make_output_vec(), fft.make_output_vec());
    for m in 0..segments {
        let start = settings.segment_start(m, n);
        for (sig, mu_sig, spec) in [(&record.u, mu, &mut spec_u), (&record.y, my, &mut spec_y)] {
            detrended_windowed(&sig[start..start + l], mu_sig, &window, &mut buf);
            fft.process(&mut buf, spec).map_err(|e| Error::Argument {
                setting: Setting::SegmentLength,
                value: l.to_string(),
                reason: e.to_string(),
            })?;
        }
        for k in 0..bins {
            let (a, b) = (spec_u[k], spec_y[k]);
            suu[k] += a.norm_sqr();
            syy[k] += b.norm_sqr();
            suy[k] += a.conj() * b;
        }
    }
    Ok((suu, syy, suy))
}

/// `out = window * (x - offset - least-squares line)`.
fn detrended_windowed(x: &[f64], offset: f64, window: &[f64], out: &mut [f64]) {
    let n = x.len() as f64;
    let mid = 0.5 * (n - 1.0);
    let (mut sx, mut sxt, mut stt) = (0.0, 0.0, 0.0);
    for (i, &v) in x.iter().enumerate() {
        let t = i as f64 - mid;
        sx += v - offset;
        sxt += (v - offset) * t;
        stt += t * t;
    }
    let (a, b) = (sx / n, sxt / stt);
    for (i, (o, &v)) in out.iter_mut().zip(x).enumerate() {
        let t = i as f64 - mid;
        *o = window[i] * (v - offset - a - b * t);
    }
}

/// The Gaussian's standard deviation in periods of the band's lowest frequency: its response
/// there is `exp(-(2π 0.685)²/2) = 1e-4`, so removing the smoothed output changes nothing in
/// band, while drift slower than a tenth of `fmin` is removed to 90 % and more.
pub(crate) const DRIFT_SIGMA_CYCLES: f64 = 0.685;

/// The output's drift below the band: `y` smoothed by a Gaussian of 0.685 periods of
/// `fmin_hz` (its response at `fmin_hz` is 1e-4).
pub fn output_drift(record: &Record, fmin_hz: f64) -> Vec<f64> {
    gaussian_smooth(
        &record.y,
        DRIFT_SIGMA_CYCLES * record.sample_rate_hz() / fmin_hz,
    )
}

/// Fraction of the output's drift that moves it significantly (of its response RMS): below,
/// every bin is trusted.
pub(crate) const DRIFT_TRUST_THRESHOLD: f64 = 0.02;
/// Fraction of the whole drift still to go at which a bin keeps half its weight.
pub(crate) const DRIFT_TRUST_HALF: f64 = 0.1;

/// Per DFT bin, how far the output had still to drift when the command swept that frequency:
/// a bin measured while the hysteresis state was still walking to the centre of its minor loop
/// (an unconditioned sweep) shows another slope than the settled plant. The time a swept
/// command passes frequency `f_k` is its group delay, `-Δ arg U / (2π Δf)` between adjacent
/// bins (unique modulo the record's length); with `r_k` the fraction of the drift still to go
/// then, the bin keeps the weight `1/(1 + (r_k/DRIFT_TRUST_HALF)²)`. `None` when the output
/// does not drift ([`DRIFT_TRUST_THRESHOLD`]).
pub(crate) fn drift_trust(
    drift: &[f64],
    response: &[f64],
    uf: &[C64],
    fs: f64,
) -> Option<Vec<f64>> {
    let n = drift.len();
    if n < 2 {
        return None;
    }
    let m = response.iter().sum::<f64>() / n as f64;
    let rms = (response.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n as f64).sqrt();
    let (start, end) = (drift[0], drift[n - 1]);
    let total = end - start;
    if total.abs().partial_cmp(&(DRIFT_TRUST_THRESHOLD * rms)) != Some(std::cmp::Ordering::Greater)
    {
        return None;
    }
    let df = fs / n as f64;
    let bins = uf.len();
    // group delay per bin, then a running median over 9 bins against the noise of weak bins
    let mut tau = vec![0.0; bins];
    for k in 0..bins.saturating_sub(1) {
        let mut dphi = (uf[k + 1] * uf[k].conj()).arg();
        if dphi > 0.0 {
            dphi -= 2.0 * std::f64::consts::PI;
        }
        tau[k] = -dphi / (2.0 * std::f64::consts::PI * df);
    }
    let smooth: Vec<f64> = (0..bins)
        .map(|k| {
            let lo = k.saturating_sub(4);
            let hi = (k + 5).min(bins);
            let mut w: Vec<f64> = tau[lo..hi].to_vec();
            w.sort_by(f64::total_cmp);
            w[w.len() / 2]
        })
        .collect();
    Some(
        smooth
            .iter()
            .map(|&t| {
                let i = ((t * fs).round() as usize).min(n - 1);
                let r = (drift[i] - end) / total;
                1.0 / (1.0 + (r / DRIFT_TRUST_HALF).powi(2))
            })
            .collect(),
    )
}

/// Slow drift of `x`: `x` smoothed by a Gaussian of standard deviation `sigma` samples
/// (FFT convolution, the record extended by its end values so that nothing wraps).
pub(crate) fn gaussian_smooth(x: &[f64], sigma: f64) -> Vec<f64> {
    let n = x.len();
    if n == 0 {
        return vec![];
    }
    let pad = (6.0 * sigma).ceil() as usize + 1;
    let len = (n + 2 * pad).next_power_of_two();
    let mut buf = vec![0.0; len];
    let (first, last) = (x[0], x[n - 1]);
    for (i, b) in buf.iter_mut().enumerate() {
        *b = if i < pad {
            first
        } else if i < pad + n {
            x[i - pad]
        } else {
            last
        };
    }
    let mut planner = RealFftPlanner::<f64>::new();
    let fwd = planner.plan_fft_forward(len);
    let inv = planner.plan_fft_inverse(len);
    let mut spec = fwd.make_output_vec();
    fwd.process(&mut buf, &mut spec).expect("lengths match");
    for (k, v) in spec.iter_mut().enumerate() {
        let w = 2.0 * std::f64::consts::PI * k as f64 / len as f64;
        *v *= (-(w * sigma).powi(2) / 2.0).exp() / len as f64;
    }
    let mut out = inv.make_output_vec();
    inv.process(&mut spec, &mut out).expect("lengths match");
    out[pad..pad + n].to_vec()
}
