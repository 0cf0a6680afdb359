//! Ensembles of plausible stages around a nominal one, and how every controller designed for
//! the nominal stage fares on them.
//!
//! One stage says little about a controller: its gains may fit that stage's modes by luck. An
//! ensemble draws stages a real production batch (or one stage over its life) could be, and
//! every controller, designed once for the nominal stage, runs on each of them (measured
//! sensing, the paper's triangle). The figures are the fraction of stages on which the loop
//! holds and the median and 95th percentile of MAX and RMS over those stages.
//!
//! # Distributions
//! With the spread `s` (a fraction, `0 < s <= 0.4`) and independent `u ~ U(-1, 1)` per draw:
//!
//! | what | draw |
//! |---|---|
//! | each mode's frequency | `× (1 + s u)` |
//! | each anti-resonance's frequency | the factor of the mode nearest to it `× (1 + s u / 4)` (a mode and the anti-resonance beside it come from the same structure and move together) |
//! | each mode's and anti-resonance's damping | `× (1 + 3 s)^u` (log-uniform: dampings are known to tens of percent) |
//! | static gain (mechanics) | `× (1 + s u)` |
//! | hysteresis `α1`, `α2`, `α3` | each `× (1 + 2 s u)` (the loop's width and shape are less certain than its slope), `α3` then at most `α2` (a bounded element) |
//! | delay: amplifier and sensor bandwidths | each `× (1 + s u)` (their lags are the loop's analogue delay) |
//! | delay: computational | one more sample with probability `extra_delay_probability` (default 0: the loop's own timing is known) |
//! | sensor noise | `× (1 + 5 s)^u` |
//!
//! Each stage's draws come from a generator seeded by the ensemble's seed and the stage's
//! index, in a fixed order, and its run's sensor noise by the same pair: a stage is the same
//! whatever the number of stages or threads, and two ensembles with the same seed share their
//! first stages (common random numbers, which robust tuning relies on).
//!
//! A loop *holds* on a stage when the run completes (no divergence, fault or saturation, see
//! [`crate::sim::simulate`]) and, for a linear controller, every closed-loop pole of its
//! linearised loop on that stage lies inside the unit circle at every hysteresis slope.
//! Percentiles are over the stages that hold (linear interpolation between order statistics,
//! numpy's default); with fewer than 95 % holding they describe the survivors only, and the
//! summary says so.

use super::loop_margins::stable_over_hysteresis;
use crate::control::{ClosedLoop, ControllerKind, DesignSource, LoopBuilder, Params, Setup};
use crate::error::{Error, Result, Setting};
use crate::lti::StateSpace;
use crate::sim::{RunSpec, StagePlant};
use crate::stage::StageConfig;
use crate::util::rng::Rng;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Largest spread (%): beyond it the draws can leave the physical ranges (negative hysteresis
/// coefficients, crossing modes).
pub(crate) const MAX_SPREAD_PCT: f64 = 40.0;

/// Largest ensemble.
pub(crate) const MAX_SAMPLES: usize = 100_000;

/// How an ensemble is drawn.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct EnsembleSpec {
    /// Stages drawn.
    pub samples: usize,
    /// Spread `s` (%) of the distributions.
    pub spread_pct: f64,
    /// Seed of the draws and of the runs' noise.
    pub seed: u64,
    /// Probability that a stage has one more sample of computational delay.
    pub extra_delay_probability: f64,
}

impl EnsembleSpec {
    /// `samples` stages at `spread_pct`, seeded, the computational delay kept.
    pub fn new(samples: usize, spread_pct: f64, seed: u64) -> Self {
        Self {
            samples,
            spread_pct,
            seed,
            extra_delay_probability: 0.0,
        }
    }

    /// Check the settings.
    ///
    /// # Errors
    /// [`Error::Argument`] naming the setting out of range.
    pub fn check(&self) -> Result<()> {
        if !(1..=MAX_SAMPLES).contains(&self.samples) {
            return Err(Error::Argument {
                setting: Setting::EnsembleSamples,
                value: self.samples.to_string(),
                reason: format!("must be between 1 and {MAX_SAMPLES}"),
            });
        }
        if !(self.spread_pct.is_finite()
            && self.spread_pct > 0.0
            && self.spread_pct <= MAX_SPREAD_PCT)
        {
            return Err(Error::Argument {
                setting: Setting::EnsembleSpread,
                value: crate::error::show(self.spread_pct),
                reason: format!("must satisfy 0 < PCT <= {MAX_SPREAD_PCT}"),
            });
        }
        let p = self.extra_delay_probability;
        if !(p.is_finite() && (0.0..=1.0).contains(&p)) {
            return Err(Error::Argument {
                setting: Setting::EnsembleExtraDelay,
                value: crate::error::show(p),
                reason: "must be a probability in [0, 1]".into(),
            });
        }
        Ok(())
    }

    /// The distributions, one line each (for outputs).
    pub fn distributions(&self) -> Vec<String> {
        let s = self.spread_pct / 100.0;
        vec![
            format!("mode frequencies x (1 + {s} u), u ~ U(-1, 1) each"),
            format!(
                "anti-resonance frequencies: the nearest mode's factor x (1 + {} u)",
                s / 4.0
            ),
            format!("mode and anti-resonance dampings x {}^u", 1.0 + 3.0 * s),
            format!("mechanics static gain x (1 + {s} u)"),
            format!(
                "hysteresis alpha1, alpha2, alpha3 x (1 + {} u) each, alpha3 <= alpha2",
                2.0 * s
            ),
            format!("amplifier and sensor bandwidths x (1 + {s} u) each"),
            format!(
                "one more sample of computational delay with probability {}",
                self.extra_delay_probability
            ),
            format!("sensor noise x {}^u", 1.0 + 5.0 * s),
        ]
    }
}

/// Seed of stage `index` of an ensemble seeded `seed` (SplitMix-style mixing, so that nearby
/// seeds and indices give unrelated streams).
fn stage_seed(seed: u64, index: usize) -> u64 {
    let mut z = seed ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One drawn stage and the seed of its runs' noise.
#[derive(Clone, Debug, PartialEq)]
pub struct DrawnStage {
    /// Index in the ensemble.
    pub index: usize,
    /// The stage.
    pub stage: StageConfig,
    /// Seed of the sensor noise of its runs.
    pub noise_seed: u64,
}

/// Stage `index` of the ensemble `spec` around `nominal`.
///
/// # Errors
/// The drawn stage fails its own validation (a nominal stage at the edge of a physical range).
pub fn draw_stage(nominal: &StageConfig, spec: &EnsembleSpec, index: usize) -> Result<DrawnStage> {
    let s = spec.spread_pct / 100.0;
    let mut rng = Rng::new(stage_seed(spec.seed, index));
    let mut u = move || 2.0 * rng.uniform() - 1.0;
    let mut st = nominal.sections();
    let m = &mut st.mechanics;
    let mut factors = Vec::with_capacity(m.modes.len());
    for md in &mut m.modes {
        let f = 1.0 + s * u();
        factors.push(f);
        md.freq_hz *= f;
        md.zeta = (md.zeta * (1.0 + 3.0 * s).powf(u())).min(0.99);
    }
    let nominal_modes = &nominal.mechanics.modes;
    for z in &mut m.antiresonances {
        let nearest = (0..nominal_modes.len())
            .min_by(|&i, &j| {
                let d = |k: usize| (nominal_modes[k].freq_hz / z.freq_hz).ln().abs();
                d(i).total_cmp(&d(j))
            })
            .unwrap_or(0);
        z.freq_hz *= factors[nearest] * (1.0 + 0.25 * s * u());
        z.zeta = (z.zeta * (1.0 + 3.0 * s).powf(u())).min(0.99);
    }
    m.dc_gain *= 1.0 + s * u();
    let h = &mut st.hysteresis;
    h.alpha1_um_per_v *= 1.0 + 2.0 * s * u();
    h.alpha2_per_v *= 1.0 + 2.0 * s * u();
    // the element stays bounded (alpha2 >= alpha3)
    h.alpha3_per_v = (h.alpha3_per_v * (1.0 + 2.0 * s * u())).min(h.alpha2_per_v);
    st.amplifier.bandwidth_hz *= 1.0 + s * u();
    st.sensor.bandwidth_hz *= 1.0 + s * u();
    st.sensor.noise_rms_nm *= (1.0 + 5.0 * s).powf(u());
    if 0.5 * (u() + 1.0) < spec.extra_delay_probability {
        st.timing.computational_delay_samples += 1;
    }
    let stage = st.validate(&format!("ensemble stage {index} (seed {})", spec.seed))?;
    Ok(DrawnStage {
        index,
        stage,
        noise_seed: stage_seed(spec.seed ^ 0x5EED, index),
    })
}

/// The stages of `spec` around `nominal`, in index order.
///
/// # Errors
/// As [`draw_stage`], or a bad `spec`.
pub fn draw_stages(nominal: &StageConfig, spec: &EnsembleSpec) -> Result<Vec<DrawnStage>> {
    spec.check()?;
    (0..spec.samples)
        .map(|i| draw_stage(nominal, spec, i))
        .collect()
}

/// The outcome of one controller on one drawn stage at one frequency.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SampleOutcome {
    /// Stage index.
    pub index: usize,
    /// eq. (58) (%), `None` if the loop did not hold.
    pub max_pct: Option<f64>,
    /// eq. (57) (%), `None` if the loop did not hold.
    pub rms_pct: Option<f64>,
}

/// Summary of one controller at one frequency over an ensemble.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EnsembleStats {
    /// Controller.
    pub controller: ControllerKind,
    /// Triangle frequency (Hz).
    pub freq_hz: f64,
    /// Stages drawn.
    pub samples: usize,
    /// Stages on which the loop holds.
    pub stable: usize,
    /// `stable / samples`.
    pub fraction_stable: f64,
    /// Median MAX over the stages that hold (%).
    pub max_pct_median: Option<f64>,
    /// 95th percentile of MAX over the stages that hold (%).
    pub max_pct_p95: Option<f64>,
    /// Median RMS over the stages that hold (%).
    pub rms_pct_median: Option<f64>,
    /// 95th percentile of RMS over the stages that hold (%).
    pub rms_pct_p95: Option<f64>,
}

/// `q`-quantile (`0..=1`) of `v` by linear interpolation between order statistics (numpy's
/// default, "type 7"); `None` for an empty slice.
pub fn quantile(v: &[f64], q: f64) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let h = q.clamp(0.0, 1.0) * (s.len() - 1) as f64;
    let (i, frac) = (h.floor() as usize, h - h.floor());
    Some(match s.get(i + 1) {
        Some(next) => s[i] + frac * (next - s[i]),
        None => s[i],
    })
}

impl EnsembleStats {
    /// The summary of `outcomes`.
    pub fn of(controller: ControllerKind, freq_hz: f64, outcomes: &[SampleOutcome]) -> Self {
        let max: Vec<f64> = outcomes.iter().filter_map(|o| o.max_pct).collect();
        let rms: Vec<f64> = outcomes.iter().filter_map(|o| o.rms_pct).collect();
        Self {
            controller,
            freq_hz,
            samples: outcomes.len(),
            stable: max.len(),
            fraction_stable: max.len() as f64 / outcomes.len().max(1) as f64,
            max_pct_median: quantile(&max, 0.5),
            max_pct_p95: quantile(&max, 0.95),
            rms_pct_median: quantile(&rms, 0.5),
            rms_pct_p95: quantile(&rms, 0.95),
        }
    }
}

/// Everything an ensemble run gives.
#[derive(Clone, Debug, PartialEq)]
pub struct Ensemble {
    /// How it was drawn.
    pub spec: EnsembleSpec,
    /// Per controller and frequency, in the order asked.
    pub stats: Vec<EnsembleStats>,
    /// Per controller and frequency (same order), every stage's outcome in index order.
    pub outcomes: Vec<Vec<SampleOutcome>>,
    /// What a reader must know (statistics over survivors only, ...).
    pub warnings: Vec<String>,
}

/// One controller designed for a nominal stage, ready to run on drawn stages.
#[derive(Clone, Debug)]
pub struct NominalDesign {
    /// The loop as designed (its plant is replaced per stage).
    lp: ClosedLoop,
    /// Its parameters.
    params: Params,
    /// Its linear feedback `K(z)`, if it has one (the stability check on each stage).
    feedback: Option<StateSpace>,
}

impl NominalDesign {
    /// `kind` with `params` designed for `nominal` (measured sensing).
    ///
    /// # Errors
    /// The controller cannot be built for the nominal stage.
    pub fn new(kind: ControllerKind, params: &Params, nominal: &StageConfig) -> Result<Self> {
        Self::with_source(kind, params, nominal, &DesignSource::default())
    }

    /// [`NominalDesign::new`] with the sliding-mode controllers designed from `source`.
    ///
    /// # Errors
    /// The controller cannot be built for the nominal stage and models.
    pub(crate) fn with_source(
        kind: ControllerKind,
        params: &Params,
        nominal: &StageConfig,
        source: &DesignSource,
    ) -> Result<Self> {
        Self::for_setup(
            kind,
            params,
            Setup {
                plant: nominal,
                design: nominal,
                source,
            },
        )
    }

    /// `kind` with `params` designed from `setup`'s design stage (or identified models), its
    /// plant the nominal stage the drawn stages replace.
    ///
    /// # Errors
    /// The controller cannot be built for the setup.
    pub fn for_setup(kind: ControllerKind, params: &Params, setup: Setup<'_>) -> Result<Self> {
        let lp = LoopBuilder::for_setup(kind, params, setup).build()?;
        // the linear feedback as designed: from the identified models' twin when given
        let feedback = if setup.source.is_empty() {
            kind.spec().feedback(params, setup.design)?
        } else {
            kind.spec()
                .feedback(params, &setup.source.design_stage(setup.design)?)?
        };
        Ok(Self {
            lp,
            params: params.clone(),
            feedback,
        })
    }

    /// The outcome on `drawn` at `freq_hz`.
    ///
    /// # Errors
    /// A run that is refused before it starts (a frequency out of range); a loop that diverges
    /// is an outcome, not an error.
    pub fn run_on(&self, drawn: &DrawnStage, freq_hz: f64) -> Result<SampleOutcome> {
        let failed = SampleOutcome {
            index: drawn.index,
            max_pct: None,
            rms_pct: None,
        };
        if let Some(k) = &self.feedback {
            if !stable_over_hysteresis(&drawn.stage, k)? {
                return Ok(failed);
            }
        }
        let lp = ClosedLoop {
            plant: StagePlant::of(&drawn.stage),
            ..self.lp.clone()
        };
        let spec = RunSpec {
            seed: drawn.noise_seed,
            ..RunSpec::triangle(&self.params.reference, freq_hz)
        };
        match lp.run(&spec) {
            Ok(o) => Ok(SampleOutcome {
                index: drawn.index,
                max_pct: Some(o.metrics.max_pct),
                rms_pct: Some(o.metrics.rms_pct),
            }),
            Err(Error::Diverged { .. }) => Ok(failed),
            Err(e) => Err(e),
        }
    }
}

/// An ensemble ready to run: the controllers designed once for the nominal stage, the spec and
/// the frequencies checked. Its runs are independent: [`EnsemblePlan::run_sample`] draws stage
/// `i` from the seed and runs every controller at every frequency on it, so that the samples
/// can be computed anywhere (threads here, processes or machines elsewhere) and
/// [`EnsemblePlan::assemble`] gives the same ensemble from them.
#[derive(Clone, Debug)]
pub struct EnsemblePlan {
    designs: Vec<NominalDesign>,
    nominal: StageConfig,
    spec: EnsembleSpec,
    freqs_hz: Vec<f64>,
}

impl EnsemblePlan {
    /// Each `(kind, params)` designed from `setup`'s design stage (or identified models), to
    /// run on the stages of `spec` drawn around `setup.plant` (the nominal stage) at every
    /// frequency.
    ///
    /// # Errors
    /// No controller, a bad spec or frequency, a batch too long to run, a controller that
    /// cannot be built for the setup.
    pub fn new(
        designs: &[(ControllerKind, &Params)],
        setup: Setup<'_>,
        spec: &EnsembleSpec,
        freqs_hz: &[f64],
    ) -> Result<Self> {
        let Some((_, first)) = designs.first() else {
            return Err(Error::Argument {
                setting: Setting::Controller,
                value: "none".into(),
                reason: "an ensemble needs at least one controller".into(),
            });
        };
        let rate = setup.plant.timing.sample_rate_hz;
        let mut per_stage = 0.0;
        for &f in freqs_hz {
            let run = RunSpec::triangle(&first.reference, f);
            crate::sim::check_run(rate, &run)?;
            per_stage += crate::sim::run_samples(rate, &run);
        }
        crate::sim::check_batch(
            Setting::EnsembleSamples,
            spec.samples.to_string(),
            &format!(
                "{} stages x {} controllers at {} frequencies",
                spec.samples,
                designs.len(),
                freqs_hz.len()
            ),
            per_stage * spec.samples as f64 * designs.len() as f64,
        )?;
        spec.check()?;
        Ok(Self {
            designs: designs
                .iter()
                .map(|(k, p)| NominalDesign::for_setup(*k, p, setup))
                .collect::<Result<_>>()?,
            nominal: setup.plant.clone(),
            spec: *spec,
            freqs_hz: freqs_hz.to_vec(),
        })
    }

    /// How the stages are drawn.
    pub fn spec(&self) -> &EnsembleSpec {
        &self.spec
    }

    /// The `(design, frequency)` runs of every stage, in the order of the results.
    fn runs(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        (0..self.designs.len()).flat_map(|d| self.freqs_hz.iter().map(move |&f| (d, f)))
    }

    /// Stage `index` drawn from the seed, and every controller at every frequency on it
    /// (controller-major, as asked).
    ///
    /// # Errors
    /// An index beyond the ensemble, a drawn stage that fails validation, a run refused
    /// before it starts.
    pub fn run_sample(&self, index: usize) -> Result<Vec<SampleOutcome>> {
        if index >= self.spec.samples {
            return Err(Error::Argument {
                setting: Setting::EnsembleSamples,
                value: self.spec.samples.to_string(),
                reason: format!("has no stage {index}"),
            });
        }
        let drawn = draw_stage(&self.nominal, &self.spec, index)?;
        self.runs()
            .map(|(d, f)| self.designs[d].run_on(&drawn, f))
            .collect()
    }

    /// The ensemble from every stage's [`EnsemblePlan::run_sample`], in index order.
    ///
    /// # Errors
    /// A stage missing, out of order or with the wrong number of runs (samples from another
    /// plan).
    pub fn assemble(&self, samples: &[Vec<SampleOutcome>]) -> Result<Ensemble> {
        let runs = self.designs.len() * self.freqs_hz.len();
        let bad = samples.len() != self.spec.samples
            || samples
                .iter()
                .enumerate()
                .any(|(i, s)| s.len() != runs || s.iter().any(|o| o.index != i));
        if bad {
            return Err(Error::Argument {
                setting: Setting::EnsembleSamples,
                value: samples.len().to_string(),
                reason: format!(
                    "the samples do not belong to this ensemble: expected stages 0..{} in \
                     order, each with {runs} runs",
                    self.spec.samples
                ),
            });
        }
        let mut stats = Vec::new();
        let mut outcomes = Vec::new();
        let mut warnings = Vec::new();
        for (r, (d, f)) in self.runs().enumerate() {
            let column: Vec<SampleOutcome> = samples.iter().map(|s| s[r]).collect();
            let st = EnsembleStats::of(self.designs[d].lp.kind, f, &column);
            if st.fraction_stable < 0.95 {
                warnings.push(format!(
                    "{} at {f} Hz holds on {} of {} stages ({:.0} %): its percentiles describe \
                     the stages that hold only",
                    st.controller.name(),
                    st.stable,
                    st.samples,
                    100.0 * st.fraction_stable
                ));
            }
            stats.push(st);
            outcomes.push(column);
        }
        Ok(Ensemble {
            spec: self.spec,
            stats,
            outcomes,
            warnings,
        })
    }
}

/// Run each `(kind, params)`, designed from `setup`'s design stage, on every stage of `spec`
/// drawn around `setup.plant` (the nominal stage) at every frequency
/// (in parallel; the result does not depend on the number of threads). `progress(done, total)`
/// counts runs.
///
/// # Errors
/// A bad spec or frequency, a controller that cannot be built for the nominal stage, or a drawn
/// stage that fails validation.
pub fn run_ensemble(
    designs: &[(ControllerKind, &Params)],
    setup: Setup<'_>,
    spec: &EnsembleSpec,
    freqs_hz: &[f64],
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Ensemble> {
    EnsemblePlan::new(designs, setup, spec, freqs_hz)?.run(progress)
}

impl EnsemblePlan {
    /// Every sample in this process, in parallel (the result does not depend on the number
    /// of threads); `progress(done, total)` counts runs.
    ///
    /// # Errors
    /// A drawn stage that fails validation, a run refused before it starts.
    pub fn run(&self, progress: &(dyn Fn(usize, usize) + Sync)) -> Result<Ensemble> {
        let stages = draw_stages(&self.nominal, &self.spec)?;
        let runs: Vec<(usize, f64)> = self.runs().collect();
        // every run its own job (a stage's runs differ in cost), results per stage
        let jobs: Vec<(usize, usize)> = (0..stages.len())
            .flat_map(|i| (0..runs.len()).map(move |r| (i, r)))
            .collect();
        let total = jobs.len();
        let done = AtomicUsize::new(0);
        let results: Vec<SampleOutcome> = jobs
            .par_iter()
            .map(|&(i, r)| {
                let (d, f) = runs[r];
                let o = self.designs[d].run_on(&stages[i], f);
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                o
            })
            .collect::<Result<_>>()?;
        let r = runs.len();
        let samples: Vec<Vec<SampleOutcome>> = (0..stages.len())
            .map(|i| results[i * r..(i + 1) * r].to_vec())
            .collect();
        self.assemble(&samples)
    }
}
