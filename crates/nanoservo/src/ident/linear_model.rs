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
use super::fit::{fit_structure, refine_structure};
use super::frf::{self, FrfEstimate};
use super::record::Record;
use super::structure;
use super::vector_fit;
use crate::error::{Error, Result};
use crate::lti::Zpk;

use super::fit::{median, sampling_factor};
use super::identified::{BandError, FitReport, IdentifiedModel, cancelling_pairs};
use super::settings::{LinearSettings, check_settings};

/// Sub-bands of the fit report (log-spaced across the band).
pub(crate) const REPORT_BANDS: usize = 4;

/// Estimate the frequency response of `record` in the band and fit the model, with the
/// identification's checks (clipping, excitation, coherence, drift, record length; the fit's
/// error and the roots the data do not determine) before and after (their warnings in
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

/// Fit a model to an H1 estimate (see [`identify`]): the structure (orders and delay) the
/// settings leave open is chosen by parsimony (see the module docs), then the chosen structure is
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
    let sel = structure::select(est, sample_rate_hz, s, origin)?;
    let delay = sel.delay_samples;
    let vf = final_fit(est, sample_rate_hz, s, &sel, origin)?;
    let zpk = Zpk::new(vf.zeros.clone(), vf.poles.clone(), vf.gain).map_err(|e| Error::Lti {
        context: "identified model".into(),
        source: e,
    })?;
    let rel = relative_errors(est, &zpk, sample_rate_hz, delay);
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

/// The chosen structure fitted on every bin, fresh and polished from the selection's fit:
/// the polished one unless the fresh one is as clean (no root the data do not determine) and
/// better, or the only one.
fn final_fit(
    est: &FrfEstimate,
    sample_rate_hz: f64,
    s: &LinearSettings,
    sel: &structure::Selection,
    origin: &str,
) -> Result<vector_fit::VectorFit> {
    let (poles, zeros, delay) = (sel.poles, sel.zeros, sel.delay_samples);
    let fresh = fit_structure(est, sample_rate_hz, (poles, zeros, delay), 1, s.iterations);
    let refined = refine_structure(est, sample_rate_hz, delay, &sel.start);
    // the polished selection keeps the selection's verdict (no root the data do not
    // determine); a fresh fit on every bin replaces it only if it is as clean and better
    let supported = |f: &vector_fit::VectorFit| {
        Zpk::new(f.zeros.clone(), f.poles.clone(), f.gain)
            .is_ok_and(|z| structure::unsupported_roots(&z, s.fmin_hz, s.fmax_hz) == 0)
    };
    Ok(match (fresh, refined) {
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
    })
}

/// The model's relative error against the smoothed estimate at each bin, both sides with
/// the record's delay and hold.
fn relative_errors(est: &FrfEstimate, zpk: &Zpk, sample_rate_hz: f64, delay: u32) -> Vec<f64> {
    est.freq_hz
        .iter()
        .zip(&est.h_smooth)
        .map(|(&f, hm)| {
            let model = zpk.freq_response_hz(f) * sampling_factor(f, sample_rate_hz, delay);
            (model - hm).norm() / hm.norm().max(1e-300)
        })
        .collect()
}

/// The fit report's errors in [`REPORT_BANDS`] log-spaced sub-bands of `[fmin, fmax]`.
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
