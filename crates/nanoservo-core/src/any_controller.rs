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

impl AnyController {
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
