//! An ensemble as a front end asks for it: how many stages, how spread, which controllers at
//! which frequencies, designed from a [`Design`]; checked once, then planned (to run here or
//! across a cluster, stage by stage) or run, and its document.
//!
//! ```
//! use nanoservo::control::ControllerKind;
//! use nanoservo::front::{DesignRequest, EnsembleRequest};
//! use nanoservo::stage::StageConfig;
//!
//! let stage = StageConfig::reference();
//! let design = DesignRequest::new(&stage, "the reference stage").resolve()?;
//! let request = EnsembleRequest {
//!     controllers: vec![ControllerKind::Pid, ControllerKind::Pid],
//!     ..EnsembleRequest::new(4, 10.0, 1)
//! };
//! assert_eq!(request.kinds(), [ControllerKind::Pid], "repeated names count once");
//! let e = request.run(&stage, &design, &|_, _| {})?;
//! assert_eq!(e.stats.len(), 1);
//! assert!(e.stats[0].fraction_stable > 0.0);
//! # Ok::<(), nanoservo::Error>(())
//! ```

use super::design::Design;
use crate::analysis::{Ensemble, EnsemblePlan, EnsembleSpec};
use crate::control::{ControllerKind, NO_SOURCE, Params, Setup};
use crate::error::{Error, Result, Setting};
use crate::sim::ReferenceConfig;
use crate::stage::StageConfig;

/// What to draw and run.
#[derive(Clone, Debug, PartialEq)]
pub struct EnsembleRequest {
    /// Stages drawn.
    pub samples: usize,
    /// Spread of the distributions (%).
    pub spread_pct: f64,
    /// Seed of the draws and of the runs' noise.
    pub seed: u64,
    /// Percentage of stages with one more sample of computational delay.
    pub extra_delay_pct: f64,
    /// Controllers, in the order asked (a repeated one counts once); empty: all of them.
    pub controllers: Vec<ControllerKind>,
    /// Triangle frequencies (Hz).
    pub freqs_hz: Vec<f64>,
}

impl EnsembleRequest {
    /// `samples` stages at `spread_pct` % from `seed`: every controller at the default
    /// reference frequency, no extra delay.
    pub fn new(samples: usize, spread_pct: f64, seed: u64) -> Self {
        Self {
            samples,
            spread_pct,
            seed,
            extra_delay_pct: 0.0,
            controllers: Vec::new(),
            freqs_hz: vec![ReferenceConfig::DEFAULT_FREQ_HZ],
        }
    }

    /// How the stages are drawn.
    pub fn spec(&self) -> EnsembleSpec {
        EnsembleSpec {
            extra_delay_probability: self.extra_delay_pct / 100.0,
            ..EnsembleSpec::new(self.samples, self.spread_pct, self.seed)
        }
    }

    /// The controllers to run: those asked, the first of a repeated one kept; all when none.
    pub fn kinds(&self) -> Vec<ControllerKind> {
        if self.controllers.is_empty() {
            return ControllerKind::ALL.to_vec();
        }
        let mut kinds: Vec<ControllerKind> = Vec::new();
        for k in &self.controllers {
            if !kinds.contains(k) {
                kinds.push(*k);
            }
        }
        kinds
    }

    /// The frequencies and the draws checked.
    ///
    /// # Errors
    /// [`Error::Argument`] naming the setting: no frequency or one not finite and positive,
    /// a sample count, spread or extra-delay share out of range.
    pub fn check(&self) -> Result<()> {
        let bad = self.freqs_hz.iter().find(|f| !(f.is_finite() && **f > 0.0));
        if self.freqs_hz.is_empty() || bad.is_some() {
            return Err(Error::Argument {
                setting: Setting::EnsembleFrequencies,
                value: bad.map_or("none".into(), |f| crate::error::show(*f)),
                reason: "must be finite frequencies > 0 Hz".into(),
            });
        }
        self.spec().check()
    }

    /// The plan: every controller designed from `design`, to run on the stages drawn around
    /// `plant` (the nominal stage), here or one stage at a time elsewhere.
    ///
    /// # Errors
    /// As [`EnsembleRequest::check`], a batch too long to run, a controller that cannot be
    /// built.
    pub fn plan(&self, plant: &StageConfig, design: &Design) -> Result<EnsemblePlan> {
        self.check()?;
        let designs: Vec<(ControllerKind, &Params)> = self
            .kinds()
            .into_iter()
            .map(|k| (k, &design.params))
            .collect();
        let setup = Setup {
            plant,
            design: &design.stage,
            source: &NO_SOURCE,
        };
        EnsemblePlan::new(&designs, setup, &self.spec(), &self.freqs_hz)
    }

    /// Runs drawn in this process, in parallel; `progress(done, total)` counts runs.
    ///
    /// # Errors
    /// As [`EnsembleRequest::plan`], a drawn stage that fails validation.
    pub fn run(
        &self,
        plant: &StageConfig,
        design: &Design,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Ensemble> {
        self.plan(plant, design)?.run(progress)
    }

    /// Runs in all (stages x controllers x frequencies), for a progress bar.
    pub fn runs(&self) -> usize {
        self.samples * self.kinds().len() * self.freqs_hz.len()
    }
}
