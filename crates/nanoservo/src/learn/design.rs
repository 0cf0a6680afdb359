//! The learner designed from the closed loop's frequency response, with the monotone
//! convergence condition `|Q (1 - L P_cl)| < 1` checked at every bin of the period on every
//! model of a set: the nominal loop, and the loops the design must survive (the hysteresis
//! slope at both ends of its range, the first mode moved both ways).
//!
//! Why a set: a filter that inverts the nominal `P_cl` contracts a true loop `P` by
//! `|Q| |1 - γ P / P_nom|`; near a lightly damped mode that moves, `P / P_nom` swings in phase
//! and the condition fails there first. Three things keep it: the filter inverts the *closed*
//! loop, in which the feedback has flattened the stage's mode (what remains is the loop's own
//! resonance); at each bin it is the minimax inverse over the set ([`robust_inverse`]), so a
//! bin where the models disagree is learned less and at a compromise phase; and the
//! Q-bandwidth is the highest for which every model contracts by [`RHO_TARGET`] or better at
//! every bin, so what the set covers cannot diverge and what it does not cover has a margin.

use super::filters::{self, TRUNCATION_SLACK, q_at};
use super::process_sensitivity::ProcessSensitivity;
use crate::error::{Error, Result, Setting};
use crate::lti::C64;
use nanoservo_core::learn::{Fir, LearnForm, LearnerParams, MAX_PERIOD, MAX_Q_TAPS};

/// Contraction the automatic Q-bandwidth guarantees on every model and bin.
pub const RHO_TARGET: f64 = 0.95;

/// Highest automatic Q-bandwidth, as a fraction of the loop rate (the filter needs room for
/// its transition below Nyquist).
pub(crate) const MAX_Q_BANDWIDTH_FRACTION: f64 = 0.3;

/// One model the design is checked on.
#[derive(Clone, Debug)]
pub struct CheckedModel {
    /// What it is ("nominal", "first mode -10 %", ...).
    pub label: String,
    /// Its process sensitivity.
    pub p: ProcessSensitivity,
}

/// What the condition gives on the set, bin by bin.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Convergence {
    /// Bin frequencies (Hz).
    pub freqs_hz: Vec<f64>,
    /// `Q` at each bin.
    pub q: Vec<f64>,
    /// `|Q (1 - L P_cl)|` on the nominal model.
    pub rho_nominal: Vec<f64>,
    /// Largest `|Q (1 - L P_cl)|` over the set.
    pub rho_worst: Vec<f64>,
    /// Largest over bins, nominal model.
    pub max_nominal: f64,
    /// Largest over bins and models.
    pub max_worst: f64,
    /// Where it is largest (Hz) and on which model.
    pub worst_hz: f64,
    /// The model it is largest on.
    pub worst_model: String,
}

/// A designed learner.
#[derive(Clone, Debug)]
pub struct LearnDesign {
    /// The core's parameters (what runs, and what an export carries).
    pub params: LearnerParams,
    /// Q-bandwidth (Hz, `Q = 1/2`).
    pub q_bandwidth_hz: f64,
    /// Chosen automatically (highest meeting [`RHO_TARGET`]) rather than given.
    pub q_bandwidth_auto: bool,
    /// Learning gain `γ`.
    pub gain: f64,
    /// The learning filter `L` (V/m).
    pub l: Fir<MAX_PERIOD>,
    /// Look-ahead of `L`'s largest tap (samples): the phase lead covering the loop's delay.
    pub lead_samples: i32,
    /// The convergence condition on the set.
    pub convergence: Convergence,
    /// The set's labels, nominal first.
    pub models: Vec<String>,
}

/// The learning filter's value at one bin: the complex gain `ℓ` minimising the worst
/// contraction `max_i |1 - ℓ P_i|` over the models' `P_i` at that bin, and that worst value.
/// With one model it is `1 / P` (the model's inverse, contraction 0); with several it is the
/// weighted centre of their inverses `1 / P_i` (weights `|P_i|`), so the set's spread, not the
/// nominal model alone, sets how hard the bin is learned. The problem is convex in `ℓ` and
/// its solution lies in the inverses' bounding box: nested golden-section searches on the
/// real and imaginary parts find it.
pub(crate) fn robust_inverse(ps: &[C64]) -> (C64, f64) {
    let worst = |l: C64| ps.iter().map(|&p| (1.0 - l * p).norm()).fold(0.0, f64::max);
    if ps.len() == 1 {
        return (1.0 / ps[0], 0.0);
    }
    let inv: Vec<C64> = ps.iter().map(|p| 1.0 / p).collect();
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for w in &inv {
        x0 = x0.min(w.re);
        x1 = x1.max(w.re);
        y0 = y0.min(w.im);
        y1 = y1.max(w.im);
    }
    let golden = |lo: f64, hi: f64, f: &dyn Fn(f64) -> f64| -> f64 {
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let (mut a, mut b) = (lo, hi);
        let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
        let (mut fc, mut fd) = (f(c), f(d));
        for _ in 0..60 {
            if fc < fd {
                b = d;
                d = c;
                fd = fc;
                c = b - g * (b - a);
                fc = f(c);
            } else {
                a = c;
                c = d;
                fc = fd;
                d = a + g * (b - a);
                fd = f(d);
            }
        }
        0.5 * (a + b)
    };
    let best_x = |y: f64| golden(x0, x1, &|x| worst(C64::new(x, y)));
    let y = golden(y0, y1, &|y| worst(C64::new(best_x(y), y)));
    let l = C64::new(best_x(y), y);
    (l, worst(l))
}

/// `|Q (1 - L P)|` at bin `m`, for `L` given at that bin.
fn rho(q: f64, l: C64, p: C64) -> f64 {
    (q * (1.0 - l * p)).norm()
}

/// Check a realised `Q` and `L` on the set.
pub(crate) fn check(
    q: &Fir<MAX_Q_TAPS>,
    l: &Fir<MAX_PERIOD>,
    models: &[CheckedModel],
) -> Convergence {
    let nominal = &models[0].p;
    let n = nominal.period_samples;
    let bins = nominal.values.len();
    let mut c = Convergence {
        freqs_hz: Vec::with_capacity(bins),
        q: Vec::with_capacity(bins),
        rho_nominal: Vec::with_capacity(bins),
        rho_worst: Vec::with_capacity(bins),
        max_nominal: 0.0,
        max_worst: 0.0,
        worst_hz: 0.0,
        worst_model: models[0].label.clone(),
    };
    for m in 1..=bins {
        let qm = q_at(q, m, n);
        let lm = filters::fir_at(l, m, n);
        let mut worst = 0.0f64;
        for (i, md) in models.iter().enumerate() {
            let r = md.p.at(m).map_or(f64::INFINITY, |p| rho(qm, lm, p));
            if i == 0 {
                c.rho_nominal.push(r);
                c.max_nominal = c.max_nominal.max(r);
            }
            if r > worst {
                worst = r;
            }
            if r > c.max_worst {
                c.max_worst = r;
                c.worst_hz = nominal.bin_hz(m);
                c.worst_model = md.label.clone();
            }
        }
        c.freqs_hz.push(nominal.bin_hz(m));
        c.q.push(qm);
        c.rho_worst.push(worst);
    }
    c
}

/// The learning filter's value at each bin (`γ ℓ*`, [`robust_inverse`] over the set) and the
/// set's worst contraction with it, `max_i |1 - γ ℓ* P_i|`.
fn per_bin(models: &[CheckedModel], gain: f64) -> Vec<(C64, f64)> {
    let bins = models[0].p.values.len();
    (1..=bins)
        .map(|m| {
            let ps: Vec<C64> = models.iter().filter_map(|md| md.p.at(m)).collect();
            let (l, _) = robust_inverse(&ps);
            let l = gain * l;
            let worst = ps.iter().map(|&p| (1.0 - l * p).norm()).fold(0.0, f64::max);
            (l, worst)
        })
        .collect()
}

/// The exact (full-period) filter's worst contraction on the set: `|Q| max_i |1 - L P_i|`
/// where `Q` passes, `|Q|` elsewhere.
fn worst_full(q: &Fir<MAX_Q_TAPS>, bins: &[(C64, f64)], n: usize) -> f64 {
    bins.iter()
        .enumerate()
        .map(|(i, &(_, w))| {
            let qm = q_at(q, i + 1, n);
            if qm.abs() >= filters::Q_FLOOR {
                qm.abs() * w
            } else {
                qm.abs()
            }
        })
        .fold(0.0, f64::max)
}

/// The highest Q-filter bandwidth, every 100 Hz from the top of the band down to `2 f0`,
/// whose exact filter meets [`RHO_TARGET`] on every model (`bins`: [`per_bin`]).
fn auto_bandwidth(models: &[CheckedModel], bins: &[(C64, f64)], fs: f64, n: usize) -> Result<f64> {
    let f0 = fs / n as f64;
    let top = MAX_Q_BANDWIDTH_FRACTION * fs;
    let mut f = (top / 100.0).floor() * 100.0;
    while f >= 2.0 * f0 {
        let q = filters::q_filter(f, fs)?;
        if worst_full(&q, bins, n) <= RHO_TARGET {
            return Ok(f);
        }
        f -= 100.0;
    }
    Err(Error::NoSolution(format!(
        "no Q-filter bandwidth between {:.0} Hz and {top:.0} Hz keeps |Q (1 - L P_cl)| <= \
         {RHO_TARGET} on every model ({}); lower the learning gain",
        2.0 * f0,
        models
            .iter()
            .map(|m| m.label.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    )))
}

/// The shortest window about the peak of the full-period filter `full` (period `n`) that
/// contracts within [`TRUNCATION_SLACK`] of it (`full_worst`) and that the learner can hold
/// (repetitive control looks at most one period ahead), with its convergence; else the
/// longest it holds.
fn shortest_window(
    full: &[f64],
    full_worst: f64,
    q: &Fir<MAX_Q_TAPS>,
    models: &[CheckedModel],
    (n, start_period, form, f_max_v): (usize, u32, LearnForm, f64),
) -> Result<(Fir<MAX_PERIOD>, Convergence)> {
    let mut lengths: Vec<usize> = std::iter::successors(Some(33usize), |l| Some(2 * l - 1))
        .take_while(|&l| l < n)
        .collect();
    lengths.push(n);
    let mut chosen = None;
    for &len in &lengths {
        let l = filters::window_about_peak(full, len)?;
        if LearnerParams::new(n, start_period, form, *q, &l, f_max_v).is_err() {
            break;
        }
        let conv = check(q, &l, models);
        let good = conv.max_worst <= full_worst + TRUNCATION_SLACK;
        chosen = Some((l, conv));
        if good {
            break;
        }
    }
    chosen.ok_or_else(|| {
        Error::NoSolution(format!(
            "no learning filter of {} taps or more fits the learner for a period of {n} samples",
            lengths[0]
        ))
    })
}

/// The error for a design that does not contract (`conv.max_worst >= 1`) at the bandwidth
/// `fq`: with a given bandwidth, the hint of the one that would hold (`auto_pick`).
fn not_contracting(
    conv: &Convergence,
    fq: f64,
    given: bool,
    auto_pick: impl Fn() -> Result<f64>,
) -> Error {
    let hint = if given {
        auto_pick().map_or_else(
            |_| " and no bandwidth would: lower the learning gain".to_string(),
            |f| format!("; {f:.0} Hz would hold"),
        )
    } else {
        String::new()
    };
    Error::Argument {
        setting: if given {
            Setting::QBandwidth
        } else {
            Setting::LearnGain
        },
        value: format!("{fq} Hz"),
        reason: format!(
            "the monotone-convergence condition |Q (1 - L P_cl)| < 1 fails: {:.3} at {:.0} Hz \
             on the model '{}'{hint}",
            conv.max_worst, conv.worst_hz, conv.worst_model
        ),
    }
}

/// Design for a period of `N = models[0].p.period_samples` samples, learning starting after
/// `start_period` periods, with gain `gain` and the Q-bandwidth given or (`None`) the
/// highest that meets [`RHO_TARGET`] on every model; `f_max_v` bounds the feedforward.
///
/// # Errors
/// The condition cannot hold: at the given bandwidth some model has `|Q (1 - L P_cl)| >= 1`
/// (the message names the bin, the model and the largest bandwidth that would hold), or no
/// bandwidth meets the target.
pub fn design(
    models: &[CheckedModel],
    form: LearnForm,
    start_period: u32,
    gain: f64,
    q_bandwidth_hz: Option<f64>,
    f_max_v: f64,
) -> Result<LearnDesign> {
    let nominal = &models[0].p;
    let (n, fs) = (nominal.period_samples, nominal.sample_rate_hz);
    let bins = per_bin(models, gain);
    // candidates: the given one, or every 100 Hz from the top down to 2 f0
    let top = MAX_Q_BANDWIDTH_FRACTION * fs;
    let auto_pick = || auto_bandwidth(models, &bins, fs, n);
    let (fq, auto) = match q_bandwidth_hz {
        Some(f) if f > top => {
            return Err(Error::Argument {
                setting: Setting::QBandwidth,
                value: format!("{f} Hz"),
                reason: format!(
                    "must be <= {top:.0} Hz ({MAX_Q_BANDWIDTH_FRACTION} x the loop rate): the \
                     Q-filter's transition must end inside the band the models cover"
                ),
            });
        }
        Some(f) => (f, false),
        None => (auto_pick()?, true),
    };
    let q = filters::q_filter(fq, fs).map_err(|e| Error::Argument {
        setting: Setting::QBandwidth,
        value: format!("{fq} Hz"),
        reason: e.to_string(),
    })?;
    let l_bins: Vec<C64> = bins.iter().map(|b| b.0).collect();
    let full = filters::inverse_taps(&l_bins, n, &q);
    let full_worst = worst_full(&q, &bins, n);
    let (l, conv) = shortest_window(
        &full,
        full_worst,
        &q,
        models,
        (n, start_period, form, f_max_v),
    )?;
    if conv.max_worst >= 1.0 {
        return Err(not_contracting(
            &conv,
            fq,
            q_bandwidth_hz.is_some(),
            auto_pick,
        ));
    }
    let params =
        LearnerParams::new(n, start_period, form, q, &l, f_max_v).map_err(|e| Error::Param {
            context: "learner".into(),
            source: e,
        })?;
    let peak = l
        .taps()
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .map_or(0, |(i, _)| i as i32);
    Ok(LearnDesign {
        params,
        q_bandwidth_hz: fq,
        q_bandwidth_auto: auto,
        gain,
        lead_samples: l.first() + peak,
        l,
        convergence: conv,
        models: models.iter().map(|m| m.label.clone()).collect(),
    })
}
