//! [`LoopSpec`]: the loop around a deployed controller, as an export image stores it.

use crate::controller::{OperatingPoint, OutputLimits};
use crate::reference::AnyReference;

/// The loop around a deployed controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopSpec {
    /// Sample period (s); every part of the controller is discretised at it.
    pub sample_period_s: f64,
    /// Nominal sensor sensitivity (V/m): a reading in volts is a position over it.
    pub sensor_v_per_m: f64,
    /// Command limits (V).
    pub limits: OutputLimits,
    /// Where the loop starts: the position (m) and the command (V) holding it.
    pub operating_point: OperatingPoint,
    /// The reference the loop tracks (time 0 at the reset).
    pub reference: AnyReference,
    /// Samples between reading the sensor and the command acting (the computational delay):
    /// the reference is also evaluated this far ahead for the controllers that predict.
    pub ahead_samples: usize,
}
