//! The model's structure from the data: numbers of poles and zeros, and the record's delay.
//!
//! A rational model of high order fits a band-limited record almost as well with a wrong
//! delay as with the right one (it trades a sample of delay against well-damped poles above
//! the band, or a lead network of zeros with poles pushed to the radius bound), and it spends
//! spare poles on pole-zero pairs that cancel. So the structure is chosen by parsimony:
//!
//! 1. a generous reference structure (the orders asked for, else [`REFERENCE_ORDER`]) is fitted
//!    at every delay, which gives the best weighted error `E` the data allow (the ladder's own
//!    fits do not lower `E`: the more structures are tried, the more noise the best of them
//!    fits);
//! 2. structures of growing complexity `N + M` (`N - M` from 2 to [`MAX_RELATIVE_DEGREE`],
//!    `N <= MAX_AUTO_POLES`; only the orders left open vary) are fitted at every delay, level by
//!    level, and the first level where a *clean* fit (no near-cancelling pole-zero pair, no root
//!    beyond [`FAR_ROOT_FACTOR`] times the band's top) reaches `(1 + ORDER_TOLERANCE) E` wins,
//!    its smallest error deciding between its structures and delays.
//!
//! Low orders cannot mimic a delay, so the delay comes out of the same comparison. With both
//! orders given the ladder still runs with free orders, to find the delay; the given orders are
//! then fitted at it. All fits of the selection use at most [`SCAN_POINTS`] evenly decimated
//! bins; the chosen structure is then fitted on every bin.

use super::fit::{fit_structure, median, median_rel_error};
use super::frf::FrfEstimate;
use super::identified::{Tried, cancelling_pairs};
use super::settings::{DelaySpec, LinearSettings};
use super::vector_fit::VectorFit;
use crate::error::{Error, Result};
use crate::lti::{C64, Zpk};
use rayon::prelude::*;
use std::f64::consts::PI;

/// Most bins the selection's fits use (evenly decimated).
pub(crate) const SCAN_POINTS: usize = 1000;
/// A structure is accepted when its weighted error is within this fraction above the
/// reference structure's best (1: RMS error within 41 %). The generous reference fits part of
/// the record's noise: on the reference stage its error is 0.6-0.9 times the simplest clean
/// fit's, depending on the noise seed, while the next simpler structure is 2.5 (stage B) to 10
/// (reference) times worse, so the choice does not hinge on the value.
pub(crate) const ORDER_TOLERANCE: f64 = 1.0;
/// ... and its median relative error within this fraction above the best median of the
/// reference structure (or the estimate's own noise, if larger).
pub(crate) const MEDIAN_TOLERANCE: f64 = 0.5;
/// Most poles `--poles auto` tries.
pub(crate) const MAX_AUTO_POLES: usize = 12;
/// Largest relative degree `N - M` tried (the reference stage's chain has 8: amplifier,
/// mechanics with 10 poles and 4 zeros, sensor; its lag beyond the band is what counts).
pub(crate) const MAX_RELATIVE_DEGREE: usize = 6;
/// A root farther than this times the band's top acts in band as a constant: the data do not
/// determine it.
pub(crate) const FAR_ROOT_FACTOR: f64 = 100.0;
/// The generous structure of step 1 when the orders are open (the paper's 10th-order model).
pub(crate) const REFERENCE_ORDER: (usize, usize) = (10, 4);

/// The chosen structure.
#[derive(Clone, Debug)]
pub(crate) struct Selection {
    /// Poles.
    pub poles: usize,
    /// Zeros.
    pub zeros: usize,
    /// Delay (samples).
    pub delay_samples: u32,
    /// Its fit on the decimated bins (the start of the final polish).
    pub start: VectorFit,
    /// Everything fitted.
    pub tried: Vec<Tried>,
    /// `(1 + ORDER_TOLERANCE)` times the best weighted error.
    pub threshold: f64,
    /// A clean structure within the threshold was found (else the best fit was kept).
    pub converged: bool,
    /// The ladder's choice (poles, zeros), when it converged: with orders given, the structure
    /// the data support.
    pub parsimonious: Option<(usize, usize)>,
}

impl Selection {
    /// Per delay, the smallest weighted error of any structure fitted with it.
    pub(crate) fn delay_candidates(&self) -> Vec<(u32, f64)> {
        let mut out: Vec<(u32, f64)> = Vec::new();
        for t in &self.tried {
            let Some(e) = t.weighted_sse else { continue };
            match out.iter_mut().find(|(d, _)| *d == t.delay_samples) {
                Some(c) => c.1 = c.1.min(e),
                None => out.push((t.delay_samples, e)),
            }
        }
        out.sort_by_key(|c| c.0);
        out
    }
}

/// Roots of `zpk` farther than [`FAR_ROOT_FACTOR`] times `fmax_hz`.
pub(crate) fn far_roots(zpk: &Zpk, fmax_hz: f64) -> Vec<C64> {
    let limit = FAR_ROOT_FACTOR * 2.0 * PI * fmax_hz;
    zpk.poles()
        .iter()
        .chain(zpk.zeros())
        .copied()
        .filter(|r| r.norm() > limit)
        .collect()
}

/// Roots the data do not determine or that stand for something else: near-cancelling pairs,
/// far roots, roots below the band (its tail is all the data see), right-half-plane zeros
/// beyond the band (indistinguishable there from a delay).
pub(crate) fn unsupported_roots(zpk: &Zpk, fmin_hz: f64, fmax_hz: f64) -> usize {
    let (w_lo, w_hi) = (2.0 * PI * fmin_hz, 2.0 * PI * fmax_hz);
    let below = zpk
        .poles()
        .iter()
        .chain(zpk.zeros())
        .filter(|r| r.norm() < w_lo)
        .count();
    let nmp = zpk
        .zeros()
        .iter()
        .filter(|z| z.re > 0.0 && z.norm() > w_hi)
        .count();
    2 * cancelling_pairs(zpk).len() + far_roots(zpk, fmax_hz).len() + below + nmp
}

/// No root the data do not determine ([`unsupported_roots`]).
fn clean(vf: &VectorFit, fmin_hz: f64, fmax_hz: f64) -> bool {
    match Zpk::new(vf.zeros.clone(), vf.poles.clone(), vf.gain) {
        Ok(z) => unsupported_roots(&z, fmin_hz, fmax_hz) == 0,
        Err(_) => false,
    }
}

/// The ladder of step 2, grouped by complexity `N + M`, for the orders the settings leave
/// open (`None`: free).
fn ladder(poles: Option<usize>, zeros: Option<usize>) -> Vec<Vec<(usize, usize)>> {
    let mut levels: Vec<Vec<(usize, usize)>> = Vec::new();
    let max_n = poles.unwrap_or(MAX_AUTO_POLES.max(zeros.map_or(0, |m| m + 2)));
    for n in 1..=max_n {
        if poles.is_some_and(|p| p != n) {
            continue;
        }
        for m in 0..n {
            if zeros.is_some_and(|z| z != m) {
                continue;
            }
            let rel = n - m;
            // with an order given, every value of the other is tried
            let free = poles.is_none() && zeros.is_none();
            if free && !(2..=MAX_RELATIVE_DEGREE).contains(&rel) {
                continue;
            }
            let c = n + m;
            if levels.len() <= c {
                levels.resize(c + 1, Vec::new());
            }
            levels[c].push((n, m));
        }
    }
    levels.into_iter().filter(|l| !l.is_empty()).collect()
}

/// Fitted structures: what was tried and its fit on the decimated bins.
type Done = Vec<(Tried, Option<VectorFit>)>;

/// The fits of the selection: on every `step`-th bin of the estimate.
struct Scan<'a> {
    est: &'a FrfEstimate,
    sample_rate_hz: f64,
    s: &'a LinearSettings,
    step: usize,
}

impl Scan<'_> {
    /// Enough decimated bins to determine `n` poles.
    fn usable(&self, n: usize) -> bool {
        self.est.freq_hz.len() / self.step >= 2 * n + 2
    }

    /// Fit `(poles, zeros, delay)` on the decimated bins; errors name `origin`.
    fn fit_on_decimated(
        &self,
        (poles, zeros, delay): (usize, usize, u32),
        origin: &str,
    ) -> Result<VectorFit> {
        fit_structure(
            self.est,
            self.sample_rate_hz,
            (poles, zeros, delay),
            self.step,
            self.s.iterations,
        )
        .map_err(|e| Error::Record {
            file: origin.to_string(),
            line: None,
            message: format!("fitting {poles} poles and {zeros} zeros: {e}"),
        })
    }

    /// Fit each `(poles, zeros, delay)` of `jobs` (in parallel, results in order).
    fn run(&self, jobs: Vec<(usize, usize, u32)>) -> Done {
        let (est, sample_rate_hz, step) = (self.est, self.sample_rate_hz, self.step);
        let (fmin, fmax) = (self.s.fmin_hz, self.s.fmax_hz);
        jobs.par_iter()
            .map(|&(n, m, d)| {
                let fit =
                    fit_structure(est, sample_rate_hz, (n, m, d), step, self.s.iterations).ok();
                let tried = Tried {
                    poles: n,
                    zeros: m,
                    delay_samples: d,
                    weighted_sse: fit.as_ref().map(|f| f.weighted_sse),
                    median_rel_error: fit
                        .as_ref()
                        .map(|f| median_rel_error(est, sample_rate_hz, f, d, step)),
                    clean: fit.as_ref().is_some_and(|f| clean(f, fmin, fmax)),
                };
                (tried, fit)
            })
            .collect()
    }
}

/// The smallest weighted error of `done`.
fn best_sse(done: &[(Tried, Option<VectorFit>)]) -> f64 {
    done.iter()
        .filter_map(|(t, _)| t.weighted_sse)
        .fold(f64::INFINITY, f64::min)
}

/// Of the indices `range` of `done`, the one of least weighted error among those `keep`s (the
/// first of equals).
fn least_sse(
    done: &[(Tried, Option<VectorFit>)],
    range: std::ops::Range<usize>,
    keep: impl Fn(&Tried) -> bool,
) -> Option<usize> {
    range.filter(|&i| keep(&done[i].0)).min_by(|&a, &b| {
        let e = |i: usize| done[i].0.weighted_sse.unwrap_or(f64::INFINITY);
        e(a).total_cmp(&e(b))
    })
}

/// The generous reference structure of step 1: the orders given, else [`REFERENCE_ORDER`].
fn reference_structure(s: &LinearSettings) -> (usize, usize) {
    let n = s
        .poles
        .unwrap_or(REFERENCE_ORDER.0.max(s.zeros.map_or(0, |m| m + 2)));
    let m = s
        .zeros
        .unwrap_or(REFERENCE_ORDER.1.min(n.saturating_sub(2)));
    (n, m.min(n - 1))
}

/// Step 1: the reference structure fitted at every delay (if the bins allow), its best
/// weighted error and its best median relative error (at least the estimate's own noise).
fn reference_fits(scan: &Scan, delays: &[u32], reference: (usize, usize)) -> (Done, f64, f64) {
    let mut done: Done = Vec::new();
    if scan.usable(reference.0) {
        done.extend(
            scan.run(
                delays
                    .iter()
                    .map(|&d| (reference.0, reference.1, d))
                    .collect(),
            ),
        );
    }
    let reference_best = best_sse(&done);
    // the typical bin, not only the weighted sum: a structure may meet the sum while missing
    // most bins by several times the best's error (the sum is dominated by a few heavy bins)
    let noise = median(&scan.est.rel_std);
    let reference_median = done
        .iter()
        .filter_map(|(t, _)| t.median_rel_error)
        .fold(f64::INFINITY, f64::min)
        .max(noise);
    (done, reference_best, reference_median)
}

/// Step 2: the ladder's levels fitted at every delay into `done` until a clean fit within
/// the threshold (and within [`MEDIAN_TOLERANCE`] of `reference_median`); that fit, if any,
/// and the last threshold.
fn climb_ladder(
    scan: &Scan,
    delays: &[u32],
    orders: (Option<usize>, Option<usize>),
    reference_best: f64,
    reference_median: f64,
    done: &mut Done,
) -> (Option<usize>, f64) {
    let median_ok = |t: &Tried| {
        t.median_rel_error
            .is_some_and(|e| e <= (1.0 + MEDIAN_TOLERANCE) * reference_median)
    };
    let mut chosen: Option<usize> = None;
    let mut threshold = (1.0 + ORDER_TOLERANCE) * reference_best;
    for level in ladder(orders.0, orders.1) {
        let jobs: Vec<(usize, usize, u32)> = level
            .iter()
            .filter(|(n, _)| scan.usable(*n))
            .flat_map(|&(n, m)| delays.iter().map(move |&d| (n, m, d)))
            .collect();
        if jobs.is_empty() {
            continue;
        }
        let first = done.len();
        done.extend(scan.run(jobs));
        // (a level that fits better than the reference, stuck in a poor optimum, sets it)
        threshold = (1.0 + ORDER_TOLERANCE) * reference_best.min(best_sse(&done[first..]));
        chosen = least_sse(done, first..done.len(), |t| {
            t.clean && median_ok(t) && t.weighted_sse.is_some_and(|e| e <= threshold)
        });
        if chosen.is_some() {
            break;
        }
    }
    (chosen, threshold)
}

/// Choose poles, zeros and delay (see the module docs).
///
/// # Errors
/// No structure could be fitted at all.
pub(crate) fn select(
    est: &FrfEstimate,
    sample_rate_hz: f64,
    s: &LinearSettings,
    origin: &str,
) -> Result<Selection> {
    let delays: Vec<u32> = match s.delay {
        DelaySpec::Samples(d) => vec![d],
        DelaySpec::Auto { max } => (0..=max).collect(),
    };
    let bins = est.freq_hz.len();
    let step = bins.div_ceil(SCAN_POINTS).max(1);
    let scan = Scan {
        est,
        sample_rate_hz,
        s,
        step,
    };
    // step 1: the generous reference structure at every delay
    let reference = reference_structure(s);
    let (mut done, reference_best, reference_median) = reference_fits(&scan, &delays, reference);
    // step 2: the ladder, free in the orders the settings leave open; with both given, free
    // in both (it finds the delay)
    let both_given = s.poles.is_some() && s.zeros.is_some();
    let orders = if both_given {
        (None, None)
    } else {
        (s.poles, s.zeros)
    };
    let (chosen, threshold) = climb_ladder(
        &scan,
        &delays,
        orders,
        reference_best,
        reference_median,
        &mut done,
    );
    let converged = chosen.is_some();
    // not converged: the best fit of all
    let pick = chosen.or_else(|| least_sse(&done, 0..done.len(), |t| t.weighted_sse.is_some()));
    let Some(pick) = pick else {
        return Err(Error::Record {
            file: origin.to_string(),
            line: None,
            message: format!(
                "no model could be fitted to the frequency response ({bins} bins in {}-{} Hz)",
                s.fmin_hz, s.fmax_hz
            ),
        });
    };
    let parsimonious = chosen.map(|i| (done[i].0.poles, done[i].0.zeros));
    let (mut poles, mut zeros) = (done[pick].0.poles, done[pick].0.zeros);
    let (delay, start) = if both_given {
        // the given orders at the delay the ladder found
        (poles, zeros) = reference;
        given_orders_at(&done, reference, converged, done[pick].0.delay_samples)
    } else {
        (done[pick].0.delay_samples, done[pick].1.clone())
    };
    let start = match start {
        Some(f) => f,
        None => scan.fit_on_decimated((poles, zeros, delay), origin)?,
    };
    Ok(Selection {
        poles,
        zeros,
        delay_samples: delay,
        start,
        tried: done.into_iter().map(|(t, _)| t).collect(),
        threshold,
        converged,
        parsimonious,
    })
}

/// With both orders given: the delay (the ladder's if it converged, else the given orders'
/// best) and the given orders' fit at it, if done.
fn given_orders_at(
    done: &[(Tried, Option<VectorFit>)],
    (n, m): (usize, usize),
    converged: bool,
    delay: u32,
) -> (u32, Option<VectorFit>) {
    let delay = if converged {
        delay
    } else {
        done.iter()
            .filter(|(t, _)| (t.poles, t.zeros) == (n, m))
            .min_by(|a, b| {
                let e = |t: &Tried| t.weighted_sse.unwrap_or(f64::INFINITY);
                e(&a.0).total_cmp(&e(&b.0))
            })
            .map_or(delay, |t| t.0.delay_samples)
    };
    let start = done
        .iter()
        .find(|(t, _)| (t.poles, t.zeros, t.delay_samples) == (n, m, delay))
        .and_then(|(_, f)| f.clone());
    (delay, start)
}
