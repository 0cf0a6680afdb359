//! One builder for every loop: a controller designed for one stage, paired with the plant it
//! runs on, as a [`ClosedLoop`] that runs itself.
//!
//! Under ideal sensing every controller runs on the design-model plant (the stage's converters,
//! limits, hysteresis and noise around the design model of the simulated stage, at the
//! ideal-sensing rate), so that all of them are compared on the same plant; the linear
//! controllers still see only the position.

use super::{AnyController, ControllerKind, DesignContext, DesignSource, Params, SensingMode};
use crate::error::{Error, Result, Setting};
use crate::sim::{self, RunOutcome, RunSpec, StagePlant};
use crate::stage::StageConfig;

/// The plant that is simulated, the stage the controllers are designed from, and identified
/// models to design from (which then replace the design stage by their twin).
#[derive(Clone, Copy, Debug)]
pub struct Setup<'a> {
    /// The plant (the stand-in for the hardware).
    pub plant: &'a StageConfig,
    /// The stage the controllers are designed and tuned from.
    pub design: &'a StageConfig,
    /// Identified models to design from.
    pub source: &'a DesignSource,
}

/// No identified model.
pub static NO_SOURCE: DesignSource = DesignSource {
    model: None,
    hysteresis: None,
};

impl<'a> Setup<'a> {
    /// Designed for and run on `stage`.
    pub fn on(stage: &'a StageConfig) -> Self {
        Self {
            plant: stage,
            design: stage,
            source: &NO_SOURCE,
        }
    }
}

/// How a loop is to be built: which controller, designed for which stage and models, run on
/// which stage, sensing how.
///
/// ```
/// use nanoservo::control::{ControllerKind, LoopBuilder, Params};
/// use nanoservo::sim::RunSpec;
/// use nanoservo::stage::StageConfig;
///
/// let params = Params::paper();
/// let stage = StageConfig::reference();
/// let lp = LoopBuilder::new(ControllerKind::Pid, &params, &stage).build()?;
/// let out = lp.run(&RunSpec::triangle(&params.reference, 50.0))?;
/// assert!(out.metrics.max_pct > 0.0 && out.metrics.max_pct < 10.0);
/// # Ok::<(), nanoservo::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct LoopBuilder<'a> {
    kind: ControllerKind,
    params: &'a Params,
    stage: &'a StageConfig,
    design: Option<&'a StageConfig>,
    sensing: SensingMode,
    source: Option<&'a DesignSource>,
}

impl<'a> LoopBuilder<'a> {
    /// `kind` with `params`, designed for and run on `stage`, measured sensing.
    pub fn new(kind: ControllerKind, params: &'a Params, stage: &'a StageConfig) -> Self {
        Self {
            kind,
            params,
            stage,
            design: None,
            sensing: SensingMode::Measured,
            source: None,
        }
    }

    /// `kind` with `params` on a [`Setup`]: designed from its design stage (or its identified
    /// models), run on its plant.
    pub fn for_setup(kind: ControllerKind, params: &'a Params, setup: Setup<'a>) -> Self {
        Self::new(kind, params, setup.plant)
            .design_stage(setup.design)
            .design_source(setup.source)
    }

    /// Design for `design` while `stage` stays the plant that is simulated (robustness: the
    /// controller does not know the plant changed).
    pub fn design_stage(mut self, design: &'a StageConfig) -> Self {
        self.design = Some(design);
        self
    }

    /// Sensing mode (default: measured).
    pub fn sensing(mut self, sensing: SensingMode) -> Self {
        self.sensing = sensing;
        self
    }

    /// Design from identified models (they become the design stage: a twin with the
    /// datasheet values of the design stage, see [`DesignSource::design_stage`]).
    pub fn design_source(mut self, source: &'a DesignSource) -> Self {
        self.source = Some(source);
        self
    }

    /// Design the controller and pair it with its plant.
    ///
    /// # Errors
    /// The controller's design fails (see [`super::ControllerSpec::build`]), or the
    /// ideal-sensing plant cannot be made.
    pub fn build(&self) -> Result<ClosedLoop> {
        let base = self.design.unwrap_or(self.stage);
        // identified models become the design stage (a twin with the base's datasheet)
        let from_source = match self.source.filter(|s| !s.is_empty()) {
            Some(src) => {
                if self.sensing == SensingMode::Ideal {
                    return Err(Error::Argument {
                        setting: if src.model.is_some() {
                            Setting::DesignModel
                        } else {
                            Setting::Hysteresis
                        },
                        value: "under ideal sensing".into(),
                        reason: "ideal sensing simulates the design model itself as the plant; \
                                 design from identified models under measured sensing"
                            .into(),
                    });
                }
                Some(src.design_stage(base)?)
            }
            None => None,
        };
        let design = from_source.as_ref().unwrap_or(base);
        let (design, plant) = match self.sensing {
            SensingMode::Ideal => {
                let truth = self.stage.idealised_timing();
                let n = super::smc::design_order(self.params, SensingMode::Ideal);
                let spec = super::smc::stage_design(&truth, n)?;
                let plant = StagePlant {
                    linear: Some(super::smc::ideal_linear_part(&truth, &spec)?),
                    derivatives: Some(n),
                    stage: truth,
                };
                (design.idealised_timing(), plant)
            }
            SensingMode::Measured => (design.clone(), StagePlant::of(self.stage)),
        };
        let built = self.kind.spec().build(&DesignContext {
            params: self.params,
            stage: &design,
            sensing: self.sensing,
        })?;
        Ok(ClosedLoop {
            kind: self.kind,
            sensing: self.sensing,
            controller: built.controller,
            order: built.order,
            design: built.design,
            plant,
        })
    }
}

/// A designed controller and the plant it runs on; each run starts both afresh.
#[derive(Clone, Debug)]
pub struct ClosedLoop {
    /// Which controller.
    pub kind: ControllerKind,
    /// Sensing mode.
    pub sensing: SensingMode,
    /// The controller, at rest.
    pub controller: AnyController,
    /// Design order (sliding-mode controllers).
    pub order: Option<usize>,
    /// What the sliding-mode design used.
    pub design: Option<super::smc::DesignSummary>,
    /// The plant each run instantiates.
    pub plant: StagePlant,
}

impl ClosedLoop {
    /// The stage as simulated (under ideal sensing, at the ideal-sensing rate).
    pub fn stage(&self) -> &StageConfig {
        &self.plant.stage
    }

    /// One run of a fresh copy of the loop.
    ///
    /// # Errors
    /// See [`sim::simulate`].
    pub fn run(&self, spec: &RunSpec) -> Result<RunOutcome> {
        self.run_probed(spec, &mut |_, _| {})
    }

    /// [`ClosedLoop::run`], calling `probe(t, controller)` after every control step.
    ///
    /// # Errors
    /// See [`sim::simulate`].
    pub fn run_probed(
        &self,
        spec: &RunSpec,
        probe: &mut dyn FnMut(f64, &AnyController),
    ) -> Result<RunOutcome> {
        let mut plant = self.plant.instantiate(spec.seed)?;
        let mut c = self.controller.clone();
        sim::simulate(&mut plant, &mut c, spec, probe)
    }
}
