//! Fitting primitives of the linear identification: the sampled-data factors of the record
//! (delay and zero-order hold), the least-squares weights, and one structure (poles, zeros,
//! delay) fitted to an H1 estimate by vector fitting ([`super::vector_fit`]).
//!
//! The weights are `w = sqrt(Δf/f) / |H| * sqrt(γ²/(1 - γ² + 0.01))`: relative error
//! (`1/|H|`), equal weight per unit of log-frequency (`sqrt(Δf/f)` against the linear bin
//! spacing), and the inverse of the H1 estimate's relative standard deviation
//! `sqrt((1-γ²)/γ²)`, floored at 10 % of the best.

use super::frf::FrfEstimate;
use super::vector_fit::{self, VectorFitSettings};
use crate::lti::{C64, Zpk};
use std::f64::consts::PI;

/// Floor of `1 - γ²` in the weights (see the module docs).
pub(crate) const COHERENCE_FLOOR: f64 = 0.01;

/// The zero-order hold's factor `(1 - e^{-jωT})/(jωT)` at `f_hz`.
pub(crate) fn zoh_factor(f_hz: f64, sample_rate_hz: f64) -> C64 {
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
pub(crate) fn median(v: &[f64]) -> f64 {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The weights written out: at `f = 10, 100, 1000` Hz on a 0.5 Hz grid, `|H| = 2, 1, 0.25`
    /// and `γ² = 0.99, 0.5, 0.9`, `w = sqrt(Δf/f) / |H| * sqrt(γ²/(1 - γ² + 0.01))`, by hand:
    /// `sqrt(0.05)/2 sqrt(49.5) = 0.786 6`, `sqrt(0.005) sqrt(0.5/0.51) = 0.070 01`,
    /// `sqrt(0.0005)/0.25 sqrt(0.9/0.11) = 0.255 8`; so a decade carries the same weight
    /// whatever its frequency, and a zero `H` none.
    #[test]
    fn weights_are_relative_per_decade_and_by_coherence() {
        let f = [10.0, 100.0, 1000.0, 50.0];
        let g = [
            C64::new(0.0, 2.0),
            C64::new(0.6, -0.8),
            C64::new(-0.25, 0.0),
            C64::new(0.0, 0.0),
        ];
        let w = weights(&f, &g, &[0.99, 0.5, 0.9, 0.9], 0.5);
        let want = [
            0.05f64.sqrt() / 2.0 * 49.5f64.sqrt(),
            0.005f64.sqrt() * (0.5f64 / 0.51).sqrt(),
            0.0005f64.sqrt() / 0.25 * (0.9f64 / 0.11).sqrt(),
            0.0,
        ];
        for (k, (w, want)) in w.iter().zip(want).enumerate() {
            assert!((w - want).abs() <= 1e-14 * want, "{k}: {w} vs {want}");
        }
        assert!((w[0] - 0.7866).abs() < 1e-4 && (w[1] - 0.07001).abs() < 1e-5);
        assert!((w[2] - 0.2558).abs() < 1e-4);
        // equal weight per decade: for |H| = 1, γ² = 0.99 (γ²/(1 - γ² + 0.01) = 49.5) sum w^2 / 49.5
        // over the bins of [f, 10 f) is the left Riemann sum of the integral of df/f, ln 10,
        // plus its Euler-Maclaurin end term (Δf/2)(1/f - 1/(10 f)) = 0.225/f (next term 5e-5)
        for lo in [20.0, 200.0] {
            let f: Vec<f64> = (0..)
                .map(|i| lo + 0.5 * i as f64)
                .take_while(|&f| f < 10.0 * lo)
                .collect();
            let one = vec![C64::new(1.0, 0.0); f.len()];
            let w = weights(&f, &one, &vec![0.99; f.len()], 0.5);
            let decade: f64 = w.iter().map(|w| w * w).sum::<f64>() / 49.5;
            assert!(
                (decade - 10f64.ln() - 0.225 / lo).abs() < 1e-4,
                "[{lo}, {}) Hz: {decade}",
                10.0 * lo
            );
        }
    }
}
