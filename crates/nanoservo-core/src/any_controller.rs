//! [`AnyController`]: any of the core's controllers, by value (no allocation, static
//! dispatch inside). What the simulator runs, what an export file holds, what the firmware
//! and the C ABI step.

use crate::controller::{Controller, Fault, OperatingPoint, OutputLimits, StepInput};
use crate::linear::{Irc, NotchPid, Pid, PpfI};
use crate::smc::{Fotsmc, Lsmc};

/// Any controller, by value.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)]
pub enum AnyController {
    /// PID
    Pid(Pid),
    /// PPF+I
    PpfI(PpfI),
    /// LSMC
    Lsmc(Lsmc),
    /// proposed
    Fotsmc(Fotsmc),
    /// notch-PID
    NotchPid(NotchPid),
    /// IRC with integral tracking
    Irc(Irc),
}

/// Which controller an [`AnyController`] holds: its tag in the export image
/// ([`crate::deploy`]), whose reader matches it exhaustively.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// PID
    Pid,
    /// PPF+I
    PpfI,
    /// LSMC
    Lsmc,
    /// proposed
    Fotsmc,
    /// notch-PID
    NotchPid,
    /// IRC with integral tracking
    Irc,
}

impl Kind {
    /// Every kind (the image tests round-trip each one, so a kind missing here fails them).
    pub const ALL: [Kind; 6] = [
        Kind::Pid,
        Kind::PpfI,
        Kind::Lsmc,
        Kind::Fotsmc,
        Kind::NotchPid,
        Kind::Irc,
    ];

    /// Its tag in the export image (never reused: an image names its controller by it).
    ///
    /// ```
    /// use nanoservo_core::any_controller::Kind;
    /// assert_eq!(Kind::Fotsmc.tag(), 4);
    /// assert_eq!(Kind::from_tag(4), Some(Kind::Fotsmc));
    /// assert_eq!(Kind::from_tag(0), None);
    /// ```
    pub const fn tag(self) -> u8 {
        match self {
            Kind::Pid => 1,
            Kind::PpfI => 2,
            Kind::Lsmc => 3,
            Kind::Fotsmc => 4,
            Kind::NotchPid => 5,
            Kind::Irc => 6,
        }
    }

    /// The kind of an image's tag, if any.
    pub fn from_tag(tag: u8) -> Option<Kind> {
        Kind::ALL.into_iter().find(|k| k.tag() == tag)
    }
}

impl AnyController {
    /// Which controller it is.
    pub fn kind(&self) -> Kind {
        match self {
            AnyController::Pid(_) => Kind::Pid,
            AnyController::PpfI(_) => Kind::PpfI,
            AnyController::Lsmc(_) => Kind::Lsmc,
            AnyController::Fotsmc(_) => Kind::Fotsmc,
            AnyController::NotchPid(_) => Kind::NotchPid,
            AnyController::Irc(_) => Kind::Irc,
        }
    }

    /// Sample period the controller was discretised at (s).
    pub fn sample_period_s(&self) -> f64 {
        match self {
            AnyController::Pid(c) => c.params().sample_period_s(),
            AnyController::PpfI(c) => c.params().sample_period_s(),
            AnyController::Lsmc(c) => c.core().params().design().sample_period_s(),
            AnyController::Fotsmc(c) => c.core().params().design().sample_period_s(),
            AnyController::NotchPid(c) => c.params().pid().sample_period_s(),
            AnyController::Irc(c) => c.params().sample_period_s(),
        }
    }

    /// Command limits (V).
    pub fn limits(&self) -> OutputLimits {
        match self {
            AnyController::Pid(c) => c.params().limits(),
            AnyController::PpfI(c) => c.params().limits(),
            AnyController::Lsmc(c) => c.core().params().limits(),
            AnyController::Fotsmc(c) => c.core().params().limits(),
            AnyController::NotchPid(c) => c.params().pid().limits(),
            AnyController::Irc(c) => c.params().limits(),
        }
    }

    /// The sensor sensitivity (V/m) the linear controllers scale their error with; `None`
    /// for the sliding-mode controllers, which work in position units.
    pub fn sensor_v_per_m(&self) -> Option<f64> {
        match self {
            AnyController::Pid(c) => Some(c.params().sensor_v_per_m()),
            AnyController::PpfI(c) => Some(c.params().sensor_v_per_m()),
            AnyController::NotchPid(c) => Some(c.params().pid().sensor_v_per_m()),
            AnyController::Irc(c) => Some(c.params().sensor_v_per_m()),
            AnyController::Lsmc(_) | AnyController::Fotsmc(_) => None,
        }
    }

    /// Highest derivative `y^(n)` of the position the controller needs from the loop
    /// (`StepInput::derivatives`, ideal sensing), or `None` if it needs only the position.
    pub fn derivative_order(&self) -> Option<usize> {
        let core = match self {
            AnyController::Lsmc(c) => c.core(),
            AnyController::Fotsmc(c) => c.core(),
            _ => return None,
        };
        matches!(core.params().sensing(), crate::smc::Sensing::Ideal)
            .then(|| core.params().design().order())
    }
}

impl Controller for AnyController {
    fn step(&mut self, input: &StepInput<'_>) -> f64 {
        match self {
            AnyController::Pid(c) => c.step(input),
            AnyController::PpfI(c) => c.step(input),
            AnyController::Lsmc(c) => c.step(input),
            AnyController::Fotsmc(c) => c.step(input),
            AnyController::NotchPid(c) => c.step(input),
            AnyController::Irc(c) => c.step(input),
        }
    }
    fn reset(&mut self, op: OperatingPoint) -> Result<(), Fault> {
        match self {
            AnyController::Pid(c) => c.reset(op),
            AnyController::PpfI(c) => c.reset(op),
            AnyController::Lsmc(c) => c.reset(op),
            AnyController::Fotsmc(c) => c.reset(op),
            AnyController::NotchPid(c) => c.reset(op),
            AnyController::Irc(c) => c.reset(op),
        }
    }
    fn fault(&self) -> Option<Fault> {
        match self {
            AnyController::Pid(c) => c.fault(),
            AnyController::PpfI(c) => c.fault(),
            AnyController::Lsmc(c) => c.fault(),
            AnyController::Fotsmc(c) => c.fault(),
            AnyController::NotchPid(c) => c.fault(),
            AnyController::Irc(c) => c.fault(),
        }
    }
    fn last_step_fault(&self) -> Option<Fault> {
        match self {
            AnyController::Pid(c) => c.last_step_fault(),
            AnyController::PpfI(c) => c.last_step_fault(),
            AnyController::Lsmc(c) => c.last_step_fault(),
            AnyController::Fotsmc(c) => c.last_step_fault(),
            AnyController::NotchPid(c) => c.last_step_fault(),
            AnyController::Irc(c) => c.last_step_fault(),
        }
    }
}
