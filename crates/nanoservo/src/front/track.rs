//! One tracking run as `nanoservo track` makes it, for any front end (the CLI, the Python
//! package): the reference checked, the controller designed for the stage as configured and
//! run on the stage with its first mode shifted, optionally with a learned feedforward, and the
//! linearised loop's margins beside the metrics.
//!
//! ```
//! use nanoservo::control::{ControllerKind, Params};
//! use nanoservo::stage::StageConfig;
//! use nanoservo::front::track::{self, TrackSetup};
//!
//! let setup = TrackSetup::new(ControllerKind::Pid, 50.0);
//! let stage = StageConfig::reference();
//! let t = track::run(&setup, &Params::paper(), &stage, &stage)?;
//! assert!(t.outcome.metrics.rms_pct < t.outcome.metrics.max_pct);
//! assert!(t.margins.unwrap().iter().all(|m| m.stable()));
//! # Ok::<(), nanoservo::Error>(())
//! ```

use crate::analysis::{self, LoopReport};
use crate::control::smc::DesignSummary;
use crate::control::{ControllerKind, LoopBuilder, NO_SOURCE, Params, SensingMode};
use crate::error::{Error, Result, Setting};
use crate::learn::{self, LearnOutcome, LearnSpec};
use crate::sim::{RunOutcome, RunSpec, Shape};
use crate::stage::StageConfig;

/// What to track and how.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackSetup {
    /// Controller.
    pub controller: ControllerKind,
    /// Reference fundamental frequency (Hz).
    pub freq_hz: f64,
    /// Reference amplitude, peak (µm); `None`: the parameters'.
    pub amplitude_um: Option<f64>,
    /// Reference waveform.
    pub shape: Shape,
    /// First-mode frequency and damping change (%) of the simulated stage.
    pub mode1_shift_pct: f64,
    /// Sliding-mode sensing.
    pub sensing: SensingMode,
    /// Noise seed.
    pub seed: u64,
    /// Keep the time series ([`RunOutcome::trace`]).
    pub record: bool,
    /// A learned feedforward on top of the controller.
    pub learn: Option<LearnSpec>,
}

impl TrackSetup {
    /// `controller` tracking the triangle at `freq_hz`: the parameters' amplitude, no shift,
    /// measured sensing, seed 1, no time series, no learning (the CLI's defaults).
    pub fn new(controller: ControllerKind, freq_hz: f64) -> Self {
        Self {
            controller,
            freq_hz,
            amplitude_um: None,
            shape: Shape::Triangle,
            mode1_shift_pct: 0.0,
            sensing: SensingMode::Measured,
            seed: 1,
            record: false,
            learn: None,
        }
    }
}

/// A tracking run and what is known about it.
#[derive(Clone, Debug)]
pub struct Tracked {
    /// As asked.
    pub setup: TrackSetup,
    /// The run (warm-up and window from the parameters).
    pub spec: RunSpec,
    /// Reference amplitude, peak (µm).
    pub amplitude_um: f64,
    /// The outcome (after the last learning iteration when learning).
    pub outcome: RunOutcome,
    /// Design order of a sliding-mode controller.
    pub order: Option<usize>,
    /// What the sliding-mode design used.
    pub design_model: Option<DesignSummary>,
    /// Linearised loop at the three hysteresis slopes: the controller designed from the design
    /// stage on the simulated stage (measured sensing: the loop as deployed; `None` for ideal
    /// sensing or a nonlinear controller).
    pub margins: Option<[LoopReport; 3]>,
    /// The controller's warnings for these parameters and the design stage.
    pub warnings: Vec<String>,
    /// The learner's design and iterations.
    pub learned: Option<LearnOutcome>,
}

/// The paper's run of the reference at `freq_hz` with `amplitude_um` (µm; `None`: the
/// parameters'), warm-up and window from the parameters: the run and the amplitude.
///
/// # Errors
/// [`Error::Argument`] for a frequency or amplitude that is not finite and positive.
pub fn reference_run(
    freq_hz: f64,
    amplitude_um: Option<f64>,
    shape: Shape,
    params: &Params,
    seed: u64,
    record: bool,
) -> Result<(RunSpec, f64)> {
    if !(freq_hz.is_finite() && freq_hz > 0.0) {
        return Err(Error::Argument {
            setting: Setting::ReferenceFrequency,
            value: crate::error::show(freq_hz),
            reason: "must be a finite frequency > 0 Hz".into(),
        });
    }
    let amplitude_um = amplitude_um.unwrap_or(params.reference.amplitude_um);
    if !(amplitude_um.is_finite() && amplitude_um > 0.0) {
        return Err(Error::Argument {
            setting: Setting::ReferenceAmplitude,
            value: crate::error::show(amplitude_um),
            reason: "must be a finite amplitude > 0 um".into(),
        });
    }
    let spec = RunSpec {
        shape,
        freq_hz,
        amplitude_m: amplitude_um * 1e-6,
        warmup_periods: params.reference.warmup_periods,
        measure_periods: params.reference.measure_periods,
        seed,
        record,
    };
    Ok((spec, amplitude_um))
}

/// Track as `setup` says with `params`: the controller designed for `design` (the stage the
/// controllers are designed and tuned from: `plant` itself, another stage file or the twin of
/// identified models), run on `plant` with its first mode shifted.
///
/// # Errors
/// A bad reference or shift, a controller that cannot be built, a learner that cannot be
/// designed, a run that diverges.
pub fn run(
    setup: &TrackSetup,
    params: &Params,
    plant: &StageConfig,
    design: &StageConfig,
) -> Result<Tracked> {
    let (spec, amplitude_um) = reference_run(
        setup.freq_hz,
        setup.amplitude_um,
        setup.shape,
        params,
        setup.seed,
        setup.record,
    )?;
    let shifted = plant.with_mode1_shift(setup.mode1_shift_pct)?;
    // designed for the design stage (the stage as configured, unshifted, by default), run on
    // the shifted stage
    let lp = LoopBuilder::new(setup.controller, params, &shifted)
        .design_stage(design)
        .sensing(setup.sensing)
        .build()?;
    let learned = match &setup.learn {
        Some(ls) => Some(learn::run(
            setup.controller,
            params,
            &shifted,
            design,
            &NO_SOURCE,
            setup.sensing,
            &spec,
            ls,
        )?),
        None => None,
    };
    let outcome = match &learned {
        Some(l) => l.run.clone(),
        None => lp.run(&spec)?,
    };
    // the linearised loop: the controller designed from the design stage on the simulated
    // stage (measured sensing: the loop as deployed)
    let margins = match setup.sensing {
        SensingMode::Measured => {
            analysis::controller_margins_on(setup.controller, params, design, &shifted)?
        }
        SensingMode::Ideal => None,
    };
    Ok(Tracked {
        setup: setup.clone(),
        spec,
        amplitude_um,
        outcome,
        order: lp.order,
        design_model: lp.design,
        margins,
        warnings: setup.controller.spec().warnings(params, design),
        learned,
    })
}
