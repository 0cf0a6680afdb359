//! What the controllers are designed from, resolved once for every front end: the design
//! stage (the simulated stage, another stage file, or the twin of identified models with the
//! datasheet values of a stage) and the parameters to design with (a set given, or the paper's
//! scaled for the design stage), checked against the stage that runs.
//!
//! ```
//! use nanoservo::front::DesignRequest;
//! use nanoservo::control::SensingMode;
//! use nanoservo::stage::StageConfig;
//!
//! let stage = StageConfig::reference();
//! let d = DesignRequest::new(&stage, "the reference stage").resolve()?;
//! assert_eq!(d.name, "the reference stage");
//! assert!(d.start.is_none(), "the paper's gains belong to the reference stage");
//! assert!(d.check_sensing(SensingMode::Ideal).is_ok());
//! # Ok::<(), nanoservo::Error>(())
//! ```

use crate::control::{DesignSource, Params, SensingMode};
use crate::error::{Error, Result, Setting};
use crate::stage::StageConfig;
use crate::tune::StartingPoint;

/// What a front end asked to design from, its files already read.
#[derive(Clone, Copy, Debug)]
pub struct DesignRequest<'a> {
    /// The stage that runs (the truth in a simulation).
    pub plant: &'a StageConfig,
    /// Its name in reports (a file's path, or "the reference stage").
    pub plant_name: &'a str,
    /// Another stage to design and tune from, and its name (default: the plant).
    pub design_from: Option<(&'a StageConfig, &'a str)>,
    /// Identified models to design from (with the design stage's datasheet values).
    pub source: &'a DesignSource,
    /// The names of the identified models given (their files), for reports.
    pub source_names: &'a [String],
    /// A parameter set and where it came from (a file's path); default: the paper's, scaled
    /// for the design stage.
    pub params: Option<(&'a Params, &'a str)>,
}

/// No identified models.
static NO_MODELS: DesignSource = DesignSource {
    model: None,
    hysteresis: None,
};

impl<'a> DesignRequest<'a> {
    /// Design from `plant` itself with the default parameters.
    pub fn new(plant: &'a StageConfig, plant_name: &'a str) -> Self {
        Self {
            plant,
            plant_name,
            design_from: None,
            source: &NO_MODELS,
            source_names: &[],
            params: None,
        }
    }

    /// The design stage and the parameters.
    ///
    /// # Errors
    /// The identified models and the stage do not make a twin; a parameter section that
    /// cannot be built on the stage that runs ([`Params::check_against`]).
    pub fn resolve(&self) -> Result<Design> {
        let (mut stage, mut name) = match self.design_from {
            Some((s, n)) => (s.clone(), n.to_string()),
            None => (self.plant.clone(), self.plant_name.to_string()),
        };
        if !self.source.is_empty() {
            stage = self.source.design_stage(&stage)?;
            name = format!(
                "{} (with the datasheet of {name})",
                self.source_names.join(" and ")
            );
        }
        let (params, start, origin) = match self.params {
            Some((p, origin)) => (p.clone(), None, origin.to_string()),
            None => {
                let (p, start) = crate::tune::default_params(&stage)?;
                let origin = match start {
                    None => "the default parameters".to_string(),
                    Some(_) => format!("the paper's parameters scaled for {name}"),
                };
                (p, start, origin)
            }
        };
        // every section checked against the stage that runs, whichever controller runs
        params.check_against(self.plant, &origin)?;
        let from_models = match (&self.source.model, &self.source.hysteresis) {
            (Some(_), _) => Some(Setting::DesignModel),
            (None, Some(_)) => Some(Setting::Hysteresis),
            (None, None) => None,
        };
        Ok(Design {
            stage,
            name,
            params,
            start,
            from_models,
        })
    }
}

/// What a loop is designed from, resolved.
#[derive(Clone, Debug)]
pub struct Design {
    /// The design stage (identified models already turned into their twin).
    pub stage: StageConfig,
    /// Its name in reports.
    pub name: String,
    /// The parameters: the set given, or the paper's scaled for the design stage.
    pub params: Params,
    /// What the scaling did (`None`: a parameter set was given, or the design stage is the
    /// reference).
    pub start: Option<StartingPoint>,
    /// The setting that gave identified models (`None`: designed from a stage's description).
    from_models: Option<Setting>,
}

impl Design {
    /// Identified models are refused under ideal sensing: its plant is the design model
    /// itself, so a model would be checked against itself.
    ///
    /// # Errors
    /// [`Error::Argument`] naming the setting that gave the models.
    pub fn check_sensing(&self, sensing: SensingMode) -> Result<()> {
        match (sensing, self.from_models) {
            (SensingMode::Ideal, Some(setting)) => Err(Error::Argument {
                setting,
                value: "under ideal sensing".into(),
                reason: "ideal sensing simulates the design model itself as the plant; design \
                         from identified models under measured sensing"
                    .into(),
            }),
            _ => Ok(()),
        }
    }
}
