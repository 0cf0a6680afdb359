//! The learner's two filters, designed from the closed loop's frequency response.
//!
//! - Q: zero-phase low-pass (Blackman-windowed sinc, symmetric taps), `Q = 1/2` at the
//!   Q-bandwidth, scaled so that `|Q| <= 1` everywhere (an ILC with `|Q| > 1` anywhere
//!   amplifies what it does not learn).
//! - L: the model's inverse over the band where it is used: given at every bin of the period
//!   where `Q` passes anything (`|Q| >= 1e-4`; [`super::design`] gives the values, `γ / P_cl`
//!   for one model, the minimax inverse for a set), zero elsewhere and at DC (the mean error
//!   is the feedback's: integral action makes `P_cl(0) = 0`). Realised exactly on the period
//!   (inverse DFT: `N` taps, circular), then shortened to the fewest taps about its peak that
//!   keep the contraction within [`TRUNCATION_SLACK`] of the full filter's. The peak sits at
//!   the loop's delay: the filter looks ahead (phase-ahead learning).

use crate::error::{Error, Result};
use crate::lti::C64;
use nanoservo_core::learn::{Fir, MAX_PERIOD, MAX_Q_TAPS};
use std::f64::consts::PI;

/// Where `Q` is taken as passing nothing.
pub(crate) const Q_FLOOR: f64 = 1e-4;

/// A shortened learning filter may contract this much less than the full one.
pub(crate) const TRUNCATION_SLACK: f64 = 0.01;

/// The zero-phase Q-filter with `Q(bandwidth) = 1/2` at `sample_rate_hz`: Blackman-windowed
/// sinc, transition about half the bandwidth wide (at most [`MAX_Q_TAPS`] taps).
///
/// # Errors
/// A bandwidth outside `(0, 0.45 fs]`.
pub fn q_filter(bandwidth_hz: f64, sample_rate_hz: f64) -> Result<Fir<MAX_Q_TAPS>> {
    let fc = bandwidth_hz / sample_rate_hz;
    if !(fc > 0.0 && fc <= 0.45) {
        return Err(Error::NoSolution(format!(
            "Q-filter bandwidth {bandwidth_hz} Hz must be in (0, {}] Hz",
            0.45 * sample_rate_hz
        )));
    }
    // Blackman: transition ~ 5.5 / (2M + 1) cycles/sample
    let width = (0.5 * fc).min(0.5 - fc).max(1e-6);
    let m = ((5.5 / width - 1.0) / 2.0)
        .ceil()
        .clamp(4.0, ((MAX_Q_TAPS - 1) / 2) as f64) as usize;
    let mut half: Vec<f64> = (0..=m)
        .map(|i| {
            let x = i as f64;
            let sinc = if i == 0 {
                2.0 * fc
            } else {
                (2.0 * PI * fc * x).sin() / (PI * x)
            };
            let w = 0.42 + 0.5 * (PI * x / m as f64).cos() + 0.08 * (2.0 * PI * x / m as f64).cos();
            sinc * w
        })
        .collect();
    let dc: f64 = half[0] + 2.0 * half[1..].iter().sum::<f64>();
    half.iter_mut().for_each(|c| *c /= dc);
    let q = Fir::zero_phase(&half).map_err(|e| Error::NoSolution(e.to_string()))?;
    // |Q| <= 1 everywhere: the peak on a grid of 4096 points (16 or more per passband ripple),
    // with a margin of 1e-5 for the peak between grid points
    let peak = (0..=4096)
        .map(|i| zero_phase_response(&q, PI * i as f64 / 4096.0).abs())
        .fold(0.0, f64::max);
    let scale = 1.0 / (peak.max(1.0) * (1.0 + 1e-5));
    half.iter_mut().for_each(|c| *c *= scale);
    Fir::zero_phase(&half).map_err(|e| Error::NoSolution(e.to_string()))
}

/// Real response of a zero-phase (symmetric) filter at `omega` (rad/sample):
/// `c_0 + 2 Σ c_i cos(i ω)`, the cosines by the Chebyshev recurrence (one cosine in all).
pub fn zero_phase_response(q: &Fir<MAX_Q_TAPS>, omega: f64) -> f64 {
    let taps = q.taps();
    let m = taps.len() / 2;
    let c = omega.cos();
    let (mut prev, mut cur) = (1.0, c);
    let mut acc = taps[m];
    for i in 1..=m {
        acc += 2.0 * taps[m + i] * cur;
        (prev, cur) = (cur, 2.0 * c * cur - prev);
    }
    acc
}

/// Real response of a zero-phase filter at bin `m` of `n`.
pub(crate) fn q_at(q: &Fir<MAX_Q_TAPS>, m: usize, n: usize) -> f64 {
    zero_phase_response(q, 2.0 * PI * m as f64 / n as f64)
}

/// Response of any FIR at bin `m` of `n`.
pub(crate) fn fir_at<const C: usize>(f: &Fir<C>, m: usize, n: usize) -> C64 {
    let (re, im) = f.response(2.0 * PI * m as f64 / n as f64);
    C64::new(re, im)
}

/// The full-period learning filter from its value at each bin, `l[m - 1]` at bin `m`
/// (zeroed where `Q` passes nothing, and at DC), as `N` circular taps `c_n`, `n = 0..N`
/// (offset 0).
pub(crate) fn inverse_taps(l: &[C64], n: usize, q: &Fir<MAX_Q_TAPS>) -> Vec<f64> {
    let mut spec = vec![C64::new(0.0, 0.0); n];
    for m in 1..n.div_ceil(2) {
        let Some(&lm) = l.get(m - 1) else { break };
        if q_at(q, m, n).abs() >= Q_FLOOR && lm.is_finite() {
            spec[m] = lm;
        }
    }
    // response convention of the core's filters: L(m) = Σ c_n e^{+j 2π m n / N}, so
    // c_n = (1/N) Σ_m L(m) e^{-j 2π m n / N}; only the bins that pass are non-zero
    let twiddle: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let w = -2.0 * PI * i as f64 / n as f64;
            (w.cos(), w.sin())
        })
        .collect();
    let live: Vec<(usize, C64)> = (1..n.div_ceil(2))
        .filter(|&m| spec[m] != C64::new(0.0, 0.0))
        .map(|m| (m, spec[m]))
        .collect();
    (0..n)
        .map(|k| {
            let mut acc = 0.0;
            for &(m, s) in &live {
                let (c, si) = twiddle[(m * k) % n];
                acc += s.re * c - s.im * si;
            }
            2.0 * acc / n as f64
        })
        .collect()
}

/// `len` taps of the circular filter `c` about its peak (`len <= c.len()`), as an FIR with
/// its offset (negative: it reaches back; its peak's offset is the look-ahead).
///
/// # Errors
/// More taps than the core holds.
pub(crate) fn window_about_peak(c: &[f64], len: usize) -> Result<Fir<MAX_PERIOD>> {
    let n = c.len();
    let peak = (0..n)
        .max_by(|&a, &b| c[a].abs().total_cmp(&c[b].abs()))
        .unwrap_or(0);
    // offsets in (-N/2, N/2]: the peak of a loop inverse is a small look-ahead
    let peak_off = if peak > n / 2 {
        peak as i64 - n as i64
    } else {
        peak as i64
    };
    let first = peak_off - (len as i64 - 1) / 2;
    let taps: Vec<f64> = (0..len as i64)
        .map(|i| c[(first + i).rem_euclid(n as i64) as usize])
        .collect();
    Fir::new(&taps, first as i32).map_err(|e| Error::NoSolution(e.to_string()))
}
