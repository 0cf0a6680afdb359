//! What to identify: the model's orders, the band, the record's delay, the estimator; and
//! the checks of those settings against the record's sample rate.

use super::frf::Estimator;
use crate::error::{Error, Result, Setting};

/// Default pole-relocation iterations.
pub const DEFAULT_ITERATIONS: usize = 30;

/// The computational delay of the record, in samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DelaySpec {
    /// Known: `u_k` reaches the DAC at sample `k + d`.
    Samples(u32),
    /// Found from the data with the model's orders (the `structure` module): every delay
    /// `0..=max` is tried with every order, and the simplest model that fits is kept. A
    /// high-order `G` can trade samples of delay against its own lag (well-damped poles
    /// above the band, or a lead network), a low-order one cannot, so the parsimonious
    /// choice is the delay the data show.
    Auto {
        /// Largest delay tried.
        max: u32,
    },
}

/// What to identify.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearSettings {
    /// Poles `N`; `None`: chosen from the data (the `structure` module).
    pub poles: Option<usize>,
    /// Zeros `M < N`; `None`: chosen from the data.
    pub zeros: Option<usize>,
    /// Band (Hz).
    pub fmin_hz: f64,
    /// Band (Hz).
    pub fmax_hz: f64,
    /// Delay between the command column and the DAC.
    pub delay: DelaySpec,
    /// Vector-fitting iterations.
    pub iterations: usize,
    /// Frequency-response estimator.
    pub estimator: Estimator,
}

/// Highest model order `identify` fits.
pub(crate) const MAX_POLES: usize = 40;

/// Check orders and band against the record's sample rate; errors name the argument.
pub fn check_settings(s: &LinearSettings, sample_rate_hz: f64) -> Result<()> {
    let nyquist = 0.5 * sample_rate_hz;
    if s.poles == Some(0) {
        return Err(Error::Argument {
            setting: Setting::ModelPoles,
            value: "0".into(),
            reason: "need at least one pole".into(),
        });
    }
    if let Some(p) = s.poles.filter(|p| *p > MAX_POLES) {
        return Err(Error::Argument {
            setting: Setting::ModelPoles,
            value: p.to_string(),
            reason: format!("at most {MAX_POLES} (the fit is for stage models, not for filters)"),
        });
    }
    if let Some(z) = s.zeros {
        let bound = s.poles.unwrap_or(MAX_POLES);
        if z >= bound {
            return Err(Error::Argument {
                setting: Setting::ModelZeros,
                value: z.to_string(),
                reason: format!("must be fewer than the poles ({bound})"),
            });
        }
    }
    if !(s.fmin_hz.is_finite() && s.fmin_hz > 0.0 && s.fmin_hz < nyquist) {
        return Err(Error::Argument {
            setting: Setting::BandLow,
            value: crate::error::show(s.fmin_hz),
            reason: format!("must lie in (0, Nyquist = {nyquist} Hz)"),
        });
    }
    if !(s.fmax_hz.is_finite() && s.fmax_hz > 0.0 && s.fmax_hz < nyquist) {
        return Err(Error::Argument {
            setting: Setting::BandHigh,
            value: crate::error::show(s.fmax_hz),
            reason: format!("must lie in (0, Nyquist = {nyquist} Hz)"),
        });
    }
    if s.fmin_hz >= s.fmax_hz {
        return Err(Error::Argument {
            setting: Setting::BandLow,
            value: crate::error::show(s.fmin_hz),
            reason: format!("must be below the upper band edge ({} Hz)", s.fmax_hz),
        });
    }
    Ok(())
}
