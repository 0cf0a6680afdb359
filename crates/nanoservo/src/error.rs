//! Errors of the std library and the CLI. Every message names what is wrong (file, field,
//! value) so that the user can fix it; the CLI prints it and exits non-zero.

use std::path::PathBuf;

/// Library error.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read, written or created.
    #[error("cannot {action} {path}: {source}")]
    Io {
        /// `read`, `write` or `create`
        action: &'static str,
        /// the file
        path: PathBuf,
        /// why
        source: std::io::Error,
    },
    /// A configuration file is malformed (syntax, missing or mistyped field).
    #[error("{file}: {message}")]
    Parse {
        /// the file (or "embedded ...")
        file: String,
        /// parser message, naming the field
        message: String,
    },
    /// A configuration value is out of its admissible range.
    #[error("{file}: `{field}` = {value}: {reason}")]
    Invalid {
        /// the file (or "embedded ...")
        file: String,
        /// dotted field path
        field: String,
        /// offending value
        value: String,
        /// what it must satisfy
        reason: String,
    },
    /// A data record (CSV of `t,u,y`) is malformed or unusable.
    #[error("{file}{}: {message}", line.map(|l| format!(", line {l}")).unwrap_or_default())]
    Record {
        /// the file
        file: String,
        /// 1-based line number, when one line is at fault
        line: Option<usize>,
        /// what is wrong, naming the column
        message: String,
    },
    /// A setting given by the caller (a run, an experiment, a design or tuning request) is
    /// invalid. The library names the setting in words; the CLI maps it to its flag.
    #[error("invalid {setting} {value}: {reason}")]
    Argument {
        /// which setting
        setting: Setting,
        /// offending value
        value: String,
        /// what it must satisfy
        reason: String,
    },
    /// A controller parameter set was rejected by the core.
    #[error("{context}: {source}")]
    Param {
        /// which controller / element
        context: String,
        /// the core's typed error
        source: nanoservo_core::ParamError,
    },
    /// An LTI construction failed.
    #[error("{context}: {source}")]
    Lti {
        /// which model
        context: String,
        /// why
        source: crate::lti::LtiError,
    },
    /// The closed loop diverged or produced a non-finite value.
    #[error("simulation failed at t = {t_s:.6} s: {reason}")]
    Diverged {
        /// time of detection (s)
        t_s: f64,
        /// what was detected
        reason: String,
    },
    /// A search (tuning, fitting) found nothing acceptable.
    #[error("{0}")]
    NoSolution(String),
    /// A record's column cannot be in the units it was read in (a sample rate no loop has,
    /// an output beyond any converter's range): the likely fix is a scale setting.
    #[error("{file}: column `{column}`: {message}; likely fix: {fix} {suggestion}")]
    RecordUnits {
        /// the file
        file: String,
        /// the column's header name
        column: String,
        /// what cannot be right
        message: String,
        /// the setting that would fix it
        fix: Setting,
        /// its likely value, in words
        suggestion: String,
    },
    /// A record (or the model fitted to it) cannot be used: what is wrong and what to record
    /// instead. The command line exits with status 3.
    #[error("{file}: cannot be used: {}. Record instead: {advice}", reasons.join("; "))]
    Unusable {
        /// the record
        file: String,
        /// every finding that makes it unusable
        reasons: Vec<String>,
        /// what to record instead
        advice: String,
    },
    /// An export image was refused (or a loop could not be deployed).
    #[error("{origin}: {source}")]
    Image {
        /// The file, or the controller being exported.
        origin: String,
        /// Why.
        source: nanoservo_core::deploy::LoadError,
    },
}

/// A setting the library can refuse, named in words (the command line maps each to its flag;
/// the library never knows flag names).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Setting {
    /// Which controller.
    Controller,
    /// Frequency of the tracked reference (Hz).
    ReferenceFrequency,
    /// Peak amplitude of the tracked reference.
    ReferenceAmplitude,
    /// The reference generator as a whole (frequency and amplitude together).
    Reference,
    /// Periods in the metrics window (`reference.measure_periods` of the parameters).
    MeasurePeriods,
    /// First-mode frequency and damping change (%).
    Mode1Shift,
    /// Sensing mode of the sliding-mode controllers.
    Sensing,
    /// Identified linear model to design from.
    DesignModel,
    /// Identified hysteresis element to design from.
    Hysteresis,
    /// Design order of a sliding-mode controller.
    DesignOrder,
    /// Frequencies a tuning run scores on.
    TuneFrequencies,
    /// Frequencies an ensemble runs at.
    EnsembleFrequencies,
    /// Cost evaluations of a tuning run.
    TuneBudget,
    /// Cost evaluations of each tuning inside the reproduction.
    ReproduceTuneBudget,
    /// Recomputing the shipped results (the reproduction's retuning).
    Retune,
    /// The parameter set a tuning run starts from.
    TuneStart,
    /// The TDE error bound `Δ̄` of eq. (15).
    DeltaBar,
    /// Number of poles of a fitted model.
    ModelPoles,
    /// Number of zeros of a fitted model.
    ModelZeros,
    /// Lower edge of a frequency band (Hz).
    BandLow,
    /// Upper edge of a frequency band (Hz).
    BandHigh,
    /// Duration of an experiment (s).
    Duration,
    /// Excitation amplitude of an experiment (V).
    ExcitationAmplitude,
    /// Period of a quasi-static cycle (s).
    CyclePeriod,
    /// Amplitude levels of a quasi-static cycle.
    CycleLevels,
    /// Segment length of a spectral estimate.
    SegmentLength,
    /// Which columns of a record are time, command and output.
    RecordColumns,
    /// Seconds per unit of a record's time column.
    TimeScale,
    /// Volts per unit of a record's command column.
    CommandScale,
    /// Volts per unit of a record's output column.
    OutputScale,
    /// Sample rate of a record without a time column (Hz).
    SampleRate,
    /// Samples of delay between a record's command column and the DAC.
    RecordDelay,
    /// A twin's amplifier gain (V/V).
    AmpGain,
    /// A twin's amplifier output range (V).
    AmpRange,
    /// A twin's sensor sensitivity (V/µm).
    SensorSensitivity,
    /// A twin's sensor noise (nm RMS).
    SensorNoise,
    /// A twin's operating point (V at the amplifier input).
    Bias,
    /// A twin's DAC resolution (bits).
    DacBits,
    /// A twin's DAC range (V).
    DacRange,
    /// A twin's ADC resolution (bits).
    AdcBits,
    /// A twin's ADC range (V).
    AdcRange,
    /// A twin's loop delay (samples).
    LoopDelay,
    /// The stage the controllers are designed from.
    DesignStage,
    /// Samples of closed-loop vectors to export.
    VectorSteps,
    /// Stages drawn in an ensemble.
    EnsembleSamples,
    /// Spread of an ensemble's distributions (%).
    EnsembleSpread,
    /// Probability of one more sample of delay in an ensemble.
    EnsembleExtraDelay,
    /// Stages a robust tuning scores on.
    RobustSamples,
    /// Learning iterations before the metrics window.
    LearnIterations,
    /// Learning gain.
    LearnGain,
    /// Q-filter bandwidth of the learner.
    QBandwidth,
    /// The period a learner learns (the reference frequency at the loop rate).
    LearnPeriod,
}

impl Setting {
    /// Every setting.
    pub const ALL: [Setting; 52] = [
        Setting::ReferenceFrequency,
        Setting::ReferenceAmplitude,
        Setting::Reference,
        Setting::MeasurePeriods,
        Setting::Mode1Shift,
        Setting::Sensing,
        Setting::DesignModel,
        Setting::Hysteresis,
        Setting::DesignOrder,
        Setting::TuneFrequencies,
        Setting::EnsembleFrequencies,
        Setting::TuneBudget,
        Setting::ReproduceTuneBudget,
        Setting::Retune,
        Setting::TuneStart,
        Setting::DeltaBar,
        Setting::ModelPoles,
        Setting::ModelZeros,
        Setting::BandLow,
        Setting::BandHigh,
        Setting::Duration,
        Setting::ExcitationAmplitude,
        Setting::CyclePeriod,
        Setting::CycleLevels,
        Setting::SegmentLength,
        Setting::RecordColumns,
        Setting::TimeScale,
        Setting::CommandScale,
        Setting::OutputScale,
        Setting::SampleRate,
        Setting::RecordDelay,
        Setting::AmpGain,
        Setting::AmpRange,
        Setting::SensorSensitivity,
        Setting::SensorNoise,
        Setting::Bias,
        Setting::DacBits,
        Setting::DacRange,
        Setting::AdcBits,
        Setting::AdcRange,
        Setting::LoopDelay,
        Setting::DesignStage,
        Setting::Controller,
        Setting::VectorSteps,
        Setting::EnsembleSamples,
        Setting::EnsembleSpread,
        Setting::EnsembleExtraDelay,
        Setting::RobustSamples,
        Setting::LearnIterations,
        Setting::LearnGain,
        Setting::QBandwidth,
        Setting::LearnPeriod,
    ];
}

impl std::fmt::Display for Setting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Setting::Controller => "controller",
            Setting::ReferenceFrequency => "reference frequency",
            Setting::ReferenceAmplitude => "reference amplitude",
            Setting::Reference => "reference",
            Setting::MeasurePeriods => "metrics window (reference.measure_periods)",
            Setting::Mode1Shift => "first-mode shift",
            Setting::Sensing => "sensing mode",
            Setting::DesignModel => "identified design model",
            Setting::Hysteresis => "identified hysteresis element",
            Setting::DesignOrder => "design order, smc.measured_order",
            Setting::TuneFrequencies => "tuning frequencies",
            Setting::EnsembleFrequencies => "ensemble frequencies",
            Setting::TuneBudget => "tuning budget",
            Setting::ReproduceTuneBudget => "tuning budget of the reproduction",
            Setting::Retune => "the reproduction's retuning",
            Setting::TuneStart => "starting parameters",
            Setting::DeltaBar => "TDE error bound",
            Setting::ModelPoles => "number of poles",
            Setting::ModelZeros => "number of zeros",
            Setting::BandLow => "lower band edge",
            Setting::BandHigh => "upper band edge",
            Setting::Duration => "duration",
            Setting::ExcitationAmplitude => "excitation amplitude",
            Setting::CyclePeriod => "cycle period",
            Setting::CycleLevels => "cycle levels",
            Setting::SegmentLength => "segment length",
            Setting::RecordColumns => "record columns",
            Setting::TimeScale => "time scale (s per unit)",
            Setting::CommandScale => "command scale (V per unit)",
            Setting::OutputScale => "output scale (V per unit)",
            Setting::SampleRate => "sample rate",
            Setting::RecordDelay => "record delay (samples)",
            Setting::AmpGain => "amplifier gain",
            Setting::AmpRange => "amplifier output range",
            Setting::SensorSensitivity => "sensor sensitivity",
            Setting::SensorNoise => "sensor noise",
            Setting::Bias => "bias",
            Setting::DacBits => "DAC resolution",
            Setting::DacRange => "DAC range",
            Setting::AdcBits => "ADC resolution",
            Setting::AdcRange => "ADC range",
            Setting::LoopDelay => "loop delay",
            Setting::DesignStage => "design stage",
            Setting::VectorSteps => "number of vector samples",
            Setting::EnsembleSamples => "ensemble size",
            Setting::EnsembleSpread => "ensemble spread",
            Setting::EnsembleExtraDelay => "probability of one more sample of delay",
            Setting::RobustSamples => "stages of the robust tuning",
            Setting::LearnIterations => "learning iterations",
            Setting::LearnGain => "learning gain",
            Setting::QBandwidth => "Q-filter bandwidth",
            Setting::LearnPeriod => "learned period",
        })
    }
}

/// Library result.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A number for a message: plain when readable, in exponent form when tiny or huge (so that
/// `1e-300` does not print as three hundred zeros).
pub fn show(v: f64) -> String {
    nanoservo_core::error::Num(v).to_string()
}

/// A measured number for a message, to four significant digits (exponent form when tiny or
/// huge).
pub fn sig(v: f64) -> String {
    let a = v.abs();
    if !v.is_finite() || a == 0.0 {
        return v.to_string();
    }
    if !(1e-4..1e9).contains(&a) {
        return format!("{v:.3e}");
    }
    let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
    format!("{v:.decimals$}")
}

/// Names what a core constructor's [`ParamError`](nanoservo_core::ParamError) is about, as
/// [`Error::Param`]:
///
/// ```
/// use nanoservo::error::{Error, ParamContext};
/// use nanoservo_core::OutputLimits;
///
/// let e = OutputLimits::new(1.0, -1.0).param_context("command limits").unwrap_err();
/// assert!(matches!(e, Error::Param { ref context, .. } if context == "command limits"));
/// ```
pub trait ParamContext<T> {
    /// The error as [`Error::Param`] with `context` (the controller, element or section).
    ///
    /// # Errors
    /// The core's error, named.
    fn param_context(self, context: &str) -> Result<T>;
}

impl<T> ParamContext<T> for std::result::Result<T, nanoservo_core::ParamError> {
    fn param_context(self, context: &str) -> Result<T> {
        self.map_err(|source| Error::Param {
            context: context.to_string(),
            source,
        })
    }
}
