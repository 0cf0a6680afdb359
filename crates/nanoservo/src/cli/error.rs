//! The CLI's errors: the library's, with each refused setting named by the flag that sets it,
//! and the CLI's own checks of its flags.

use nanoservo::{Error, Setting};
use std::fmt;

/// An error of a subcommand.
#[derive(Debug)]
pub enum CliError {
    /// From the library.
    Lib(Error),
    /// A flag's value, refused by the CLI itself.
    Flag {
        /// The flag (`--freq`).
        flag: &'static str,
        /// Its value as given.
        value: String,
        /// What it must satisfy.
        reason: String,
    },
}

/// A subcommand's result.
pub type CliResult<T = ()> = std::result::Result<T, CliError>;

impl From<Error> for CliError {
    fn from(e: Error) -> Self {
        CliError::Lib(e)
    }
}

/// The flag that sets `s` (`None`: no flag sets it, the library chose it).
pub fn flag(s: Setting) -> Option<&'static str> {
    Some(match s {
        Setting::Controller => "--controller",
        Setting::ReferenceFrequency => "--freq",
        Setting::ReferenceAmplitude => "--amplitude",
        Setting::Reference => "--freq/--amplitude",
        Setting::MeasurePeriods => "--params",
        Setting::Mode1Shift => "--mode1-shift",
        Setting::Sensing => "--sensing",
        Setting::DesignModel => "--design-model",
        Setting::Hysteresis => "--hysteresis",
        Setting::DesignOrder => "--params",
        Setting::TuneFrequencies => "--freq",
        Setting::TuneBudget => "--budget",
        Setting::ReproduceTuneBudget => "--tune-budget",
        Setting::TuneStart => "--params",
        Setting::DeltaBar => "--delta-bar",
        Setting::ModelPoles => "--poles",
        Setting::ModelZeros => "--zeros",
        Setting::BandLow => "--fmin",
        Setting::BandHigh => "--fmax",
        Setting::Duration => "--duration",
        Setting::ExcitationAmplitude => "--amplitude",
        Setting::CyclePeriod => "--period",
        Setting::CycleLevels => "--levels",
        Setting::EnsembleSamples => "--samples",
        Setting::EnsembleSpread => "--spread",
        Setting::EnsembleExtraDelay => "--extra-delay",
        Setting::RobustSamples => "--robust",
        Setting::SegmentLength => return None,
        Setting::VectorSteps => "--steps",
        Setting::LearnIterations => "--iterations",
        Setting::LearnGain => "--learn-gain",
        Setting::QBandwidth => "--q-bandwidth",
        Setting::LearnPeriod => "--freq",
    })
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Lib(Error::Argument {
                setting,
                value,
                reason,
            }) => match flag(*setting) {
                Some(fl) => write!(f, "invalid {fl} {value} ({setting}): {reason}"),
                None => write!(f, "invalid {setting} {value}: {reason}"),
            },
            CliError::Lib(e) => write!(f, "{e}"),
            CliError::Flag {
                flag,
                value,
                reason,
            } => write!(f, "invalid {flag} {value}: {reason}"),
        }
    }
}
