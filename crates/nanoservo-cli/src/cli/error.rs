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
    /// Standard output could not be written (a full disk, a closed file): the output is lost.
    Output(std::io::Error),
    /// Standard output is a pipe its reader closed (`| head`): stop quietly.
    BrokenPipe,
}

impl CliError {
    /// The exit status (the README's "Guarantees"): 3 when the input was valid but the run
    /// itself failed (the loop diverged, no feasible tuning or fit) or a record or model cannot
    /// be used (the message says what to record instead), 141 for a closed pipe, 1 otherwise.
    pub fn exit_status(&self) -> i32 {
        match self {
            CliError::Lib(
                Error::Diverged { .. } | Error::NoSolution(_) | Error::Unusable { .. },
            ) => 3,
            CliError::BrokenPipe => 141,
            _ => 1,
        }
    }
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
        Setting::EnsembleFrequencies => "--freq",
        Setting::TuneBudget => "--budget",
        Setting::ReproduceTuneBudget => "--tune-budget",
        Setting::Retune => "`cargo run --release -- reproduce --retune`",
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
        Setting::RecordColumns => "--columns",
        Setting::TimeScale => "--time-scale",
        Setting::CommandScale => "--u-scale",
        Setting::OutputScale => "--y-scale",
        Setting::SampleRate => "--sample-rate",
        Setting::RecordDelay => "--delay-samples",
        Setting::AmpGain => "--amp-gain",
        Setting::AmpRange => "--amp-range",
        Setting::SensorSensitivity => "--sensor-v-per-um",
        Setting::SensorNoise => "--sensor-noise-nm",
        Setting::Bias => "--bias-v",
        Setting::DacBits => "--dac-bits",
        Setting::DacRange => "--dac-range",
        Setting::AdcBits => "--adc-bits",
        Setting::AdcRange => "--adc-range",
        Setting::LoopDelay => "--loop-delay",
        Setting::DesignStage => "--design-from",
        Setting::VectorSteps => "--steps",
        Setting::LearnIterations => "--iterations",
        Setting::LearnGain => "--learn-gain",
        Setting::QBandwidth => "--q-bandwidth",
        Setting::LearnPeriod => "--freq",
    })
}

fn self_lib(e: &CliError) -> String {
    match e {
        CliError::Lib(l) => l.to_string(),
        _ => String::new(),
    }
}

/// The library names settings in words inside its messages (`(record columns)`); the command
/// line names them by their flags.
pub fn with_flags(message: &str) -> String {
    let mut m = message.to_string();
    for s in Setting::ALL {
        if let Some(fl) = flag(s) {
            m = m.replace(&format!("({s})"), &format!("({fl})"));
        }
    }
    m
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
            CliError::Lib(Error::RecordUnits {
                file,
                column,
                message,
                fix,
                suggestion,
            }) => match flag(*fix) {
                Some(fl) => write!(
                    f,
                    "{file}: column `{column}`: {message}; likely fix: {fl} {suggestion}"
                ),
                None => write!(f, "{}", self_lib(self)),
            },
            CliError::Lib(e) => write!(f, "{}", with_flags(&e.to_string())),
            CliError::Flag {
                flag,
                value,
                reason,
            } => write!(f, "invalid {flag} {value}: {reason}"),
            CliError::Output(e) => write!(
                f,
                "cannot write the output (standard output): {e}; nothing written is complete"
            ),
            CliError::BrokenPipe => write!(f, "the output pipe was closed"),
        }
    }
}
