//! The reference waveforms a run tracks, built from the core's generators.

use crate::error::{Error, Result, Setting};
use crate::util::field_check::FieldCheck;
use nanoservo_core::reference::AnyReference;
use nanoservo_core::reference::{RoundedTriangle, Sine, Triangle};
use serde::{Deserialize, Serialize};

/// Most reference periods one run may simulate (warm-up plus window).
pub const MAX_PERIODS: u64 = 10_000;

/// `[reference]` of the parameters: the triangle's amplitude and the measurement window
/// (the paper prints neither; see `data/default_parameters.toml`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceConfig {
    /// Default triangle amplitude (µm, peak; the peak-to-peak range is twice this).
    pub amplitude_um: f64,
    /// Periods simulated before the metrics window.
    pub warmup_periods: u32,
    /// Periods in the metrics window.
    pub measure_periods: u32,
}

impl ReferenceConfig {
    /// The reference frequency of a run when none is given (Hz): 50 Hz, the middle of the
    /// paper's Table 1 frequencies and the frequency of its Fig. 7 and of its phase plane.
    pub const DEFAULT_FREQ_HZ: f64 = 50.0;

    pub(crate) fn validate(&self, c: &FieldCheck<'_>) -> Result<()> {
        c.positive("reference.amplitude_um", self.amplitude_um)?;
        if self.amplitude_um > 1e3 {
            return Err(c.invalid(
                "reference.amplitude_um",
                self.amplitude_um,
                "must be <= 1000 um (a nanopositioner's travel)",
            ));
        }
        if self.measure_periods == 0 {
            return Err(c.invalid("reference.measure_periods", 0, "must be >= 1"));
        }
        let periods = u64::from(self.warmup_periods) + u64::from(self.measure_periods);
        if periods > MAX_PERIODS {
            return Err(c.invalid(
                "reference.warmup_periods",
                self.warmup_periods,
                &format!("warm-up plus measured periods must be <= {MAX_PERIODS}"),
            ));
        }
        Ok(())
    }
}

pub use nanoservo_core::reference::REFERENCE_DERIVATIVES;

/// Fraction of each half period spent turning for [`Shape::Rounded`].
pub(crate) const ROUNDING: f64 = 0.2;

/// Reference waveform.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Shape {
    /// The paper's triangle.
    Triangle,
    /// A sine.
    Sine,
    /// A triangle with rounded turn-arounds (20 % of each half period).
    Rounded,
}

impl Shape {
    /// Name as in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Shape::Triangle => "triangle",
            Shape::Sine => "sine",
            Shape::Rounded => "rounded",
        }
    }
}

/// `shape` of peak `amplitude_m` about `offset_m` at `freq_hz`.
///
/// # Errors
/// The core refuses the frequency or amplitude (non-finite or not positive).
pub(crate) fn wave(
    shape: Shape,
    offset_m: f64,
    amplitude_m: f64,
    freq_hz: f64,
) -> Result<AnyReference> {
    let bad = |e: nanoservo_core::ParamError| Error::Argument {
        setting: Setting::Reference,
        value: format!(
            "{} Hz, {} m",
            crate::error::show(freq_hz),
            crate::error::show(amplitude_m)
        ),
        reason: e.to_string(),
    };
    Ok(match shape {
        Shape::Triangle => {
            AnyReference::Triangle(Triangle::new(offset_m, amplitude_m, freq_hz).map_err(bad)?)
        }
        Shape::Sine => AnyReference::Sine(Sine::new(offset_m, amplitude_m, freq_hz).map_err(bad)?),
        Shape::Rounded => AnyReference::Rounded(
            RoundedTriangle::new(offset_m, amplitude_m, freq_hz, ROUNDING).map_err(bad)?,
        ),
    })
}
