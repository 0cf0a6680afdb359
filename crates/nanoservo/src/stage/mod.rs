//! The virtual piezo stage standing for the paper's hardware (section 2).
//!
//! ```text
//! command ─▶ delay ─▶ DAC (16 bit, ZOH) ─▶ amplifier (×20, 1st order, 0..200 V)
//!   ─▶ Bouc-Wen (eq. 2, stack volts → free stroke) ─▶ mechanics (10th order, 716 Hz mode)
//!   ─▶ capacitive sensor (1st order, noise) ─▶ ADC (16 bit) ─▶ measurement
//! ```

mod config;
pub mod twin;
mod virtual_stage;

pub use config::{
    Amplifier, Converter, EXAMPLE_STAGES_TOML, Hysteresis, IDEAL_SENSING_RATE_HZ, Mechanics, Mode,
    OperatingPointConfig, REFERENCE_STAGE_TOML, Sensor, StageConfig, StageSections, Timing,
};
pub use virtual_stage::{Faults, LinearPart, Quantizer, VirtualStage};
