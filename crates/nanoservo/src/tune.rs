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
//! ([`crate::analysis::ensemble`]) instead of the one stage: each stage's cost as above, then
//! their worst or 95th percentile. A stage on which the loop does not hold costs
//! [`FAILED_STAGE_COST_PCT`] (the whole reference range, where a run is stopped), and each such
//! stage adds `FAILED_STAGE_COST_PCT / N` on top, so that fewer failures always score better
//! and a search starting where some stages fail can still climb (the 95th percentile alone
//! would be flat once two stages fail); the tuned set reports on how many of the `N` stages it
//! holds. The stages (and their runs' noise) are drawn once and shared by
//! every candidate (common random numbers), so two candidates differ only by their
//! parameters.

use crate::analysis::{EnsembleSpec, SlopePlants, ensemble};
use crate::control::{ControllerKind, Knob, LoopBuilder, Params, Setup};
use crate::error::{Error, Result, Setting};
use crate::optimize::Optimizer;
use crate::sim::{self, RunSpec};
use crate::stage::StageConfig;
use crate::stage::twin::{BAND_OVER_FIRST_MODE, band_short_of_first_mode};
use rayon::prelude::*;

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

/// Static-gain factor of the robustness variants (`x 1.25` and `/ 1.25`: 1.9 dB).
pub const ROBUST_GAIN: f64 = 1.25;

/// Where the probe modes of [`robust_variants`] sit, as multiples of the band top
/// ([`crate::stage::Mechanics::known_to_hz`]): half-octave steps from twice the band's top,
/// those below [`PROBE_NYQUIST_FRACTION`] of Nyquist. Nearer the band a lightly damped mode
/// shows in it (its flank and phase) and is fitted: stage D's 1.8 kHz mode is identified from
/// a chirp to 1.5 kHz.
pub const PROBE_MODE_FACTORS: [f64; 4] = [2.0, 2.83, 4.0, 5.66];
/// Probe modes stop below this fraction of Nyquist (a mode closer to it aliases onto the
/// band's top and is the lag variant's business).
pub const PROBE_NYQUIST_FRACTION: f64 = 0.9;
/// The probe's anti-resonance sits this fraction below its mode: a mode of small residue
/// (`(f_z/f_p)^2 = 0.81`, a 1.8 dB step), as the modes above the first are on a nearly
/// collocated stack axis (the reference stage's), a 16 dB peak at the damping of the stage's
/// least damped mode (1.5 %).
pub const PROBE_ANTIRESONANCE_RATIO: f64 = 0.9;

/// Variants of a stage a loop tuned with [`TuneSpec::hold_on_variants`] must also hold on: its
/// static gain times and over [`ROBUST_GAIN`], and an extra first-order lag at the Nyquist
/// frequency (a model's error grows above its band: the lag is 27° at half of Nyquist, a third
/// of a sample there). For a stage whose modes are known only to a frequency (a twin:
/// [`crate::stage::Mechanics::known_to_hz`]), also one variant per probe mode above it
/// ([`PROBE_MODE_FACTORS`]): a mode the chirp did not reach, with an anti-resonance
/// [`PROBE_ANTIRESONANCE_RATIO`] below it and the damping of the stage's least damped mode.
/// This is a probe, not a proof: a mode between the probes, or of a larger residue, is only
/// seen by a chirp that covers it.
pub fn robust_variants(stage: &StageConfig) -> Vec<StageConfig> {
    labelled_variants(stage)
        .into_iter()
        .map(|(_, s)| s)
        .collect()
}

/// [`robust_variants`] with what each one is (`mode at 3000 Hz`, `gain x 1.25`, `gain /
/// 1.25`, `lag at Nyquist`), in the same order.
pub fn labelled_variants(stage: &StageConfig) -> Vec<(String, StageConfig)> {
    let mut out: Vec<(String, StageConfig)> = probe_mode_variants(stage)
        .into_iter()
        .map(|(f, s)| (format!("mode at {f:.0} Hz"), s))
        .collect();
    for (f, what) in [
        (ROBUST_GAIN, format!("gain x {ROBUST_GAIN}")),
        (1.0 / ROBUST_GAIN, format!("gain / {ROBUST_GAIN}")),
    ] {
        let mut s = stage.clone();
        s.mechanics.dc_gain *= f;
        out.push((what, s));
    }
    let mut s = stage.clone();
    let nyquist = 0.5 * stage.timing.sample_rate_hz;
    let bw = s.amplifier.bandwidth_hz;
    // two first-order lags as one with the sum of their time constants
    s.amplifier.bandwidth_hz = 1.0 / (1.0 / bw + 1.0 / nyquist);
    out.push(("lag at Nyquist".to_string(), s));
    out
}

/// The probe-mode variants of [`robust_variants`] with their probe's frequency (Hz; none for
/// a stage whose file lists every mode), at [`probe_mode_frequencies_hz`].
fn probe_mode_variants(stage: &StageConfig) -> Vec<(f64, StageConfig)> {
    let zeta = stage
        .mechanics
        .modes
        .iter()
        .map(|m| m.zeta)
        .fold(f64::INFINITY, f64::min);
    probe_mode_frequencies_hz(stage)
        .into_iter()
        .map(|f| {
            let mut s = stage.clone();
            let m = &mut s.mechanics;
            m.modes.push(crate::stage::Mode { freq_hz: f, zeta });
            m.antiresonances.push(crate::stage::Mode {
                freq_hz: PROBE_ANTIRESONANCE_RATIO * f,
                zeta,
            });
            m.known_to_hz = None;
            (f, s)
        })
        .collect()
}

/// Frequencies of the probe modes of [`robust_variants`] (Hz): [`PROBE_MODE_FACTORS`] times
/// the band top, below [`PROBE_NYQUIST_FRACTION`] of Nyquist; empty when the stage's modes
/// are all known.
pub fn probe_mode_frequencies_hz(stage: &StageConfig) -> Vec<f64> {
    let Some(top) = stage.mechanics.known_to_hz else {
        return vec![];
    };
    let limit = PROBE_NYQUIST_FRACTION * 0.5 * stage.timing.sample_rate_hz;
    PROBE_MODE_FACTORS
        .iter()
        .map(|k| k * top)
        .filter(|&f| f < limit)
        .collect()
}

/// Frequencies as `3000, 4245` (Hz, to the hertz).
pub fn hz_list(f_hz: &[f64]) -> String {
    f_hz.iter()
        .map(|f| format!("{f:.0}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// What a tuning on `stage` cannot vouch for: a stage whose modes are known only to a band
/// that stops short of [`BAND_OVER_FIRST_MODE`] times its first mode (a twin from a chirp
/// that ended near its first mode). Its figures are the model's; modes above the band, which
/// the loop's crossover region reaches, can make them worse on the hardware (on a stage with a
/// second mode at 3 times the first, a proposed controller tuned on a twin from a chirp to 1.4
/// times the first holds, but at several times the twin's MAX). `probes`: the loop was checked
/// against the probe modes ([`robust_variants`]).
pub fn model_band_warnings(stage: &StageConfig, probes: bool) -> Vec<String> {
    let (Some(top), Some(first)) = (
        stage.mechanics.known_to_hz,
        stage
            .mechanics
            .modes
            .iter()
            .map(|m| m.freq_hz)
            .reduce(f64::min),
    ) else {
        return vec![];
    };
    if !band_short_of_first_mode(top, first) {
        return vec![];
    }
    let probes_hz = if probes {
        probe_mode_frequencies_hz(stage)
    } else {
        vec![]
    };
    let checked = if probes_hz.is_empty() {
        "the loop was not checked against any mode above the band".to_string()
    } else {
        format!(
            "the loop was checked to hold with a probe mode at {} Hz",
            hz_list(&probes_hz)
        )
    };
    vec![format!(
        "band: the stage's modes are known only to {} Hz, {:.2} times its first mode ({} Hz): \
         the tuned figures are the model's, and modes above the band can make them worse on \
         the hardware ({checked}); identify from a chirp to at least {} Hz",
        crate::error::sig(top),
        top / first,
        crate::error::sig(first),
        crate::error::sig(BAND_OVER_FIRST_MODE * first)
    )]
}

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

/// The tuned loop on one variant of the stage.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct VariantFigure {
    /// What the variant is ([`labelled_variants`]).
    pub variant: String,
    /// The cost (mean metric over the tuning's frequencies, %); `None`: the loop does not hold.
    pub cost: Option<f64>,
}

/// A tuned cost that rises above this factor on a variant of the stage is flagged
/// ([`sensitivity_warnings`]): a PID's MAX moves by about the variants' 25 % of gain (measured
/// 1.24 at most on stages D and E), a loop on a knife edge by several times.
pub const SENSITIVITY_FACTOR: f64 = 1.5;

/// The tuned loop's figures on each of `setup.plant`'s [`labelled_variants`].
pub fn variant_figures(spec: &TuneSpec, params: &Params, setup: Setup<'_>) -> Vec<VariantFigure> {
    let metric = |rms: f64, max: f64| spec.objective.pick(rms, max);
    labelled_variants(setup.plant)
        .into_par_iter()
        .map(|(variant, v)| {
            let cost =
                LoopBuilder::for_setup(spec.controller, params, Setup { plant: &v, ..setup })
                    .build()
                    .ok()
                    .and_then(|lp| {
                        let mut sum = 0.0;
                        for &f in &spec.freqs_hz {
                            let o = lp.run(&RunSpec::triangle(&params.reference, f)).ok()?;
                            sum += metric(o.metrics.rms_pct, o.metrics.max_pct);
                        }
                        Some(sum / spec.freqs_hz.len().max(1) as f64)
                    });
            VariantFigure { variant, cost }
        })
        .collect()
}

/// What the variants say of a tuned figure: a variant on which the loop does not hold, or
/// whose cost exceeds [`SENSITIVITY_FACTOR`] times the tuned one (`objective` names the
/// metric), is a warning that the figure rests on the model being exact.
pub fn sensitivity_warnings(
    tuned_cost: f64,
    variants: &[VariantFigure],
    objective: Objective,
) -> Vec<String> {
    let lost: Vec<&str> = variants
        .iter()
        .filter(|v| v.cost.is_none())
        .map(|v| v.variant.as_str())
        .collect();
    let mut out = Vec::new();
    if !lost.is_empty() {
        out.push(format!(
            "sensitivity: the tuned loop does not hold on the stage with {}",
            lost.join(", ")
        ));
    }
    let high: Vec<String> = variants
        .iter()
        .filter_map(|v| {
            v.cost
                .filter(|c| *c > SENSITIVITY_FACTOR * tuned_cost)
                .map(|c| (v, c))
        })
        .map(|(v, c)| format!("{:.3} % with {}", c, v.variant))
        .collect();
    if !high.is_empty() {
        out.push(format!(
            "sensitivity: the tuned {} of {:.3} % becomes {}: the figure holds only as far as \
             the model does (a robust tuning over an ensemble of stages trades some of it for \
             margin)",
            objective.label(),
            tuned_cost,
            high.join(", ")
        ));
    }
    out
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
struct ScorePlants {
    plant: SlopePlants,
    variants: Vec<(StageConfig, SlopePlants)>,
}

impl ScorePlants {
    fn new(spec: &TuneSpec, plant: &StageConfig) -> Result<Self> {
        let variants = if spec.hold_on_variants {
            robust_variants(plant)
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
fn score_on(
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
fn score_both(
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

/// Triangle frequencies (Hz) at which a scaled sliding-mode start must hold.
pub const HOLD_CHECK_FREQS_HZ: [f64; 3] = [25.0, 50.0, 100.0];
/// Most back-off steps.
pub const MAX_BACK_OFF: usize = 12;

/// Starting parameters for a design stage.
#[derive(Clone, Debug)]
pub struct StartingPoint {
    /// The parameters.
    pub params: Params,
    /// How the design stage differs from the reference.
    pub scale: crate::control::scaling::StageScale,
    /// What was done to make each loop hold (one sentence per controller changed).
    pub notes: Vec<String>,
}

/// The parameters to design from `design` with when no parameter file is given: the paper's
/// for the reference stage, else [`starting_params`] (and how they were made).
pub fn default_params(design: &StageConfig) -> (Params, Option<StartingPoint>) {
    if *design == StageConfig::reference() {
        (Params::paper(), None)
    } else {
        let s = starting_params(&Params::paper(), design);
        (s.params.clone(), Some(s))
    }
}

/// The paper's parameters for `design` when none are given: unchanged for the reference
/// stage; for any other, scaled from its first mode and gain
/// ([`Params::scaled_for`](crate::control::Params::scaled_for)), then each loop checked on
/// `design` (and its [`robust_variants`]) and backed off by its own rule
/// ([`ControllerSpec::back_off`](crate::control::ControllerSpec::back_off)) until it holds: a
/// linear controller until its linearised loop has every closed-loop pole inside the unit
/// circle at every hysteresis slope, a sliding-mode controller until triangles at
/// [`HOLD_CHECK_FREQS_HZ`] run without diverging. A loop that still does not hold
/// is left as scaled and said so.
pub fn starting_params(base: &Params, design: &StageConfig) -> StartingPoint {
    let (mut params, scale) = base.scaled_for(design);
    let mut notes = Vec::new();
    if *design == StageConfig::reference() {
        return StartingPoint {
            params,
            scale,
            notes,
        };
    }
    for kind in ControllerKind::ALL {
        // the design stage and its robustness variants: a start that a robust tuning accepts
        let plants: Vec<StageConfig> = std::iter::once(design.clone())
            .chain(robust_variants(design))
            .collect();
        let holds = |p: &Params| -> bool {
            match kind.spec().feedback(p, design) {
                Ok(Some(k)) => plants.iter().all(|st| {
                    crate::analysis::analyse_over_hysteresis(st, &k)
                        .is_ok_and(|r| r.iter().all(|x| x.stable()))
                }),
                Ok(None) => plants.iter().all(|st| {
                    LoopBuilder::new(kind, p, st)
                        .design_stage(design)
                        .build()
                        .is_ok_and(|lp| {
                            HOLD_CHECK_FREQS_HZ
                                .iter()
                                .all(|&f| lp.run(&RunSpec::triangle(&p.reference, f)).is_ok())
                        })
                }),
                Err(_) => false,
            }
        };
        let mut steps = 0;
        let mut rule = String::new();
        while !holds(&params) && steps < MAX_BACK_OFF {
            steps += 1;
            rule = kind.spec().back_off(&mut params, steps);
        }
        let label = kind.name();
        if !holds(&params) {
            notes.push(format!(
                "{label}: no loop that holds on the design stage after {MAX_BACK_OFF} back-off \
                 steps; its figures will say so"
            ));
        } else if steps > 0 {
            notes.push(format!(
                "{label}: backed off {steps} step(s) ({rule}) until the loop holds on the design \
                 stage"
            ));
        }
    }
    StartingPoint {
        params,
        scale,
        notes,
    }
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
    // what no candidate can fix is an error now, not "infeasible" after the search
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
    LoopBuilder::for_setup(spec.controller, base, setup).build()?;
    let ks: Vec<Knob> = spec.controller.spec().knobs();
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
    let apply = |x: &[f64]| -> Params {
        let mut p = base.clone();
        for ((k, v0), xi) in ks.iter().zip(&start_values).zip(x) {
            (k.set)(&mut p, v0 * xi.exp());
        }
        p
    };
    // robust: the stages, drawn once for every candidate (common random numbers)
    let stages = match &spec.robust {
        Some(r) => {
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
            Some((
                r.statistic,
                ensemble::draw_stages(setup.plant, &r.ensemble)?,
            ))
        }
        None => None,
    };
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
        variant_figures(spec, &params, setup)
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
