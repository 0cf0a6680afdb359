//! Where the controllers' models come from: the design stage's own description (default), or
//! identified models, which become a design stage (a twin, [`crate::stage::twin`]) with the
//! datasheet values of the stage they are paired with.

use crate::error::{Error, Result};
use crate::model::{HysteresisFile, ModelFile};
use crate::stage::StageConfig;
use crate::stage::twin::{self, Datasheet};

/// Identified models to design from. Empty: design from the stage's description.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DesignSource {
    /// Identified linear model (amplifier input V to sensor V), as `identify` writes it.
    pub model: Option<ModelFile>,
    /// Identified Bouc-Wen element (record units: amplifier input V to sensor V), as
    /// `identify-hysteresis` writes it.
    pub hysteresis: Option<HysteresisFile>,
}

impl DesignSource {
    /// No identified model.
    pub fn is_empty(&self) -> bool {
        self.model.is_none() && self.hysteresis.is_none()
    }

    /// The stage the controllers are designed from: a twin of the identified models, the
    /// missing one taken from `stage` (its small-signal chain, or its element in record
    /// units), with `stage`'s datasheet values (amplifier, sensor, converters, bias). The
    /// design then uses what the models say: their poles, zeros, delay and gains.
    ///
    /// # Errors
    /// The models and the stage do not make a stage (see [`twin::build`]); a model at a sample
    /// rate other than the stage's loop.
    pub fn design_stage(&self, stage: &StageConfig) -> Result<StageConfig> {
        let fs = stage.timing.sample_rate_hz;
        if let Some(m) = &self.model {
            if (m.sample_rate_hz / fs - 1.0).abs() > 1e-9 {
                return Err(Error::Argument {
                    setting: crate::error::Setting::DesignModel,
                    value: format!("identified at {} Hz", m.sample_rate_hz),
                    reason: format!(
                        "the stage's loop runs at {fs} Hz; identify at the loop's rate"
                    ),
                });
            }
        }
        let model = match &self.model {
            Some(m) => m.clone(),
            None => ModelFile::of_stage(stage),
        };
        let element = match &self.hysteresis {
            Some(h) => h.clone(),
            None => HysteresisFile::of_stage(stage).map_err(|source| Error::Param {
                context: "stage hysteresis in record units".into(),
                source,
            })?,
        };
        let ds = Datasheet {
            amp_gain_v_per_v: Some(stage.amplifier.gain_v_per_v),
            amp_range_v: Some((stage.amplifier.min_output_v, stage.amplifier.max_output_v)),
            sensor_v_per_um: Some(stage.sensor.sensitivity_v_per_um),
            sensor_noise_nm: Some(stage.sensor.noise_rms_nm),
            bias_v: Some(stage.operating_point.bias_v),
            dac_bits: Some(stage.dac.bits),
            dac_range_v: Some((stage.dac.min_v, stage.dac.max_v)),
            adc_bits: Some(stage.adc.bits),
            adc_range_v: Some((stage.adc.min_v, stage.adc.max_v)),
            // the model's record delay
            loop_delay_samples: None,
        };
        let name = |given: bool, what: &str| {
            if given {
                format!("the identified {what}")
            } else {
                format!("the stage's {what}")
            }
        };
        Ok(twin::build(
            &model,
            &name(self.model.is_some(), "model"),
            &element,
            &name(self.hysteresis.is_some(), "element"),
            &ds,
        )?
        .stage)
    }
}
