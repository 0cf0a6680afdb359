//! A feedback controller with a learned feedforward added to its command, composed outside
//! it: the controller is stepped exactly as without learning.

use super::MAX_PERIOD;
use super::learner::{Learner, LearnerParams};
use crate::controller::{
    Controller, Fault, FaultLatch, OperatingPoint, OutputLimits, StepInput, position_input,
};

/// `u = clamp(C(input) + f)`, `f` from a [`Learner`] fed with `e = y - y_d`.
///
/// Fault contract: a fault of the controller or of the learner latches; the command is then
/// held and neither the controller nor the learner is stepped again until
/// [`Controller::reset`] (a learning loop that saw a bad sample must not learn from it, and a
/// held controller must not be taught around). The step that faults leaves the learner's
/// state untouched (its update is proposed first and committed only after the controller's
/// step succeeded) and the controller keeps its own contract.
#[derive(Clone, Debug)]
pub struct Learned<C, const CAP: usize = MAX_PERIOD> {
    controller: C,
    learner: Learner<CAP>,
    limits: OutputLimits,
    latch: FaultLatch,
    last_u: f64,
}

impl<C: Controller, const CAP: usize> Learned<C, CAP> {
    /// `controller` (at rest) with a learner of parameters `p`, the sum clamped to `limits`
    /// (the actuator's command range).
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::learn::{Fir, LearnForm, Learned, LearnerParams};
    /// use nanoservo_core::linear::{Pid, PidParams};
    /// use nanoservo_core::{Controller, OperatingPoint, OutputLimits, StepInput};
    ///
    /// // a P controller (0.2 sensor V of error: 0.3 V) and P-type learning (1e5 V/m, period 4)
    /// let limits = OutputLimits::new(-100.0, 100.0)?;
    /// let pid = Pid::new(PidParams::new(1.5, 0.0, 0.0, 5000.0, 5e-5, 2e5, limits)?);
    /// let l = Fir::<8>::p_type(1e5, 0)?;
    /// let ilc = LearnForm::Ilc { iterations: 0 };
    /// let p = LearnerParams::<8>::new(4, 0, ilc, Fir::identity(), &l, 1.0)?;
    /// let mut c = Learned::new(pid, p, limits);
    /// assert_eq!(c.reset(OperatingPoint { y: 0.0, u: 0.0 }), Ok(()));
    /// let r = [1e-6]; // e = y - r = -1 µm
    /// let u: Vec<f64> = (0..8).map(|_| c.step(&StepInput::new(&r, 0.0))).collect();
    /// // trial 0 is the controller's command alone; trial 1 adds f = -1e5 e = 0.1 V
    /// assert!(u[..4].iter().all(|&u| (u - 0.3).abs() < 1e-12), "{u:?}");
    /// assert!(u[4..].iter().all(|&u| (u - 0.4).abs() < 1e-12), "{u:?}");
    /// # Ok::<(), nanoservo_core::ParamError>(())
    /// ```
    pub fn new(controller: C, p: LearnerParams<CAP>, limits: OutputLimits) -> Self {
        Self {
            controller,
            learner: Learner::new(p),
            limits,
            latch: FaultLatch::new(limits.clamp(0.0)),
            last_u: limits.clamp(0.0),
        }
    }

    /// The feedback controller.
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// The limits of the command (V).
    pub fn limits(&self) -> OutputLimits {
        self.limits
    }

    /// The last command (V).
    pub fn command(&self) -> f64 {
        self.last_u
    }

    /// The learner (its iteration and the last period's statistics).
    pub fn learner(&self) -> &Learner<CAP> {
        &self.learner
    }
}

impl<C: Controller, const CAP: usize> Controller for Learned<C, CAP> {
    fn step(&mut self, input: &StepInput<'_>) -> f64 {
        if let Some(f) = self.latch.fault() {
            return self.latch.trip(f);
        }
        let Some((r, y)) = position_input(input) else {
            return self.latch.trip(Fault::BadInput);
        };
        let e = y - r; // eq. (16)
        let f = match self.learner.propose(e) {
            Ok(f) => f,
            Err(fault) => return self.latch.trip(fault),
        };
        let u_c = self.controller.step(input);
        if let Some(fault) = self.controller.last_step_fault() {
            return self.latch.trip(fault);
        }
        self.learner.commit(e, f);
        self.last_u = self.latch.pass(self.limits.clamp(u_c + f));
        self.last_u
    }

    fn reset(&mut self, op: OperatingPoint) -> Result<(), Fault> {
        if let Err(f) = self.controller.reset(op) {
            // the controller refused the operating point and kept its state; so does the
            // learner, and the refusal latches
            self.latch.trip(f);
            return Err(f);
        }
        self.learner.reset();
        self.last_u = self.limits.clamp(op.u);
        self.latch = FaultLatch::new(self.last_u);
        Ok(())
    }

    fn fault(&self) -> Option<Fault> {
        self.latch.fault()
    }

    fn last_step_fault(&self) -> Option<Fault> {
        self.latch.last_step_fault()
    }
}
