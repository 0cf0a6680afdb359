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
    /// Cost evaluations of a tuning run.
    TuneBudget,
    /// Cost evaluations of each tuning inside the reproduction.
    ReproduceTuneBudget,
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
            Setting::DesignOrder => "design order",
            Setting::TuneFrequencies => "tuning frequencies",
            Setting::TuneBudget => "tuning budget",
            Setting::ReproduceTuneBudget => "tuning budget of the reproduction",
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
