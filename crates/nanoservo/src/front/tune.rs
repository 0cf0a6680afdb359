//! A tuning as a front end asks for it: the search ([`crate::tune::tune`]) on the design
//! stage, then what a user must know about the result (the tuned loop's margins on the stage
//! that runs, the controller's and the model's warnings, how the result moves on the stage's
//! variants), and its document.

use super::design::Design;
use super::json::{labelled_margins, start};
use crate::analysis::{EnsembleSpec, LoopReport};
use crate::control::{ControllerKind, NO_SOURCE, Setup};
use crate::error::Result;
use crate::optimize::DifferentialEvolution;
use crate::sim::ReferenceConfig;
use crate::stage::StageConfig;
use crate::tune::{self, Objective, RobustSpec, RobustStatistic, TuneSpec, Tuned};
use serde_json::{Value, json};

/// Whether every candidate must also hold on the stage's variants ([`tune::robust_variants`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Variants {
    /// On any stage but the embedded reference: a stage file, a twin above all, is a model of
    /// hardware, and the tuned loop must survive the model's error.
    #[default]
    Auto,
    /// Always.
    On,
    /// Never.
    Off,
}

impl Variants {
    /// Every choice.
    pub const ALL: [Variants; 3] = [Variants::Auto, Variants::On, Variants::Off];

    /// Its name (`auto`, `on`, `off`).
    pub fn name(self) -> &'static str {
        match self {
            Variants::Auto => "auto",
            Variants::On => "on",
            Variants::Off => "off",
        }
    }

    /// Whether the variants are demanded when tuning on `design`.
    pub fn demanded(self, design: &StageConfig) -> bool {
        match self {
            Variants::On => true,
            Variants::Off => false,
            Variants::Auto => *design != StageConfig::reference(),
        }
    }
}

/// What to tune and how.
#[derive(Clone, Debug, PartialEq)]
pub struct TuneRequest {
    /// Controller.
    pub controller: ControllerKind,
    /// Metric to minimise (mean over the frequencies).
    pub objective: Objective,
    /// Triangle frequencies (Hz).
    pub freqs_hz: Vec<f64>,
    /// Cost evaluations.
    pub budget: usize,
    /// Seed of the search.
    pub seed: u64,
    /// Score each candidate over an ensemble of stages instead of the one stage.
    pub robust: Option<RobustSpec>,
    /// Whether candidates must hold on the stage's variants.
    pub variants: Variants,
}

impl TuneRequest {
    /// `controller` for the MAX error at the default reference frequency, 400 evaluations,
    /// seed 1, on the one stage, variants as [`Variants::Auto`] says.
    pub fn new(controller: ControllerKind) -> Self {
        Self {
            controller,
            objective: Objective::Max,
            freqs_hz: vec![ReferenceConfig::DEFAULT_FREQ_HZ],
            budget: 400,
            seed: 1,
            robust: None,
            variants: Variants::Auto,
        }
    }

    /// Over `samples` stages drawn at `spread_pct` % from `seed`, reduced by `statistic`.
    pub fn robust(
        self,
        samples: usize,
        spread_pct: f64,
        seed: u64,
        statistic: RobustStatistic,
    ) -> Self {
        Self {
            robust: Some(RobustSpec {
                ensemble: EnsembleSpec::new(samples, spread_pct, seed),
                statistic,
            }),
            ..self
        }
    }

    /// The search's settings for `design`.
    pub fn spec(&self, design: &Design) -> TuneSpec {
        TuneSpec {
            robust: self.robust,
            hold_on_variants: self.variants.demanded(&design.stage),
            ..TuneSpec::new(
                self.controller,
                self.objective,
                self.freqs_hz.clone(),
                self.budget,
            )
        }
    }

    /// Tune from `design`'s parameters on its stage, the result checked on `plant` (the stage
    /// that runs); `progress(done, total)` counts evaluations.
    ///
    /// # Errors
    /// A bad setting (frequencies, budget, ensemble), a start that cannot be built, no
    /// feasible candidate.
    pub fn run(
        &self,
        plant: &StageConfig,
        design: &Design,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<TuneReport> {
        let spec = self.spec(design);
        let setup = Setup {
            plant,
            design: &design.stage,
            source: &NO_SOURCE,
        };
        let optimizer = DifferentialEvolution { seed: self.seed };
        let t = tune::tune(&spec, &design.params, setup, &optimizer, progress)?;
        // the tuned loop's margins (linear controllers), on the stage it was tuned on
        let margins = crate::analysis::controller_margins_on(
            self.controller,
            &t.params,
            &design.stage,
            plant,
        )?;
        let mut warnings = self.controller.spec().warnings(&t.params, &design.stage);
        warnings.extend(tune::model_band_warnings(plant, spec.hold_on_variants));
        if let Some(cost) = t.tuned.cost {
            warnings.extend(tune::sensitivity_warnings(
                cost,
                &t.variants,
                self.objective,
            ));
        }
        let probes_hz = if spec.hold_on_variants {
            tune::probe_mode_frequencies_hz(plant)
        } else {
            vec![]
        };
        Ok(TuneReport {
            hold_on_variants: spec.hold_on_variants,
            tuned: t,
            margins,
            warnings,
            probes_hz,
        })
    }
}

/// A tuning and what is known about its result.
#[derive(Clone, Debug)]
pub struct TuneReport {
    /// The search's result.
    pub tuned: Tuned,
    /// The tuned loop's margins at the three hysteresis slopes (linear controllers).
    pub margins: Option<[LoopReport; 3]>,
    /// What the user must know about the result.
    pub warnings: Vec<String>,
    /// The probe modes the loop had to hold with (Hz; empty without variants).
    pub probes_hz: Vec<f64>,
    /// Whether candidates had to hold on the stage's variants.
    pub hold_on_variants: bool,
}

impl TuneReport {
    /// The objective before and after (the ensemble's statistic for a robust tuning).
    pub fn objectives(&self) -> (Option<f64>, Option<f64>) {
        let robust = self.tuned.robust.is_some();
        (
            self.tuned.start.objective(robust),
            self.tuned.tuned.objective(robust),
        )
    }

    /// How much lower the tuned objective is than the start's (%).
    pub fn improvement_pct(&self) -> Option<f64> {
        match self.objectives() {
            (Some(a), Some(b)) => Some(100.0 * (a - b) / a),
            _ => None,
        }
    }

    /// The `tune --json` document, for `request` on the stage named `stage_name`, designed
    /// from `design`.
    pub fn document(&self, request: &TuneRequest, stage_name: &str, design: &Design) -> Value {
        let t = &self.tuned;
        let parameters: Vec<Value> = t
            .knobs
            .iter()
            .map(|(n, v0, v1)| json!({"name": n, "start": v0, "tuned": v1}))
            .collect();
        super::json::document(
            "tune",
            json!({
                "controller": request.controller.name(),
                "objective": request.objective.name(),
                "freqs_hz": request.freqs_hz,
                "method": t.method,
                "evaluations": t.evaluations,
                "start": t.start,
                "tuned": t.tuned,
                "improvement_pct": self.improvement_pct(),
                "robust": t.robust,
                "loop": self.margins.as_ref().map(labelled_margins),
                "hold_on_variants": self.hold_on_variants,
                "probe_modes_hz": self.probes_hz,
                "variants": t.variants,
                "stage": stage_name,
                "design_from": design.name,
                "start_scaling": start(design.start.as_ref()),
                "parameters": parameters,
            }),
            &self.warnings,
        )
    }
}
