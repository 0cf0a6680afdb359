//! Identification that says when it cannot be trusted: checks of a record before fitting and
//! of the model after, each finding a sentence that starts with the check's name
//! (`clipping: ...`, `excitation: ...`). A [`Severity::Warning`] is reported beside the result
//! (human report, `warnings` in JSON, the model file); a [`Severity::Unusable`] finding makes
//! the identification an [`Error::Unusable`] that says what to record instead.
//!
//! Before fitting ([`record_findings`], [`estimate_findings`]):
//! - **clipping**: a column that sits at its extreme value in runs entered steeply (a
//!   converter's code limit cuts a fast signal; a slow signal reaches its peak one code at a
//!   time);
//! - **excitation**: the output's response in quantisation steps of the converter (estimated
//!   from the record's values) and against the noise at rest (SNR);
//! - **coherence** over the band, and bins the command does not excite;
//! - **drift**: the output's movement below the band (a hysteresis state walking to its minor
//!   loop in an unconditioned sweep, a drifting sensor) against its response;
//! - **record length** against the lowest frequency.
//!
//! After fitting ([`model_findings`]): the in-band error per band against the estimate and its
//! noise, the DC gain's sign and the extrapolation below the band, roots the data do not
//! determine (far, cancelling, as narrow as the resolution), and a requested order the data do
//! not support. The hysteresis fit ([`super::hysteresis_fit`]) adds its own: parameters on
//! their search bounds, parameters the record cannot determine.

use super::fit::{median, sampling_factor};
use super::frf::{FrfEstimate, output_drift, rest_samples, starts_and_ends_at_rest};
use super::identified::IdentifiedModel;
use super::record::Record;
use super::settings::LinearSettings;
use super::structure::{FAR_ROOT_FACTOR, MAX_AUTO_POLES, ORDER_TOLERANCE, far_roots};
use crate::error::Error;
use crate::lti::C64;
use std::f64::consts::PI;

/// How bad a finding is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum Severity {
    /// The result may be used, with care.
    Warning,
    /// The result must not be used.
    Unusable,
}

/// One finding.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub(crate) struct Finding {
    /// How bad.
    pub severity: Severity,
    /// A sentence starting with the check's name.
    pub message: String,
    /// For an unusable finding: what to record instead.
    pub advice: Option<String>,
}

impl Finding {
    pub(super) fn warning(message: String) -> Self {
        Self {
            severity: Severity::Warning,
            message,
            advice: None,
        }
    }
    pub(super) fn unusable(message: String, advice: &str) -> Self {
        Self {
            severity: Severity::Unusable,
            message,
            advice: Some(advice.to_string()),
        }
    }
}

/// The findings as warnings (every message), or the error if any is unusable.
///
/// # Errors
/// [`Error::Unusable`] naming every unusable finding and what to record instead.
pub(crate) fn verdict(findings: &[Finding], origin: &str) -> Result<Vec<String>, Error> {
    let bad: Vec<&Finding> = findings
        .iter()
        .filter(|f| f.severity == Severity::Unusable)
        .collect();
    if bad.is_empty() {
        return Ok(findings.iter().map(|f| f.message.clone()).collect());
    }
    let mut advice: Vec<String> = Vec::new();
    for f in &bad {
        if let Some(a) = &f.advice {
            if !advice.contains(a) {
                advice.push(a.clone());
            }
        }
    }
    Err(Error::Unusable {
        file: origin.to_string(),
        reasons: bad.iter().map(|f| f.message.clone()).collect(),
        advice: advice.join("; "),
    })
}

/// A column's quantisation step: the step of the grid its values lie on (a converter's code
/// width), if they lie on one.
pub(crate) fn quantum(v: &[f64]) -> Option<f64> {
    let mut s: Vec<f64> = v.to_vec();
    s.sort_by(f64::total_cmp);
    s.dedup();
    if s.len() < 16 {
        return None;
    }
    let mut gaps: Vec<f64> = s.windows(2).map(|w| w[1] - w[0]).collect();
    gaps.sort_by(f64::total_cmp);
    let q = gaps[gaps.len() / 20];
    // a converter's step is a measurable fraction of the signal's range (a 24-bit ADC over
    // ten times the signal: 1e-6); values printed to many digits lie on a finer grid
    // (NaN-safe: not greater, or not comparable)
    if q.partial_cmp(&(1e-6 * (s[s.len() - 1] - s[0]))) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let on_grid = gaps
        .iter()
        .filter(|g| {
            let r = *g / q;
            (r - r.round()).abs() < 0.05
        })
        .count();
    // values printed with few digits also lie on a grid: a converter's is much finer than the
    // signal's range
    (on_grid * 10 >= gaps.len() * 9).then_some(q)
}

/// Samples of `v` at its largest or smallest value in runs of two or more entered or left by a
/// step much larger than the column's fine steps, in two runs at least: a converter clipping
/// a fast signal (a natural peak is one sample, or reached one code at a time).
pub(crate) fn clipped_samples(v: &[f64]) -> (usize, f64) {
    let n = v.len();
    if n < 3 {
        return (0, 0.0);
    }
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let range = hi - lo;
    if range.is_nan() || range <= 0.0 {
        return (0, hi);
    }
    let fine = quantum(v).unwrap_or(1e-4 * range).max(1e-6 * range);
    let steep = 8.0 * fine;
    let mut best = (0, hi);
    for extreme in [hi, lo] {
        let mut count = 0;
        let mut runs = 0;
        let mut k = 0;
        while k < n {
            if v[k] != extreme {
                k += 1;
                continue;
            }
            let start = k;
            while k < n && v[k] == extreme {
                k += 1;
            }
            let enter = start.checked_sub(1).map_or(0.0, |i| (v[i] - extreme).abs());
            let leave = if k < n { (v[k] - extreme).abs() } else { 0.0 };
            if k - start >= 2 && enter.max(leave) > steep {
                count += k - start;
                runs += 1;
            }
        }
        // one steep peak is a peak; clipping repeats
        if runs >= 2 && count > best.0 {
            best = (count, extreme);
        }
    }
    best
}

/// Clipping of the command and output columns (any record).
pub(crate) fn clipping_findings(record: &Record) -> Vec<Finding> {
    let mut out = Vec::new();
    let n = record.len().max(1);
    for (what, col, conv) in [("output", &record.y, "ADC"), ("command", &record.u, "DAC")] {
        let (count, at) = clipped_samples(col);
        if count == 0 {
            continue;
        }
        let pct = 100.0 * count as f64 / n as f64;
        let message = format!(
            "clipping: {count} samples ({pct:.2} %) of the {what} sit at its extreme {} V in \
             runs entered steeply: the {conv} clipped, so the peaks (a resonance) are cut and the \
             model's gain and damping there are wrong",
            crate::error::sig(at)
        );
        out.push(if pct > 5.0 {
            Finding::unusable(
                message,
                &format!(
                    "a smaller excitation amplitude, so that the {what} stays inside the {conv} \
                     range (or a wider {conv} range)"
                ),
            )
        } else {
            Finding::warning(message)
        });
    }
    out
}

/// Output response in quantisation steps below which the record is unusable.
pub(crate) const MIN_RESPONSE_LSB: f64 = 3.0;
/// ... and below which it is worth a warning.
pub(crate) const LOW_RESPONSE_LSB: f64 = 30.0;
/// Response-to-noise ratio (RMS) below which the record is unusable.
pub(crate) const MIN_SNR: f64 = 3.0;
/// ... and below which it is worth a warning.
pub(crate) const LOW_SNR: f64 = 30.0;
/// Drift excursion, as a fraction of the response RMS, worth a warning.
pub(crate) const DRIFT_FRACTION: f64 = 0.05;
/// Periods of the lowest frequency a record should hold.
pub(crate) const MIN_PERIODS: f64 = 20.0;

/// Checks of a chirp record before estimating (clipping, excitation, noise, drift, length).
pub(crate) fn record_findings(record: &Record, s: &LinearSettings) -> Vec<Finding> {
    let moves = |v: &[f64]| v.iter().any(|x| *x != v[0]);
    if !moves(&record.u) || !moves(&record.y) {
        return vec![Finding::unusable(
            format!(
                "excitation: the {} column is constant: nothing to identify",
                if moves(&record.u) {
                    "output"
                } else {
                    "command"
                }
            ),
            "a chirp of the command over the band, with the sensor's output recorded",
        )];
    }
    let mut out = clipping_findings(record);
    let drift = output_drift(record, s.fmin_hz);
    let resp: Vec<f64> = record.y.iter().zip(&drift).map(|(y, d)| y - d).collect();
    // the response while the command moves
    let resp_rms = rms(&resp);
    let q = quantum(&record.y);
    if let Some(q) = q {
        out.extend(response_lsb_finding(resp_rms, q));
    }
    if starts_and_ends_at_rest(record) {
        out.extend(rest_findings(record, resp_rms, q));
    }
    let periods = record.duration_s() * s.fmin_hz;
    if periods < MIN_PERIODS {
        out.push(Finding::warning(format!(
            "record length: {:.3} s holds {periods:.1} periods of the band's lowest frequency \
             {} Hz; the lowest bins are few and uncertain (record at least {:.2} s)",
            record.duration_s(),
            s.fmin_hz,
            MIN_PERIODS / s.fmin_hz
        )));
    }
    out
}

/// RMS about the mean.
fn rms(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len().max(1) as f64;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

/// The output's response `resp_rms` in quantisation steps `q`: too few is unusable, few a
/// warning.
fn response_lsb_finding(resp_rms: f64, q: f64) -> Option<Finding> {
    let lsb = resp_rms / q;
    let msg = format!(
        "excitation: the output's response is {lsb:.1} quantisation steps RMS ({} V, step {} \
         V): SNR at most {:.0} dB",
        crate::error::sig(resp_rms),
        crate::error::sig(q),
        20.0 * (lsb * 12f64.sqrt()).log10()
    );
    if lsb < MIN_RESPONSE_LSB {
        Some(Finding::unusable(
            msg,
            "a larger excitation amplitude, so that the output's response spans at least \
             100 codes of the ADC",
        ))
    } else if lsb < LOW_RESPONSE_LSB {
        Some(Finding::warning(msg))
    } else {
        None
    }
}

/// Of a record that starts and ends at rest: the response against the noise at rest (SNR),
/// and an output that does not come back from the first rest to the last (drift).
fn rest_findings(record: &Record, resp_rms: f64, q: Option<f64>) -> Vec<Finding> {
    let mut out = Vec::new();
    let n = record.len();
    let m = rest_samples(n);
    let noise = rms(&record.y[..m]).max(q.map_or(0.0, |q| q / 12f64.sqrt()));
    if noise > 0.0 {
        let snr = resp_rms / noise;
        let msg = format!(
            "excitation: SNR {:.1} dB (response {} V RMS against {} V of noise at rest)",
            20.0 * snr.log10(),
            crate::error::sig(resp_rms),
            crate::error::sig(noise)
        );
        if snr < MIN_SNR {
            out.push(Finding::unusable(
                msg,
                "a larger excitation amplitude or a quieter sensor setting (the response \
                 should exceed the noise at rest 30 times)",
            ));
        } else if snr < LOW_SNR {
            out.push(Finding::warning(msg));
        }
    }
    // from the first rest to the last: an output that does not come back
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let moved = mean(&record.y[n - m..]) - mean(&record.y[..m]);
    if moved.abs() > DRIFT_FRACTION * resp_rms && moved.abs() > 5.0 * noise {
        out.push(Finding::warning(format!(
            "drift: the output at rest moves by {} V from the first rest to the last ({:.0} \
             % of its response RMS): a hysteresis state off the centre of its minor loop \
             (run the sweep once before recording) or a drifting sensor; the drift is \
             removed below the band, but the lowest frequencies were measured while it \
             moved",
            crate::error::sig(moved),
            100.0 * moved.abs() / resp_rms
        )));
    }
    out
}

/// Mean coherence below which the estimate is unusable.
pub(crate) const MIN_COHERENCE: f64 = 0.5;
/// ... and below which it is worth a warning.
pub(crate) const LOW_COHERENCE: f64 = 0.9;

/// Checks of the estimate (coherence over the band, bins the command does not excite).
pub(crate) fn estimate_findings(est: &FrfEstimate, s: &LinearSettings) -> Vec<Finding> {
    let mut out = Vec::new();
    let n = est.freq_hz.len().max(1);
    let mean = est.coherence.iter().sum::<f64>() / n as f64;
    let low = est.coherence.iter().filter(|c| **c < 0.5).count();
    let msg = format!(
        "coherence: {mean:.3} on average over {}-{} Hz, below 0.5 in {:.1} % of the bins",
        s.fmin_hz,
        s.fmax_hz,
        100.0 * low as f64 / n as f64
    );
    if mean < MIN_COHERENCE {
        out.push(Finding::unusable(
            msg,
            "a larger excitation amplitude (the output's response must stand well above its \
             noise across the band) or a longer record",
        ));
    } else if mean < LOW_COHERENCE || low * 10 > n {
        out.push(Finding::warning(msg));
    }
    let med = median(&est.input_power);
    let dark: Vec<f64> = est
        .freq_hz
        .iter()
        .zip(&est.input_power)
        .filter(|(_, p)| **p < 1e-4 * med)
        .map(|(f, _)| *f)
        .collect();
    if dark.len() * 20 > n {
        let (a, b) = (dark[0], dark[dark.len() - 1]);
        out.push(Finding::warning(format!(
            "excitation: the command hardly excites {:.1} % of the band (between {a:.1} and \
             {b:.1} Hz, 40 dB below its median power): the sweep does not cover the band fitted",
            100.0 * dark.len() as f64 / n as f64
        )));
    }
    out
}

/// A band's median error against the estimate worth a warning (and at least 3 times the
/// estimate's own noise).
pub(crate) const BAND_MEDIAN_ERROR: f64 = 0.02;
/// A band's largest error worth a warning (and at least 5 times the noise at that bin).
pub(crate) const BAND_MAX_ERROR: f64 = 0.10;
/// Median error over the band above which the model is unusable.
pub(crate) const UNUSABLE_ERROR: f64 = 0.2;

/// Checks of the fitted model against the estimate and the data's reach.
pub(crate) fn model_findings(
    m: &IdentifiedModel,
    est: &FrfEstimate,
    s: &LinearSettings,
) -> Vec<Finding> {
    let mut out = Vec::new();
    let rel: Vec<f64> = est
        .freq_hz
        .iter()
        .zip(&est.h_smooth)
        .map(|(&f, h)| (m.sampled_response_hz(f) - h).norm() / h.norm().max(1e-300))
        .collect();
    fit_findings(&mut out, m, est, &rel);
    dc_findings(&mut out, m, est, s);
    below_band_findings(&mut out, m, s);
    let far = root_findings(&mut out, m, est, s);
    order_findings(&mut out, m, s, &far);
    out
}

/// The in-band error: over the whole band, and per band against the estimate's noise (`rel`:
/// the relative error at each bin).
fn fit_findings(out: &mut Vec<Finding>, m: &IdentifiedModel, est: &FrfEstimate, rel: &[f64]) {
    if m.fit.median_rel_error > UNUSABLE_ERROR {
        out.push(Finding::unusable(
            format!(
                "fit: the model misses the measured response by {:.1} % at the median over the \
                 band",
                100.0 * m.fit.median_rel_error
            ),
            "a chirp over the band with more excitation, or a band where the stage responds \
             linearly",
        ));
    }
    for b in &m.fit.bands {
        let idx: Vec<usize> = (0..est.freq_hz.len())
            .filter(|&i| est.freq_hz[i] >= b.fmin_hz && est.freq_hz[i] <= b.fmax_hz)
            .collect();
        if idx.is_empty() {
            continue;
        }
        let noise = b.median_rel_std;
        if b.median_rel_error > BAND_MEDIAN_ERROR.max(3.0 * noise) {
            out.push(Finding::warning(format!(
                "fit: {:.1}-{:.1} Hz: the model misses the measured response by {:.2} % at the \
                 median ({:.2} % at most), well above the estimate's noise ({:.2} %)",
                b.fmin_hz,
                b.fmax_hz,
                100.0 * b.median_rel_error,
                100.0 * b.max_rel_error,
                100.0 * noise
            )));
            continue;
        }
        let worst = idx
            .iter()
            .copied()
            .filter(|&i| rel[i] > BAND_MAX_ERROR.max(5.0 * est.rel_std[i]))
            .max_by(|&a, &b| rel[a].total_cmp(&rel[b]));
        if let Some(i) = worst {
            out.push(Finding::warning(format!(
                "fit: {:.1}-{:.1} Hz: the model misses the measured response by {:.1} % at \
                 {:.1} Hz, well above the estimate's noise there ({:.2} %)",
                b.fmin_hz,
                b.fmax_hz,
                100.0 * rel[i],
                est.freq_hz[i],
                100.0 * est.rel_std[i]
            )));
        }
    }
}

/// The DC gain's sign against the measured response's at the band's bottom, and the static
/// gain's extrapolation below the band.
fn dc_findings(out: &mut Vec<Finding>, m: &IdentifiedModel, est: &FrfEstimate, s: &LinearSettings) {
    let fs = m.sample_rate_hz;
    // DC gain: the sign of the measured response at the band's bottom (delay and hold divided
    // out) where its phase says it is quasi-static
    let low: Vec<C64> = est
        .freq_hz
        .iter()
        .zip(&est.h_smooth)
        .take(20)
        .map(|(&f, h)| h / sampling_factor(f, fs, m.delay_samples))
        .collect();
    let g0 = m.zpk.eval(C64::new(0.0, 0.0)).re;
    if let Some(h) = low.first() {
        let phase = h.arg().abs();
        let measured_sign = if phase < PI / 4.0 {
            Some(1.0)
        } else if phase > 3.0 * PI / 4.0 {
            Some(-1.0)
        } else {
            None
        };
        if let Some(sg) = measured_sign {
            if g0 * sg < 0.0 {
                out.push(Finding::unusable(
                    format!(
                        "DC gain: the model's G(0) = {} has the opposite sign of the measured \
                         response at {} Hz ({})",
                        crate::error::sig(g0),
                        s.fmin_hz,
                        crate::error::sig(h.re)
                    ),
                    "a chirp that starts lower (a third of the first resonance or less) with \
                     enough excitation there",
                ));
            }
        }
        let at_fmin = m.zpk.freq_response_hz(est.freq_hz[0]).norm();
        if at_fmin > 0.0 && (g0.abs() / at_fmin - 1.0).abs() > 0.1 {
            out.push(Finding::warning(format!(
                "extrapolation: the model's static gain |G(0)| = {} differs by {:.0} % from its \
                 gain at the band's bottom ({} Hz): below the band it is extrapolated, not \
                 measured (start the chirp lower)",
                crate::error::sig(g0.abs()),
                100.0 * (g0.abs() / at_fmin - 1.0),
                s.fmin_hz
            )));
        }
    }
}

/// Roots below the band's bottom (beyond those of cancelling pairs).
fn below_band_findings(out: &mut Vec<Finding>, m: &IdentifiedModel, s: &LinearSettings) {
    let w_lo = 2.0 * PI * s.fmin_hz;
    let below: Vec<f64> = m
        .zpk
        .poles()
        .iter()
        .chain(m.zpk.zeros())
        .filter(|r| r.im >= 0.0 && r.norm() < w_lo)
        .map(|r| r.norm() / (2.0 * PI))
        .collect();
    let cancelled_below = m
        .fit
        .cancelling_pairs
        .iter()
        .filter(|c| c.freq_hz < s.fmin_hz)
        .count();
    if below.len() > 2 * cancelled_below {
        out.push(Finding::warning(format!(
            "extrapolation: {} root(s) below the band's bottom {} Hz (at {}): dynamics the \
             record does not cover",
            below.len(),
            s.fmin_hz,
            below
                .iter()
                .map(|f| format!("{f:.2} Hz"))
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
}

/// Roots the data do not determine: unstable poles, far roots, cancelling pairs, resonances
/// as narrow as the resolution. Returns the far roots.
fn root_findings(
    out: &mut Vec<Finding>,
    m: &IdentifiedModel,
    est: &FrfEstimate,
    s: &LinearSettings,
) -> Vec<C64> {
    if m.zpk.poles().iter().any(|p| p.re >= 0.0) {
        out.push(Finding::unusable(
            "poles: the model is unstable".into(),
            "a record of the stable stage in open loop",
        ));
    }
    let far = far_roots(&m.zpk, s.fmax_hz);
    if !far.is_empty() {
        out.push(Finding::warning(format!(
            "poles: {} root(s) beyond {} times the band's top (from {:.3e} Hz on) act in band as \
             constants: the data do not determine them",
            far.len(),
            FAR_ROOT_FACTOR,
            far.iter().map(|r| r.norm()).fold(f64::INFINITY, f64::min) / (2.0 * PI)
        )));
    }
    if !m.fit.cancelling_pairs.is_empty() {
        out.push(Finding::warning(format!(
            "poles: {} pole-zero pair(s) nearly cancel (at {}): the data support fewer poles \
             and zeros",
            m.fit.cancelling_pairs.len(),
            m.fit
                .cancelling_pairs
                .iter()
                .map(|c| format!("{:.2} Hz", c.freq_hz))
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    let floor = PI * est.resolution_hz;
    let narrow: Vec<f64> = m
        .zpk
        .poles()
        .iter()
        .filter(|p| p.im > 0.0 && -p.re <= 1.01 * floor)
        .map(|p| p.norm() / (2.0 * PI))
        .collect();
    if !narrow.is_empty() {
        out.push(Finding::warning(format!(
            "poles: resonance(s) at {} as narrow as the record's resolution ({:.3} Hz) allows: \
             the damping is not measured (record longer)",
            narrow
                .iter()
                .map(|f| format!("{f:.1} Hz"))
                .collect::<Vec<_>>()
                .join(", "),
            est.resolution_hz
        )));
    }
    far
}

/// A requested order the data do not support, and an order search that did not converge.
fn order_findings(out: &mut Vec<Finding>, m: &IdentifiedModel, s: &LinearSettings, far: &[C64]) {
    // a requested order the data do not support: the selection's parsimonious structure
    if let (Some(n), Some(z), Some((sp, sz))) = (s.poles, s.zeros, m.fit.supported_orders) {
        let dirty = !far.is_empty() || !m.fit.cancelling_pairs.is_empty();
        if sp + sz < n + z && dirty {
            out.push(Finding::warning(format!(
                "order: {n} poles and {z} zeros were asked for, but the data support {sp} poles \
                 and {sz} zeros (the simplest structure that fits as well, with no root the data \
                 do not determine): let the orders be chosen from the data"
            )));
        }
    }
    if !m.fit.order_converged {
        out.push(Finding::warning(format!(
            "order: no model of at most {} poles fits within {:.0} % of the best weighted \
             error without roots the data do not determine; the best fit is kept",
            MAX_AUTO_POLES,
            100.0 * ORDER_TOLERANCE
        )));
    }
}
