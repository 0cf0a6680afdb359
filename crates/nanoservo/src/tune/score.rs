//! A candidate's score: its runs on the stage (and the stage's variants), its linearised
//! loop's stability, and over an ensemble its robust cost.

use super::variants::robust_variants;
use super::{Objective, RobustStatistic, TuneSpec};
use crate::analysis::{SlopePlants, ensemble};
use crate::control::{LoopBuilder, Params, Setup};
use crate::error::Result;
use crate::sim::RunSpec;
use crate::stage::StageConfig;
use rayon::prelude::*;
/// Metrics of one parameter set.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Scored {
    /// `(freq_hz, rms_pct, max_pct)` on the stage itself.
    pub cells: Vec<(f64, f64, f64)>,
    /// The cost (mean metric on the stage), `None` if infeasible.
    pub cost: Option<f64>,
    /// Robust tuning: the cost over the ensemble's stages (their worst or 95th percentile),
    /// `None` if the controller cannot be built.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust_cost: Option<f64>,
    /// Robust tuning: the stages on which the loop holds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust_holds: Option<usize>,
}

impl Scored {
    /// What the search minimises: the robust cost when there is one.
    pub fn objective(&self, robust: bool) -> Option<f64> {
        if robust { self.robust_cost } else { self.cost }
    }
}

/// Score a parameter set: infeasible (`cost: None`) when a linear controller's linearised
/// loop has a closed-loop pole outside the unit circle at any hysteresis slope, or when the
/// controller cannot be built or any run diverges or saturates.
pub fn score(spec: &TuneSpec, params: &Params, setup: Setup<'_>) -> Scored {
    match ScorePlants::new(spec, setup.plant) {
        Ok(plants) => score_on(spec, params, setup, &plants, f64::INFINITY),
        Err(_) => Scored {
            cells: vec![],
            cost: None,
            robust_cost: None,
            robust_holds: None,
        },
    }
}

/// The plants a candidate's stability is checked on, discretised once: the simulated stage at
/// its three hysteresis slopes and, with [`TuneSpec::hold_on_variants`], its
/// [`robust_variants`].
pub(super) struct ScorePlants {
    plant: SlopePlants,
    variants: Vec<(StageConfig, SlopePlants)>,
}

impl ScorePlants {
    pub(super) fn new(spec: &TuneSpec, plant: &StageConfig) -> Result<Self> {
        let variants = if spec.hold_on_variants {
            robust_variants(plant)?
                .into_iter()
                .map(|v| SlopePlants::new(&v).map(|p| (v, p)))
                .collect::<Result<_>>()?
        } else {
            vec![]
        };
        Ok(Self {
            plant: SlopePlants::new(plant)?,
            variants,
        })
    }
}

/// [`score`] with the plants discretised once (`plants`, of `setup.plant`): the stability
/// test is the closed-loop poles at each slope, no margin sweep (the same test as
/// [`crate::analysis::LoopReport::stable`], so the same decisions).
///
/// The runs go shortest first (highest frequency: the run length is a number of periods),
/// and once the cost is sure to exceed `bound` the rest are skipped and the set is reported
/// infeasible: the metrics are `>= 0` and rounding is monotone, so the mean over the runs done
/// (the others counted as 0) never exceeds the full mean. A cost at most `bound` is exact.
pub(super) fn score_on(
    spec: &TuneSpec,
    params: &Params,
    setup: Setup<'_>,
    plants: &ScorePlants,
    bound: f64,
) -> Scored {
    let infeasible = Scored {
        cells: vec![],
        cost: None,
        robust_cost: None,
        robust_holds: None,
    };
    // linear controllers: closed-loop stability of the linearised loop at every slope (the
    // controller designed from the design stage, on the plant and its variants)
    let linear = match spec.controller.spec().feedback(params, setup.design) {
        Ok(Some(k)) => {
            if !(plants.plant.stable(&k) && plants.variants.iter().all(|(_, v)| v.stable(&k))) {
                return infeasible;
            }
            true
        }
        Ok(None) => false,
        Err(_) => return infeasible,
    };
    let Ok(lp) = LoopBuilder::for_setup(spec.controller, params, setup).build() else {
        return infeasible;
    };
    let metric = |rms: f64, max: f64| spec.objective.pick(rms, max);
    let n = spec.freqs_hz.len();
    let mut done: Vec<Option<(f64, f64)>> = vec![None; n];
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| spec.freqs_hz[b].total_cmp(&spec.freqs_hz[a]));
    for i in order {
        match lp.run(&RunSpec::triangle(&params.reference, spec.freqs_hz[i])) {
            Ok(o) => done[i] = Some((o.metrics.rms_pct, o.metrics.max_pct)),
            Err(_) => return infeasible,
        }
        let partial = done
            .iter()
            .map(|c| c.map_or(0.0, |(r, m)| metric(r, m)))
            .sum::<f64>()
            / n.max(1) as f64;
        if partial > bound {
            return infeasible;
        }
    }
    // sliding-mode controllers on the variants: the loop must hold on every one
    if !linear {
        for (v, _) in &plants.variants {
            let Ok(lp) =
                LoopBuilder::for_setup(spec.controller, params, Setup { plant: v, ..setup })
                    .build()
            else {
                return infeasible;
            };
            for &f in &spec.freqs_hz {
                if lp.run(&RunSpec::triangle(&params.reference, f)).is_err() {
                    return infeasible;
                }
            }
        }
    }
    let cells: Vec<(f64, f64, f64)> = spec
        .freqs_hz
        .iter()
        .zip(&done)
        .filter_map(|(&f, c)| c.map(|(r, m)| (f, r, m)))
        .collect();
    let cost = cells.iter().map(|c| metric(c.1, c.2)).sum::<f64>() / cells.len().max(1) as f64;
    Scored {
        cells,
        cost: Some(cost),
        robust_cost: None,
        robust_holds: None,
    }
}

/// What a stage on which the loop does not hold costs in a robust tuning (%): the whole
/// reference range, the error at which a run is stopped.
pub const FAILED_STAGE_COST_PCT: f64 = 100.0;

/// The robust cost of `params` (designed from `setup.design`) over `stages` (drawn around
/// `setup.plant`), and
/// on how many stages the loop holds: each stage's mean metric over the frequencies
/// ([`FAILED_STAGE_COST_PCT`] where it does not hold), reduced by `statistic`, plus
/// `FAILED_STAGE_COST_PCT` times the fraction of stages that fail; `None` if the controller
/// cannot be built.
pub fn robust_cost(
    spec: &TuneSpec,
    statistic: RobustStatistic,
    params: &Params,
    setup: Setup<'_>,
    stages: &[ensemble::DrawnStage],
) -> Option<(f64, usize)> {
    let design = ensemble::NominalDesign::for_setup(spec.controller, params, setup).ok()?;
    let costs: Vec<Option<f64>> = stages
        .par_iter()
        .map(|st| {
            let mut sum = 0.0;
            for &f in &spec.freqs_hz {
                let o = design.run_on(st, f).ok()?;
                sum += match spec.objective {
                    Objective::Rms => o.rms_pct?,
                    Objective::Max => o.max_pct?,
                };
            }
            Some(sum / spec.freqs_hz.len().max(1) as f64)
        })
        .collect();
    let holds = costs.iter().filter(|c| c.is_some()).count();
    let failed = (costs.len() - holds) as f64 / costs.len().max(1) as f64;
    let costs: Vec<f64> = costs
        .iter()
        .map(|c| c.unwrap_or(FAILED_STAGE_COST_PCT))
        .collect();
    Some((
        statistic.reduce(&costs)? + FAILED_STAGE_COST_PCT * failed,
        holds,
    ))
}

/// [`score_on`] (on `plants`, of `setup.plant`), and with `robust` the robust cost over its
/// stages.
pub(super) fn score_both(
    spec: &TuneSpec,
    params: &Params,
    setup: Setup<'_>,
    plants: &ScorePlants,
    robust: Option<(RobustStatistic, &[ensemble::DrawnStage])>,
) -> Scored {
    let mut s = score_on(spec, params, setup, plants, f64::INFINITY);
    if let Some((statistic, stages)) = robust {
        let r = robust_cost(spec, statistic, params, setup, stages);
        s.robust_cost = r.map(|r| r.0);
        s.robust_holds = r.map(|r| r.1);
    }
    s
}
