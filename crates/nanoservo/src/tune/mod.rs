//! Tuning by numerical search: the controllers' free parameters on the stage (or a stage and
//! design models the user gives), starting from the paper's values, stability enforced.
//!
//! Each controller has a few knobs, searched as log-factors of their starting values within
//! stated bounds. The cost is the mean, over the chosen frequencies, of the chosen metric
//! (eq. 57 or 58) on the triangle with measured sensing; a run that diverges or saturates costs
//! infinity, and the linear controllers must also have every closed-loop pole of their
//! linearised loop inside the unit circle at every hysteresis slope.
//!
//! Robust tuning ([`RobustSpec`]) scores a candidate over `N` stages of an ensemble
//! ([`crate::analysis::run_ensemble`]) instead of the one stage: each stage's cost as above, then
//! their worst or 95th percentile. A stage on which the loop does not hold costs
//! [`FAILED_STAGE_COST_PCT`] (the whole reference range, where a run is stopped), and each such
//! stage adds `FAILED_STAGE_COST_PCT / N` on top, so that fewer failures always score better
//! and a search starting where some stages fail can still climb (the 95th percentile alone
//! would be flat once two stages fail); the tuned set reports on how many of the `N` stages it
//! holds. The stages (and their runs' noise) are drawn once and shared by
//! every candidate (common random numbers), so two candidates differ only by their
//! parameters.

use crate::analysis::{EnsembleSpec, ensemble};
use crate::control::{ControllerKind, Knob, LoopBuilder, Params, Setup};
use crate::error::{Error, Result, Setting};
use crate::optimize::Optimizer;
use crate::sim::{self, RunSpec};
use score::{ScorePlants, score_both, score_on};

mod score;
mod start;
mod variants;

pub use score::{FAILED_STAGE_COST_PCT, Scored, robust_cost, score};
pub use start::{
    HOLD_CHECK_FREQS_HZ, MAX_BACK_OFF, StartingPoint, default_params, starting_params,
};
pub use variants::{
    PROBE_ANTIRESONANCE_RATIO, PROBE_MODE_FACTORS, PROBE_NYQUIST_FRACTION, ROBUST_GAIN,
    SENSITIVITY_FACTOR, VariantFigure, hz_list, labelled_variants, model_band_warnings,
    probe_mode_frequencies_hz, robust_variants, sensitivity_warnings, variant_figures,
};
/// Which metric to minimise.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Objective {
    /// eq. (57)
    Rms,
    /// eq. (58)
    Max,
}

impl Objective {
    /// Both.
    pub const ALL: [Objective; 2] = [Objective::Rms, Objective::Max];

    /// Name as in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Objective::Rms => "rms",
            Objective::Max => "max",
        }
    }

    /// Label in prose ("MAX").
    pub fn label(self) -> &'static str {
        match self {
            Objective::Rms => "RMS",
            Objective::Max => "MAX",
        }
    }

    /// This metric of a run's `(rms, max)` (%).
    pub fn pick(self, rms: f64, max: f64) -> f64 {
        match self {
            Objective::Rms => rms,
            Objective::Max => max,
        }
    }
}

/// How a robust tuning reduces the stages' costs to one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RobustStatistic {
    /// The largest.
    Worst,
    /// The 95th percentile (linear interpolation; with 20 stages it lies between the two
    /// largest).
    P95,
}

impl RobustStatistic {
    /// Both.
    pub const ALL: [RobustStatistic; 2] = [RobustStatistic::Worst, RobustStatistic::P95];

    /// Name as in JSON.
    pub fn name(self) -> &'static str {
        match self {
            RobustStatistic::Worst => "worst",
            RobustStatistic::P95 => "p95",
        }
    }

    fn reduce(self, costs: &[f64]) -> Option<f64> {
        match self {
            RobustStatistic::Worst => costs.iter().copied().reduce(f64::max),
            RobustStatistic::P95 => ensemble::quantile(costs, 0.95),
        }
    }
}

/// Robust tuning: the cost over an ensemble of stages.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct RobustSpec {
    /// The stages (drawn once).
    pub ensemble: EnsembleSpec,
    /// How their costs reduce to one.
    pub statistic: RobustStatistic,
}

/// What to tune.
#[derive(Clone, Debug, PartialEq)]
pub struct TuneSpec {
    /// Controller.
    pub controller: ControllerKind,
    /// Metric.
    pub objective: Objective,
    /// Triangle frequencies (Hz).
    pub freqs_hz: Vec<f64>,
    /// Cost evaluations (approximate).
    pub budget: usize,
    /// Score over an ensemble of stages instead of the one stage.
    pub robust: Option<RobustSpec>,
    /// Demand that every candidate also holds on [`robust_variants`] of the simulated stage
    /// (for a stage that is a model of the hardware, such as a twin: the tuned loop must
    /// survive the model's error); the cost stays the stage's own.
    pub hold_on_variants: bool,
}

impl TuneSpec {
    /// Tune `controller` for `objective` at `freqs_hz` with `budget` evaluations, on the one
    /// stage.
    pub fn new(
        controller: ControllerKind,
        objective: Objective,
        freqs_hz: Vec<f64>,
        budget: usize,
    ) -> Self {
        Self {
            controller,
            objective,
            freqs_hz,
            budget,
            robust: None,
            hold_on_variants: false,
        }
    }
}

/// Outcome of a tuning run.
#[derive(Clone, Debug)]
pub struct Tuned {
    /// The tuned parameter set (everything else as given).
    pub params: Params,
    /// The starting (paper's) figures.
    pub start: Scored,
    /// The tuned figures.
    pub tuned: Scored,
    /// `(knob, start value, tuned value)`.
    pub knobs: Vec<(&'static str, f64, f64)>,
    /// Evaluations spent.
    pub evaluations: usize,
    /// Search method.
    pub method: &'static str,
    /// The robust tuning's settings, if robust.
    pub robust: Option<RobustSpec>,
    /// With [`TuneSpec::hold_on_variants`]: the tuned loop's figures on each of the stage's
    /// [`labelled_variants`] (how far its figures rest on the model being exact).
    pub variants: Vec<VariantFigure>,
}

/// Fewest cost evaluations a tuning may have.
pub const MIN_BUDGET: usize = 16;

/// Most cost evaluations of one tuning: 250 times the paper protocol's 240 (the README's
/// longest searches use 1200), about an hour for the costliest controller; beyond it a
/// budget is a typing error, not a week of computing (2^64 - 1 hung before).
pub const MAX_BUDGET: usize = 60_000;

/// Most stages of a robust tuning (each candidate is scored on every one: the shipped
/// results use 20).
pub const MAX_ROBUST_SAMPLES: usize = 1000;

/// Most frequencies one tuning scores on.
pub const MAX_TUNE_FREQUENCIES: usize = 32;

/// `MIN_BUDGET <= budget <= MAX_BUDGET`; `setting` is the setting that gave it.
///
/// # Errors
/// [`Error::Argument`] naming `setting`.
pub fn check_budget(setting: Setting, budget: usize) -> Result<()> {
    if !(MIN_BUDGET..=MAX_BUDGET).contains(&budget) {
        return Err(Error::Argument {
            setting,
            value: budget.to_string(),
            reason: format!("need {MIN_BUDGET} to {MAX_BUDGET} evaluations"),
        });
    }
    Ok(())
}

/// Tune `spec.controller` from `base` with `optimizer`; `base` is part of the first
/// population, so the result is never worse than the start.
///
/// # Errors
/// Bad frequencies or budget, a start that cannot be built or is not positive, or no feasible
/// candidate at all.
pub fn tune(
    spec: &TuneSpec,
    base: &Params,
    setup: Setup<'_>,
    optimizer: &dyn Optimizer,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Tuned> {
    // what no candidate can fix is an error now, not "infeasible" after the search
    let per_candidate = check_spec(spec, base, setup)?;
    LoopBuilder::for_setup(spec.controller, base, setup).build()?;
    let ks: Vec<Knob> = spec.controller.spec().knobs();
    let start_values = knob_starts(&ks, base)?;
    let apply = |x: &[f64]| -> Params {
        let mut p = base.clone();
        for ((k, v0), xi) in ks.iter().zip(&start_values).zip(x) {
            (k.set)(&mut p, v0 * xi.exp());
        }
        p
    };
    let stages = robust_stages(spec, setup, per_candidate)?;
    let robust = stages.as_ref().map(|(s, st)| (*s, st.as_slice()));
    let plants = ScorePlants::new(spec, setup.plant)?;
    let start = score_both(spec, base, setup, &plants, robust);
    let bounds: Vec<(f64, f64)> = ks
        .iter()
        .map(|k| (k.factors.0.ln(), k.factors.1.ln()))
        .collect();
    // `bound`: the cost a trial must not exceed to replace its parent; a single-stage score
    // stops its runs once it is sure to exceed it (the same search, see `score_on`)
    let cost = |x: &[f64], bound: f64| {
        let p = apply(x);
        let c = match robust {
            Some((statistic, st)) => robust_cost(spec, statistic, &p, setup, st).map(|r| r.0),
            None => score_on(spec, &p, setup, &plants, bound).cost,
        };
        c.unwrap_or(f64::INFINITY)
    };
    let best = optimizer.minimise_bounded(
        &bounds,
        &[vec![0.0; ks.len()]],
        spec.budget,
        &cost,
        progress,
    );
    let params = apply(&best.x);
    let tuned = score_both(spec, &params, setup, &plants, robust);
    if tuned.objective(robust.is_some()).is_none() {
        return Err(Error::NoSolution(format!(
            "tuning found no feasible {} parameters in {} evaluations: the start and every \
             candidate diverged, saturated or were unstable",
            spec.controller.name(),
            best.evaluations
        )));
    }
    let knobs = ks
        .iter()
        .zip(&start_values)
        .map(|(k, v0)| (k.name, *v0, (k.get)(&params)))
        .collect();
    let variants = if spec.hold_on_variants {
        variant_figures(spec, &params, setup)?
    } else {
        vec![]
    };
    Ok(Tuned {
        params,
        start,
        tuned,
        knobs,
        evaluations: best.evaluations,
        method: optimizer.name(),
        robust: spec.robust,
        variants,
    })
}

/// The frequencies and the budget checked, and the batch bounded: the samples one candidate
/// costs.
///
/// # Errors
/// No frequency, one not finite and positive, too many; a budget out of range; a batch or a
/// run too long to simulate.
fn check_spec(spec: &TuneSpec, base: &Params, setup: Setup<'_>) -> Result<f64> {
    if spec.freqs_hz.is_empty() || spec.freqs_hz.iter().any(|f| !(f.is_finite() && *f > 0.0)) {
        return Err(Error::Argument {
            setting: Setting::TuneFrequencies,
            value: format!("{:?}", spec.freqs_hz),
            reason: "need one or more finite frequencies > 0 Hz".into(),
        });
    }
    if spec.freqs_hz.len() > MAX_TUNE_FREQUENCIES {
        return Err(Error::Argument {
            setting: Setting::TuneFrequencies,
            value: format!("{} frequencies", spec.freqs_hz.len()),
            reason: format!("at most {MAX_TUNE_FREQUENCIES}"),
        });
    }
    check_budget(Setting::TuneBudget, spec.budget)?;
    let mut per_candidate = 0.0;
    for &f in &spec.freqs_hz {
        let run = RunSpec::triangle(&base.reference, f);
        sim::check_run(setup.plant.timing.sample_rate_hz, &run)?;
        per_candidate += sim::run_samples(setup.plant.timing.sample_rate_hz, &run);
    }
    sim::check_batch(
        Setting::TuneBudget,
        spec.budget.to_string(),
        &format!(
            "{} evaluations at {} frequencies",
            spec.budget,
            spec.freqs_hz.len()
        ),
        per_candidate * spec.budget as f64,
    )?;
    Ok(per_candidate)
}

/// The knobs' starting values in `base`: each must be finite and positive (they are searched
/// as log-factors).
///
/// # Errors
/// [`Error::Argument`] naming the knob.
fn knob_starts(ks: &[Knob], base: &Params) -> Result<Vec<f64>> {
    let start_values: Vec<f64> = ks.iter().map(|k| (k.get)(base)).collect();
    if let Some((k, v)) = ks
        .iter()
        .zip(&start_values)
        .find(|(_, v)| !(v.is_finite() && **v > 0.0))
    {
        return Err(Error::Argument {
            setting: Setting::TuneStart,
            value: format!("{} = {v}", k.name),
            reason: "a tuned parameter must start finite and > 0".into(),
        });
    }
    Ok(start_values)
}

/// A robust tuning's stages, drawn once for every candidate (common random numbers), with
/// its statistic; `None` for a tuning on the one stage.
///
/// # Errors
/// A stage count out of range, a batch too long, a drawn stage that fails validation.
fn robust_stages(
    spec: &TuneSpec,
    setup: Setup<'_>,
    per_candidate: f64,
) -> Result<Option<(RobustStatistic, Vec<ensemble::DrawnStage>)>> {
    let Some(r) = &spec.robust else {
        return Ok(None);
    };
    if r.ensemble.samples == 0 || r.ensemble.samples > MAX_ROBUST_SAMPLES {
        return Err(Error::Argument {
            setting: Setting::RobustSamples,
            value: r.ensemble.samples.to_string(),
            reason: format!("must be between 1 and {MAX_ROBUST_SAMPLES}"),
        });
    }
    sim::check_batch(
        Setting::RobustSamples,
        r.ensemble.samples.to_string(),
        &format!(
            "{} evaluations x {} stages at {} frequencies",
            spec.budget,
            r.ensemble.samples,
            spec.freqs_hz.len()
        ),
        per_candidate * r.ensemble.samples as f64 * spec.budget as f64,
    )?;
    Ok(Some((
        r.statistic,
        ensemble::draw_stages(setup.plant, &r.ensemble)?,
    )))
}
