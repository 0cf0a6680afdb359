//! Controllers: one file per controller, one registry.
//!
//! Each controller's file holds its parameter section, how it is built for a stage, its linear
//! feedback `K(z)` when it has one (margins, tuning feasibility), its tuning knobs and its
//! labels, behind [`ControllerSpec`]. [`ControllerKind::ALL`] is the registry: command-line
//! values, table columns, report rows, tuning and tests are generated from it, and every match
//! over the kind is exhaustive, so a new variant is a compile error exactly where something
//! must be written.
//!
//! [`LoopBuilder`] pairs a controller with the plant it runs on ([`ClosedLoop`]).
//!
//! # Adding a controller
//! Six files, each omission a compile error or a named test failure: the recipe is
//! `docs/design/adding-a-controller.md`. Here: the variant of [`ControllerKind`], its place in
//! [`ControllerKind::ALL`], its [`ControllerKind::spec`] arm and its section in [`Params`];
//! its file implements every [`ControllerSpec`] method.

mod closed_loop;
mod design_source;
pub mod fotsmc;
pub mod irc;
pub mod lsmc;
pub mod notch_pid;
mod params;
pub mod pid;
pub mod ppfi;
pub mod scaling;
pub mod smc;

pub use crate::sim::reference::{MAX_PERIODS, ReferenceConfig};
pub use closed_loop::{ClosedLoop, LoopBuilder, NO_SOURCE, Setup};
pub use design_source::DesignSource;
pub use params::DEFAULT_PARAMETERS_TOML;

use crate::error::{Error, Result};
use crate::lti::StateSpace;
use crate::stage::StageConfig;
pub use nanoservo_core::AnyController;
use nanoservo_core::OutputLimits;
use serde::{Deserialize, Serialize};

/// All controller and experiment parameters: one section per controller (defined in its
/// file), the shared sliding-mode choices and the reference protocol; loaded and validated
/// by the functions of `params.rs`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// The proposed controller, section 5.1.
    pub proposed: fotsmc::ProposedConfig,
    /// PID benchmark, section 5.3.
    pub pid: pid::PidConfig,
    /// PPF+I benchmark, section 5.3.
    pub ppf_i: ppfi::PpfIConfig,
    /// Linear SMC benchmark, section 5.3.
    pub lsmc: lsmc::LsmcConfig,
    /// Notch-PID, beyond the paper: the PID followed by notches placed on the stage's modes.
    pub notch_pid: notch_pid::NotchPidConfig,
    /// IRC with integral tracking, beyond the paper: the literature's damping baseline.
    pub irc: irc::IrcConfig,
    /// Reference and measurement window.
    pub reference: ReferenceConfig,
    /// Choices for the sliding-mode controllers that the paper leaves open.
    pub smc: smc::SmcConfig,
}

/// How the sliding-mode controllers sense (the linear controllers see only the position
/// either way).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SensingMode {
    /// True derivative states of the design model, which is simulated as the plant.
    Ideal,
    /// Sampled position only (observer).
    Measured,
}

impl SensingMode {
    /// Both, measured (the default) first.
    pub const ALL: [SensingMode; 2] = [SensingMode::Measured, SensingMode::Ideal];

    /// Name as in JSON.
    pub fn name(self) -> &'static str {
        match self {
            SensingMode::Ideal => "ideal",
            SensingMode::Measured => "measured",
        }
    }
}

/// What a controller's design sees.
#[derive(Clone, Copy, Debug)]
pub struct DesignContext<'a> {
    /// Parameters (every section).
    pub params: &'a Params,
    /// The stage designed for, with the timing the loop runs at.
    pub stage: &'a StageConfig,
    /// Sensing mode.
    pub sensing: SensingMode,
}

/// A controller built for a loop.
#[derive(Clone, Debug)]
pub struct Built {
    /// The controller, at rest.
    pub controller: AnyController,
    /// Design order (sliding-mode controllers).
    pub order: Option<usize>,
    /// What the design used (sliding-mode controllers).
    pub design: Option<smc::DesignSummary>,
}

/// One tunable parameter: a dotted name, how to read and write it, and its search range as
/// factors of its starting value (searched on a log scale).
#[derive(Clone, Copy)]
pub struct Knob {
    /// Dotted name in the parameter file.
    pub name: &'static str,
    /// Read it.
    pub get: fn(&Params) -> f64,
    /// Write it.
    pub set: fn(&mut Params, f64),
    /// Search range as factors of the starting value.
    pub factors: (f64, f64),
}

/// `knob!("pid.kp", pid.kp, (0.25, 4.0))`: the knob of the field at that path of [`Params`],
/// searched over those factors of its start.
macro_rules! knob {
    ($name:expr, $($field:ident).+, $factors:expr) => {
        $crate::control::Knob {
            name: $name,
            get: |p| p.$($field).+,
            set: |p, v| p.$($field).+ = v,
            factors: $factors,
        }
    };
}
pub(crate) use knob;

impl std::fmt::Debug for Knob {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Knob({}, {:?})", self.name, self.factors)
    }
}

/// What a controller is called and where it belongs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ControllerInfo {
    /// Name on the command line and in JSON (`pid`, `notch-pid`).
    pub name: &'static str,
    /// Label in tables, figures and the report (`PID`).
    pub label: &'static str,
    /// One line saying what it is.
    pub summary: &'static str,
    /// Its column in the paper's Table 1 (`data/paper_table1.csv`); `None`: beyond the paper.
    pub paper_column: Option<&'static str>,
    /// Sliding-mode controllers have a design order and use the `[smc]` choices.
    pub sliding_mode: bool,
    /// Most instructions of one mean control step on the Cortex-M7 (QEMU's count, the
    /// control law from sensor reading to command), under measured and ideal sensing: the
    /// budget `scripts/qemu-m7.sh` enforces, so that a change that makes the law costlier on
    /// the target is noticed.
    pub m7_instructions_per_step: [u32; 2],
}

/// What every controller provides, implemented once per controller file.
pub trait ControllerSpec: Sync {
    /// Its names and family.
    fn info(&self) -> &'static ControllerInfo;
    /// Build it for a stage and sensing mode.
    ///
    /// # Errors
    /// A parameter the core refuses, or a design that cannot be made for this stage.
    fn build(&self, ctx: &DesignContext<'_>) -> Result<Built>;
    /// Its linear feedback `K(z)` from sensor volts to command volts (`u = -K y + ...`), if it
    /// is linear: the loop's margins and the tuning's stability check use it.
    ///
    /// # Errors
    /// As [`ControllerSpec::build`].
    fn feedback(&self, params: &Params, stage: &StageConfig) -> Result<Option<StateSpace>>;
    /// What `tune` searches.
    fn knobs(&self) -> Vec<Knob>;
    /// Its section of `params` range-checked field by field (at load, whichever controller
    /// runs); `file` names the parameters in errors.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the file, the dotted field and the value.
    fn validate(&self, params: &Params, file: &str) -> Result<()>;
    /// Its section against the stage that runs (what depends on the sampling rate and the
    /// stage, e.g. a corner below Nyquist), whichever controller runs.
    ///
    /// # Errors
    /// [`Error::Param`] naming the section.
    fn check_against(&self, params: &Params, stage: &StageConfig) -> Result<()>;
    /// Its section (the paper's, for the reference stage) scaled for a stage that differs
    /// from the reference by `scale` (see [`scaling`]); `stage` is that stage. The shared
    /// `[smc]` section is scaled once by its owner, [`smc::scale`], not here.
    fn scale(&self, params: &mut Params, scale: &scaling::StageScale, stage: &StageConfig);
    /// Back-off step `step` (from 1) of its parameters, until its loop holds on a new stage
    /// (`tune::starting_params`); returns the rule, for the notes (`gains x 0.7`).
    fn back_off(&self, params: &mut Params, step: usize) -> String;
    /// Warnings about a parameter set on a stage that is valid but questionable (printed by the
    /// commands and listed in their `--json` `warnings`).
    fn warnings(&self, params: &Params, stage: &StageConfig) -> Vec<String>;
}

/// The controllers, in Table 1 order, then those beyond the paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ControllerKind {
    /// PID, section 5.3.
    Pid,
    /// PPF damping + integral tracking, section 5.3.
    Ppfi,
    /// Linear sliding-mode control with equivalent and switching action, section 5.3.
    Lsmc,
    /// The paper's fractional-order fast terminal sliding-mode controller.
    Fotsmc,
    /// The PID followed by notch filters on the stage's modes (beyond the paper).
    NotchPid,
    /// Integral resonant control with integral tracking (beyond the paper).
    Irc,
}

impl ControllerKind {
    /// The registry: every controller, Table 1's first, then those beyond the paper.
    pub const ALL: [ControllerKind; 6] = [
        ControllerKind::Pid,
        ControllerKind::Ppfi,
        ControllerKind::Lsmc,
        ControllerKind::Fotsmc,
        ControllerKind::NotchPid,
        ControllerKind::Irc,
    ];

    /// Its specification.
    pub fn spec(self) -> &'static dyn ControllerSpec {
        match self {
            ControllerKind::Pid => &pid::PID,
            ControllerKind::Ppfi => &ppfi::PPFI,
            ControllerKind::Lsmc => &lsmc::LSMC,
            ControllerKind::Fotsmc => &fotsmc::FOTSMC,
            ControllerKind::NotchPid => &notch_pid::NOTCH_PID,
            ControllerKind::Irc => &irc::IRC,
        }
    }

    /// Name as used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        self.spec().info().name
    }

    /// Label in tables and figures.
    pub fn label(self) -> &'static str {
        self.spec().info().label
    }

    /// The kind named `name` (as [`ControllerKind::name`] gives it).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Sliding-mode controllers (they have a design order).
    pub fn is_sliding_mode(self) -> bool {
        self.spec().info().sliding_mode
    }

    /// In the paper's Table 1.
    pub fn in_paper(self) -> bool {
        self.spec().info().paper_column.is_some()
    }
}

impl serde::Serialize for ControllerKind {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// Command limits for a stage: the amplifier's linear input range inside the DAC range.
///
/// # Errors
/// The range is empty.
pub fn output_limits(stage: &StageConfig) -> Result<OutputLimits> {
    let (lo, hi) = stage.command_range();
    OutputLimits::new(lo, hi).map_err(param_err("command limits"))
}

/// Maps a core parameter error to [`Error::Param`] with `context`.
pub(crate) fn param_err(context: &str) -> impl Fn(nanoservo_core::ParamError) -> Error + '_ {
    move |source| Error::Param {
        context: context.to_string(),
        source,
    }
}
