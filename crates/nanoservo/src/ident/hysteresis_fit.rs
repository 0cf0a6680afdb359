//! Bouc-Wen identification from a quasi-static record by differential evolution.
//!
//! Model, in the record's units (`u` amplifier-input V, `y` sensor V), eq. (2):
//!
//! ```text
//! y = c + d u - h,   dh = α1 du - α2 |du| h - α3 du |h|,   h = h0 at the first sample
//! ```
//!
//! The offset `c` (sensor offset, operating point) and the initial state `h0` are fitted: a
//! record starts wherever the element's history left it (the virtual stage's on the virgin
//! loading curve at the bias), and `h0` decides the first branches.
//!
//! Separable least squares: `h` is linear in `α1` for a fixed `h0/α1` (scale `h` and `α1`
//! together in the ODE), so for given `(α2, α3, η = h0/h_bound)` the state `ĥ` of the element
//! with `α1 = 1` is simulated once and `(c, d, α1)` follow by linear least squares on
//! `y ≈ c + d u - α1 ĥ`. Differential evolution searches only `(log10(α2 U), α3/α2, η)` over
//! the box `[-2, 2] x [-0.95, 1] x [-1, 1]` (`U` the record's input range), which is the bounded
//! class `α2 > 0, α2 + α3 > 0, α2 >= α3` ([`BoucWenParams::new`] checks every candidate);
//! `d > 0` and `α1 > 0` are required of the least-squares solution.
//!
//! Candidates are simulated with [`BoucWen`] (exact stepping in the input) on the record
//! decimated to at most [`MAX_POINTS`] samples, always keeping every turning point of `u`: a
//! rate-independent element driven monotonically between kept samples is then simulated
//! exactly. The reported errors use every sample.

use super::checks::Finding;
use super::record::Record;
use crate::error::{Error, Result};
use crate::model::HysteresisFile;
use crate::optimize::differential_evolution::{self, DeSettings};
use crate::stage::StageConfig;
use nanoservo_core::bouc_wen::{BoucWen, BoucWenParams};

/// Most samples a candidate is simulated on.
pub(crate) const MAX_POINTS: usize = 20_000;
/// Default population.
pub(crate) const DEFAULT_POPULATION: usize = 30;
/// Default generations (the fixed budget: `population x (generations + 1)` evaluations).
pub(crate) const DEFAULT_GENERATIONS: usize = 100;

/// Settings of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HysteresisSettings {
    /// Differential-evolution seed.
    pub seed: u64,
    /// Population.
    pub population: usize,
    /// Generations.
    pub generations: usize,
}

impl HysteresisSettings {
    /// Default budget with `seed`.
    pub fn with_seed(seed: u64) -> Self {
        Self {
            seed,
            population: DEFAULT_POPULATION,
            generations: DEFAULT_GENERATIONS,
        }
    }
}

/// Loop-fit error and how the fit was run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct HysteresisFitReport {
    /// RMS of `y - model` over every sample, in % of the output range.
    pub rms_error_pct: f64,
    /// Largest `|y - model|`, in % of the output range.
    pub max_error_pct: f64,
    /// `max y - min y` (V).
    pub output_range_v: f64,
    /// `max u - min u` (V).
    pub input_range_v: f64,
    /// Samples each candidate was simulated on.
    pub points_used: usize,
    /// Cost evaluations.
    pub evaluations: usize,
    /// Population.
    pub population: usize,
    /// Generations.
    pub generations: usize,
    /// Seed.
    pub seed: u64,
}

/// An identified element with its offset and initial state.
#[derive(Clone, Debug, PartialEq)]
pub struct HysteresisModel {
    /// Parameters in record units (`d`, `α1` in V/V; `α2`, `α3` in 1/V).
    pub params: BoucWenParams,
    /// Output offset `c` (V).
    pub offset_v: f64,
    /// Input at the first sample (V).
    pub u0_v: f64,
    /// `h` at the first sample (V).
    pub h0_v: f64,
    /// Fit quality.
    pub fit: HysteresisFitReport,
    /// What makes the element less trustworthy (the identification's checks), each a sentence
    /// starting with the check's name.
    pub warnings: Vec<String>,
}

impl HysteresisModel {
    /// Model output for the input sequence `u`, starting from the fitted initial state.
    pub fn simulate(&self, u: &[f64]) -> Vec<f64> {
        let mut bw = BoucWen::with_state(self.params, self.u0_v, self.h0_v);
        u.iter().map(|&x| self.offset_v + bw.step(x)).collect()
    }
}

/// Indices kept for the candidates' simulations: the ends, every turning point of `u`, and
/// every `q`-th sample with `q` chosen so that at most about `max_points` remain.
pub(crate) fn kept_indices(u: &[f64], max_points: usize) -> Vec<usize> {
    let n = u.len();
    if n == 0 {
        return vec![];
    }
    let turning = turning_points(u);
    let budget = max_points.saturating_sub(turning.len()).max(2);
    let q = n.div_ceil(budget).max(1);
    let mut keep: Vec<usize> = (0..n).step_by(q).chain(turning).chain([n - 1]).collect();
    keep.sort_unstable();
    keep.dedup();
    keep
}

/// Indices where `u` reverses direction (the last sample before the reversal).
pub(crate) fn turning_points(u: &[f64]) -> Vec<usize> {
    let mut turning = Vec::new();
    let mut dir = 0.0;
    for k in 1..u.len() {
        let d = u[k] - u[k - 1];
        if d != 0.0 {
            let s = d.signum();
            if dir != 0.0 && s != dir {
                turning.push(k - 1);
            }
            dir = s;
        }
    }
    turning
}

/// The stage's Bouc-Wen element in record units (see
/// [`StageConfig::element_in_record_units`]).
///
/// # Errors
/// The stage's element is not in the bounded class.
pub fn stage_element_in_record_units(stage: &StageConfig) -> Result<BoucWenParams> {
    stage
        .element_in_record_units()
        .map_err(|source| Error::Param {
            context: "stage hysteresis in record units".into(),
            source,
        })
}

/// Data for the cost: decimated, centred.
struct Loop {
    u: Vec<f64>,
    y: Vec<f64>,
    u_mean: f64,
    y_mean: f64,
    y_ss: f64,
}

/// Outcome of the inner least squares for one candidate.
#[derive(Clone, Copy, Debug)]
struct Inner {
    c: f64,
    d: f64,
    alpha1: f64,
    sse: f64,
}

impl Loop {
    /// Unit-α1 element for the outer parameters, or None outside the bounded class.
    fn unit_params(x: &[f64], u_range: f64) -> Option<(BoucWenParams, f64)> {
        let alpha2 = 10f64.powf(x[0]) / u_range;
        let alpha3 = x[1] * alpha2;
        let p = BoucWenParams::new(1.0, 1.0, alpha2, alpha3).ok()?;
        Some((p, x[2] * p.h_bound()))
    }

    /// `ĥ` of the unit-`α1` element at every kept sample.
    fn unit_states(&self, p: BoucWenParams, h0: f64) -> Vec<f64> {
        let mut bw = BoucWen::with_state(p, self.u[0] + self.u_mean, h0);
        self.u
            .iter()
            .map(|&u| {
                bw.step(u + self.u_mean);
                bw.h()
            })
            .collect()
    }

    /// Least squares of `y ≈ c + d u - α1 ĥ` for the outer parameters.
    fn inner(&self, p: BoucWenParams, h0: f64) -> Option<Inner> {
        let mut bw = BoucWen::with_state(p, self.u[0] + self.u_mean, h0);
        // normal equations in the columns [1, u, -ĥ]
        let mut m = [[0.0; 3]; 3];
        let mut r = [0.0; 3];
        for (&u, &y) in self.u.iter().zip(&self.y) {
            bw.step(u + self.u_mean);
            let col = [1.0, u, -bw.h()];
            for i in 0..3 {
                r[i] += col[i] * y;
                for j in 0..3 {
                    m[i][j] += col[i] * col[j];
                }
            }
        }
        let sol = solve3(m, r)?;
        let sse = self.y_ss - (sol[0] * r[0] + sol[1] * r[1] + sol[2] * r[2]);
        Some(Inner {
            c: sol[0],
            d: sol[1],
            alpha1: sol[2],
            sse: sse.max(0.0),
        })
    }
}

/// Solve a symmetric 3x3 system by Cramer's rule (well conditioned here: centred columns).
fn solve3(m: [[f64; 3]; 3], r: [f64; 3]) -> Option<[f64; 3]> {
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(m);
    if !(d.is_finite() && d.abs() > 0.0) {
        return None;
    }
    let mut out = [0.0; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let mut a = m;
        for i in 0..3 {
            a[i][k] = r[i];
        }
        *o = det(a) / d;
    }
    Some(out)
}

/// Identify the element from a quasi-static record. `progress(g)` is called after each
/// generation; `origin` names the record in errors.
pub fn identify_hysteresis(
    record: &Record,
    settings: HysteresisSettings,
    origin: &str,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<HysteresisModel> {
    let (u_min, u_max) = min_max(&record.u);
    let (y_min, y_max) = min_max(&record.y);
    let (u_range, y_range) = (u_max - u_min, y_max - y_min);
    let keep = kept_indices(&record.u, MAX_POINTS);
    let mut findings = record_findings(record, u_range, y_range, origin)?;
    let data = Loop::of_record(record, &keep);
    let infeasible = 10.0 * data.y_ss;
    let cost = |x: &[f64]| -> f64 {
        let Some((p, h0)) = Loop::unit_params(x, u_range) else {
            return f64::INFINITY;
        };
        match data.inner(p, h0) {
            Some(s) if s.d > 0.0 && s.alpha1 > 0.0 => s.sse,
            _ => infeasible,
        }
    };
    let bounds = [(-2.0, 2.0), (-0.95, 1.0), (-1.0, 1.0)];
    let de = differential_evolution::minimise(
        &bounds,
        cost,
        DeSettings {
            population: settings.population,
            generations: settings.generations,
            seed: settings.seed,
        },
        progress,
    );
    let (h0_unit, s, params) = data.element(&de.best, u_range, origin)?;
    let mut model = HysteresisModel {
        params,
        // y = y_mean + c + d (u - u_mean) - α1 ĥ
        offset_v: data.y_mean + s.c - s.d * data.u_mean,
        u0_v: record.u[0],
        h0_v: s.alpha1 * h0_unit,
        fit: HysteresisFitReport {
            rms_error_pct: 0.0,
            max_error_pct: 0.0,
            output_range_v: y_range,
            input_range_v: u_range,
            points_used: keep.len(),
            evaluations: de.evaluations,
            population: settings.population,
            generations: settings.generations,
            seed: settings.seed,
        },
        warnings: Vec::new(),
    };
    let sim = model.simulate(&record.u);
    let (rms, max) = loop_errors(&record.y, &sim);
    model.fit.rms_error_pct = 100.0 * rms / y_range;
    model.fit.max_error_pct = 100.0 * max / y_range;
    findings.extend(bound_findings(&de.best, &bounds));
    findings.extend(determinability_findings(&data, &de.best, u_range, s));
    if model.fit.rms_error_pct > UNUSABLE_LOOP_ERROR_PCT {
        findings.push(Finding::unusable(
            format!(
                "fit: the element misses the measured loops by {:.2} % RMS of the output range",
                model.fit.rms_error_pct
            ),
            "a slower cycle (quasi-static: far below the first resonance) inside the \
             converters' ranges, starting from rest",
        ));
    }
    model.warnings = super::checks::verdict(&findings, origin)?;
    Ok(model)
}

/// Checks of a hysteresis record before the search: enough samples and reversals (else an
/// error), clipping, the output's span in quantisation steps, the number of reversals; an
/// unusable finding is an error.
fn record_findings(
    record: &Record,
    u_range: f64,
    y_range: f64,
    origin: &str,
) -> Result<Vec<Finding>> {
    let n = record.len();
    let turning = turning_points(&record.u).len();
    if n < 16 || !(u_range > 0.0 && y_range > 0.0) || turning < 2 {
        return Err(Error::Record {
            file: origin.to_string(),
            line: None,
            message: format!(
                "a hysteresis record needs an input that reverses at least twice and an output \
                 that follows: {n} samples, {turning} reversals, input range {u_range} V, \
                 output range {y_range} V"
            ),
        });
    }
    let mut findings = super::checks::clipping_findings(record);
    if let Some(q) = super::checks::quantum(&record.y) {
        let steps = y_range / q;
        let msg = format!(
            "excitation: the output spans {steps:.0} quantisation steps ({} V of {} V each)",
            crate::error::sig(y_range),
            crate::error::sig(q)
        );
        if steps < 10.0 {
            findings.push(Finding::unusable(
                msg,
                "cycles of larger amplitude, the largest approaching the command range",
            ));
        } else if steps < 100.0 {
            findings.push(Finding::warning(msg));
        }
    }
    if turning < 4 {
        findings.push(Finding::warning(format!(
            "cycles: the input reverses {turning} times: one loop does not show how the element \
             returns; record at least two periods at each of several amplitudes"
        )));
    }
    super::checks::verdict(&findings, origin)?;
    Ok(findings)
}

impl Loop {
    /// The samples `keep` of `record`, centred.
    fn of_record(record: &Record, keep: &[usize]) -> Self {
        let u_k: Vec<f64> = keep.iter().map(|&i| record.u[i]).collect();
        let y_k: Vec<f64> = keep.iter().map(|&i| record.y[i]).collect();
        let u_mean = u_k.iter().sum::<f64>() / u_k.len() as f64;
        let y_mean = y_k.iter().sum::<f64>() / y_k.len() as f64;
        Loop {
            u: u_k.iter().map(|v| v - u_mean).collect(),
            y: y_k.iter().map(|v| v - y_mean).collect(),
            u_mean,
            y_mean,
            y_ss: y_k.iter().map(|v| (v - y_mean).powi(2)).sum(),
        }
    }

    /// The element of the search's best point `best`: the unit-`α1` element's state, the inner
    /// least squares, and the parameters.
    fn element(
        &self,
        best: &[f64],
        u_range: f64,
        origin: &str,
    ) -> Result<(f64, Inner, BoucWenParams)> {
        let fail = |why: &str| Error::Record {
            file: origin.to_string(),
            line: None,
            message: format!("Bouc-Wen identification failed: {why}"),
        };
        let (unit, h0_unit) =
            Loop::unit_params(best, u_range).ok_or_else(|| fail("no admissible candidate"))?;
        let s = self
            .inner(unit, h0_unit)
            .filter(|s| s.d > 0.0 && s.alpha1 > 0.0)
            .ok_or_else(|| {
                fail(
                    "no candidate with d > 0 and alpha1 > 0 (is the output increasing with the input?)",
                )
            })?;
        let params = BoucWenParams::new(s.d, s.alpha1, unit.alpha2(), unit.alpha3())
            .map_err(|e| fail(&e.to_string()))?;
        Ok((h0_unit, s, params))
    }
}

/// RMS loop error (% of the output range) above which the element is unusable.
pub(crate) const UNUSABLE_LOOP_ERROR_PCT: f64 = 5.0;
/// A parameter closer than this fraction of its search range to a bound sits on it.
pub(crate) const ON_BOUND: f64 = 1e-3;
/// Relative standard deviation above which a parameter counts as not determined.
pub(crate) const UNDETERMINED: f64 = 0.1;

/// The search's parameters that ended on a bound of their box.
fn bound_findings(best: &[f64], bounds: &[(f64, f64)]) -> Vec<Finding> {
    const NAMES: [&str; 3] = [
        "log10(alpha2 U)",
        "alpha3/alpha2",
        "h0/h_bound (the state at the first sample)",
    ];
    best.iter()
        .zip(bounds)
        .zip(NAMES)
        .filter_map(|((&x, &(lo, hi)), name)| {
            let w = hi - lo;
            let edge = if x - lo < ON_BOUND * w {
                lo
            } else if hi - x < ON_BOUND * w {
                hi
            } else {
                return None;
            };
            Some(Finding::warning(format!(
                "bounds: {name} = {x:.4} sits on its search bound {edge} ([{lo}, {hi}]): the \
                 best element may lie beyond the class searched, and the value is not a \
                 measurement"
            )))
        })
        .collect()
}

/// Parameters the record cannot determine: the Gauss-Newton covariance `σ² (JᵀJ)⁻¹` of
/// `(c, d, α1, log10(α2 U), α3/α2, h0/h_bound)` at the optimum (`σ²` the residual variance,
/// the search parameters' columns by central differences), as relative standard deviations.
fn determinability_findings(data: &Loop, x: &[f64], u_range: f64, s: Inner) -> Vec<Finding> {
    let k = data.u.len();
    if k < 12 {
        return vec![];
    }
    let Some((p, h0)) = Loop::unit_params(x, u_range) else {
        return vec![];
    };
    let h = data.unit_states(p, h0);
    // residual r = y - (c + d u - α1 ĥ): dr/dc = -1, dr/dd = -u, dr/dα1 = ĥ, dr/dx_j = α1 dĥ/dx_j
    let mut cols: Vec<Vec<f64>> = vec![vec![-1.0; k], data.u.iter().map(|u| -u).collect(), h];
    for j in 0..3 {
        let step = 1e-4;
        let shifted = |dx: f64| {
            let mut xs = x.to_vec();
            xs[j] += dx;
            Loop::unit_params(&xs, u_range).map(|(p, h0)| data.unit_states(p, h0))
        };
        let (Some(a), Some(b)) = (shifted(step), shifted(-step)) else {
            return vec![];
        };
        cols.push(
            a.iter()
                .zip(&b)
                .map(|(a, b)| s.alpha1 * (a - b) / (2.0 * step))
                .collect(),
        );
    }
    let m = cols.len();
    let jtj = nalgebra::DMatrix::from_fn(m, m, |a, b| {
        cols[a]
            .iter()
            .zip(&cols[b])
            .map(|(x, y)| x * y)
            .sum::<f64>()
    });
    let Some(inv) = jtj.try_inverse() else {
        return vec![Finding::warning(
            "determinability: the record does not separate the element's parameters (singular \
             information): record cycles of several amplitudes, the largest approaching the \
             command range"
                .into(),
        )];
    };
    let sigma2 = s.sse / (k - m) as f64;
    let sd = |i: usize| (sigma2 * inv[(i, i)].max(0.0)).sqrt();
    let rel = [
        ("d", sd(1) / s.d.abs()),
        ("alpha1", sd(2) / s.alpha1.abs()),
        ("alpha2", std::f64::consts::LN_10 * sd(3)),
        ("alpha3 (relative to alpha2)", sd(4)),
    ];
    let mut out: Vec<Finding> = rel
        .iter()
        .filter(|(_, r)| r.is_nan() || *r > UNDETERMINED)
        .map(|(name, r)| {
            Finding::warning(format!(
                "determinability: {name} is not determined by this record (standard deviation \
                 {:.0} % of its value): record cycles of larger amplitude (the loops should \
                 approach saturation) and more of them",
                100.0 * r
            ))
        })
        .collect();
    // the loop must bend towards saturation for alpha2 and alpha3 to show (a small cycle is
    // fitted within its noise by a valley of elements the covariance does not see)
    let reach = u_range * (p.alpha2() + p.alpha3());
    if reach < MIN_SATURATION_REACH {
        out.push(Finding::warning(format!(
            "determinability: the input's range {} V takes the element only {reach:.2} of its \
             way to saturation ((alpha2 + alpha3) U): the loops hardly bend, so alpha1, alpha2 \
             and alpha3 trade against each other; record cycles approaching the command range",
            crate::error::sig(u_range)
        )));
    }
    out
}

/// `(α2 + α3) U` below which the record's loops do not bend enough to determine the element.
pub(crate) const MIN_SATURATION_REACH: f64 = 0.3;

/// How far `fitted` is from `truth` as elements: both start virgin at 0, are ramped (201
/// points) to `u[0]` and then driven by `u`; RMS and largest difference of their outputs over
/// `u`, in % of the true output's range.
pub fn element_errors_pct(truth: BoucWenParams, fitted: BoucWenParams, u: &[f64]) -> (f64, f64) {
    let Some(&u0) = u.first() else {
        return (0.0, 0.0);
    };
    let ramp = (0..=200).map(|i| u0 * i as f64 / 200.0);
    let (mut a, mut b) = (BoucWen::new(truth, 0.0), BoucWen::new(fitted, 0.0));
    let (ya, yb): (Vec<f64>, Vec<f64>) = ramp
        .chain(u.iter().copied())
        .map(|x| (a.step(x), b.step(x)))
        .unzip();
    let (ya, yb) = (&ya[201..], &yb[201..]);
    let (lo, hi) = min_max(ya);
    let (rms, max) = loop_errors(ya, yb);
    (100.0 * rms / (hi - lo), 100.0 * max / (hi - lo))
}

/// RMS and largest absolute difference of two equally long sequences.
pub(crate) fn loop_errors(a: &[f64], b: &[f64]) -> (f64, f64) {
    let n = a.len().min(b.len()).max(1);
    let (mut ss, mut mx) = (0.0f64, 0.0f64);
    for (x, y) in a.iter().zip(b) {
        let e = x - y;
        ss += e * e;
        mx = mx.max(e.abs());
    }
    ((ss / n as f64).sqrt(), mx)
}

fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        })
}

impl HysteresisModel {
    /// As a hysteresis file; `record` names the data it came from.
    pub fn to_file(&self, record: &str) -> HysteresisFile {
        let m = self;
        HysteresisFile {
            d: m.params.d(),
            alpha1: m.params.alpha1(),
            alpha2: m.params.alpha2(),
            alpha3: m.params.alpha3(),
            offset_v: m.offset_v,
            u0_v: m.u0_v,
            h0_v: m.h0_v,
            warnings: m.warnings.clone(),
            fit: Some(crate::model::LoopFitSummary {
                rms_error_pct: m.fit.rms_error_pct,
                max_error_pct: m.fit.max_error_pct,
                record: record.to_string(),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn element_errors_are_zero_for_the_same_element_and_exact_for_a_change_of_d() {
        let p = BoucWenParams::new(0.6, 0.06, 0.04, 0.04).unwrap();
        let u: Vec<f64> = (0..2000)
            .map(|k| 5.0 + 4.0 * (k as f64 * 0.01).sin())
            .collect();
        assert_eq!(element_errors_pct(p, p, &u), (0.0, 0.0));
        // h does not depend on d, so w_q - w_p = (d_q - d_p) u exactly: the errors are
        // |Δd| rms(u) and |Δd| max(u) over the same range, and their ratio is max(u)/rms(u)
        let q = BoucWenParams::new(0.606, 0.06, 0.04, 0.04).unwrap();
        let (rms, max) = element_errors_pct(p, q, &u);
        let u_rms = (u.iter().map(|x| x * x).sum::<f64>() / u.len() as f64).sqrt();
        let u_max = u.iter().cloned().fold(0.0, f64::max);
        assert!(rms > 0.0);
        assert!((max / rms - u_max / u_rms).abs() < 1e-9, "{rms} {max}");
    }

    #[test]
    fn turning_points_are_always_kept() {
        let u: Vec<f64> = (0..10_000).map(|k| (k as f64 * 0.01).sin()).collect();
        let keep = kept_indices(&u, 100);
        assert!(keep.len() <= 110, "{}", keep.len());
        // every maximum of sin(0.01 k) is at k ≈ (π/2 + 2πm)/0.01
        for m in 0..15 {
            let k = ((std::f64::consts::FRAC_PI_2 + 2.0 * std::f64::consts::PI * m as f64) / 0.01)
                .round() as usize;
            if k + 1 < u.len() {
                assert!(keep.contains(&k), "maximum at {k} dropped");
            }
        }
        assert_eq!(keep.first(), Some(&0));
        assert_eq!(keep.last(), Some(&(u.len() - 1)));
    }

    #[test]
    fn solve3_matches_a_known_solution() {
        let m = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let x = [1.0, -2.0, 0.5];
        let r = [0, 1, 2].map(|i| (0..3).map(|j| m[i][j] * x[j]).sum::<f64>());
        let s = solve3(m, r).unwrap();
        for i in 0..3 {
            assert!((s[i] - x[i]).abs() < 1e-12);
        }
    }
}
