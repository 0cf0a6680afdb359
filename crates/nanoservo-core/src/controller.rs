//! The interface between the loop and a controller.

use crate::error::{ParamError, finite};

/// What a controller receives each sample.
#[derive(Clone, Copy, Debug)]
pub struct StepInput<'a> {
    /// Reference: `reference[k]` is the k-th time derivative of `y_d` (m/s^k); `reference[0]`
    /// is the position. Controllers use as many entries as they need and get at least one.
    pub reference: &'a [f64],
    /// Measured position (m): the ADC reading through the nominal sensor sensitivity.
    pub y: f64,
    /// Reference (same layout) at the instant the command takes effect, `t + d T` with `d` the
    /// computational delay; controllers that compensate the delay use it.
    pub reference_ahead: Option<&'a [f64]>,
    /// True derivative states `y^(k)` (m/s^k, `k = 0..=n`), when the loop offers them ("ideal
    /// sensing"); `None` on hardware. `y^(n)` is taken with the command in force at the sample
    /// instant: with a computational delay, the one applied from the instant on; without, the
    /// one applied until it.
    pub derivatives: Option<&'a [f64]>,
}

impl<'a> StepInput<'a> {
    /// Position-only input (what hardware gives).
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::StepInput;
    ///
    /// let r = [1.4e-5, 8e-4];
    /// let input = StepInput::new(&r, 1.3e-5);
    /// assert_eq!((input.reference, input.y), (&r[..], 1.3e-5));
    /// // what hardware gives: no reference ahead, no true derivatives
    /// assert!(input.reference_ahead.is_none() && input.derivatives.is_none());
    /// ```
    pub fn new(reference: &'a [f64], y: f64) -> Self {
        Self {
            reference,
            y,
            reference_ahead: None,
            derivatives: None,
        }
    }
}

/// A runtime fault a controller detected in a step. A faulted step returns the last command
/// and leaves every state exactly as it was before the step (no NaN or overflowed value enters
/// a filter, an integrator or an estimator: the step is computed aside and committed only when
/// everything it produced is finite); [`Controller::fault`] reports the first fault until
/// [`Controller::reset`], [`Controller::last_step_fault`] whether the latest step was held.
///
/// The codes are stable (the C ABI and the firmware report them): `BadInput = 1`,
/// `NonFiniteLaw = 2`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Fault {
    /// The measurement, the reference or a derivative the controller needs was not finite
    /// (or was not supplied); or [`Controller::reset`] was given a non-finite operating point.
    BadInput = 1,
    /// The control law gave a non-finite value on finite input (e.g. the terminal terms of the
    /// manifold overflowing for errors far outside the design range of the position unit, or
    /// a measurement so far out that the error overflows).
    NonFiniteLaw = 2,
}

impl Fault {
    /// Its stable code (1, 2).
    pub fn code(self) -> u8 {
        self as u8
    }
}

impl core::fmt::Display for Fault {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Fault::BadInput => {
                "non-finite or missing input (measurement, reference or derivatives); command held"
            }
            Fault::NonFiniteLaw => {
                "the control law overflowed (non-finite surface or command); command held"
            }
        })
    }
}

/// A sampled-data controller. `step` is called once per sample and returns the command at the
/// amplifier input (V); it must not allocate and must not panic. For any input (finite, huge,
/// NaN, infinite, subnormal) it returns a finite command inside its [`OutputLimits`], or holds
/// the last command, leaves its state exactly as it was and latches a [`Fault`].
///
/// After a fault the controller keeps running on good input (the fault stays reported until
/// [`Controller::reset`]); a held step is one the controller never saw, so an observer or a
/// delay line is then one sample behind the plant. The simulator stops at the first fault;
/// firmware reads the same flag and decides.
pub trait Controller {
    /// One control step.
    fn step(&mut self, input: &StepInput<'_>) -> f64;
    /// Put the controller at rest at an operating point (bumpless start): it holds `op.u`
    /// (clamped to its limits) while the measured position is `op.y` and the error is zero.
    /// Clears the fault.
    ///
    /// # Errors
    /// [`Fault::BadInput`] when `op` is not finite or puts a state out of the double range
    /// (e.g. `op.y = 1e305`); the controller is then left as it was, with
    /// [`Fault::BadInput`] latched, so that a caller who ignores the error still sees it.
    fn reset(&mut self, op: OperatingPoint) -> Result<(), Fault>;
    /// The first fault since the last reset, if any.
    fn fault(&self) -> Option<Fault>;
    /// The fault of the latest step if that step was held, `None` if it computed its command.
    fn last_step_fault(&self) -> Option<Fault>;
}

impl<C: Controller + ?Sized> Controller for &mut C {
    fn step(&mut self, input: &StepInput<'_>) -> f64 {
        (**self).step(input)
    }
    fn reset(&mut self, op: OperatingPoint) -> Result<(), Fault> {
        (**self).reset(op)
    }
    fn fault(&self) -> Option<Fault> {
        (**self).fault()
    }
    fn last_step_fault(&self) -> Option<Fault> {
        (**self).last_step_fault()
    }
}

/// The first fault seen, the fault of the latest step and the command to hold; shared by the
/// controllers.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FaultLatch {
    first: Option<Fault>,
    last: Option<Fault>,
    last_u: f64,
}

impl FaultLatch {
    /// Latch at rest holding `u`.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::controller::{Fault, FaultLatch};
    ///
    /// let mut latch = FaultLatch::new(5.0);
    /// assert_eq!(latch.fault(), None);
    /// assert_eq!(latch.pass(6.0), 6.0);
    /// // a fault holds the last good command and is kept until the latch is replaced
    /// assert_eq!(latch.trip(Fault::BadInput), 6.0);
    /// assert_eq!(latch.pass(7.0), 7.0);
    /// assert_eq!((latch.fault(), latch.last_step_fault()), (Some(Fault::BadInput), None));
    /// ```
    pub fn new(u: f64) -> Self {
        Self {
            first: None,
            last: None,
            last_u: u,
        }
    }
    /// Records `f` (keeping the first) and returns the command to hold.
    #[inline]
    pub fn trip(&mut self, f: Fault) -> f64 {
        self.first.get_or_insert(f);
        self.last = Some(f);
        self.last_u
    }
    /// Records a good command and returns it.
    #[inline]
    pub fn pass(&mut self, u: f64) -> f64 {
        self.last = None;
        self.last_u = u;
        u
    }
    /// The first fault.
    pub fn fault(&self) -> Option<Fault> {
        self.first
    }
    /// The fault of the latest step, if it was held.
    pub fn last_step_fault(&self) -> Option<Fault> {
        self.last
    }
    /// The command held on a fault (the latest good one).
    pub fn held(&self) -> f64 {
        self.last_u
    }
}

/// `op` is finite, else [`Fault::BadInput`]: the first check of every `reset`.
pub(crate) fn finite_op(op: OperatingPoint) -> Result<OperatingPoint, Fault> {
    if op.y.is_finite() && op.u.is_finite() {
        Ok(op)
    } else {
        Err(Fault::BadInput)
    }
}

/// Every value finite.
#[inline]
pub(crate) fn all_finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

/// `reference[0]` and `y`, if both are present and finite.
#[inline]
pub(crate) fn position_input(input: &StepInput<'_>) -> Option<(f64, f64)> {
    let r = *input.reference.first()?;
    (r.is_finite() && input.y.is_finite()).then_some((r, input.y))
}

/// A steady operating point of the loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OperatingPoint {
    /// Position (m).
    pub y: f64,
    /// Command holding it (V at the amplifier input).
    pub u: f64,
}

/// Actuator command range (V at the amplifier input); controllers clamp to it and stop
/// integrating into it (anti-windup).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputLimits {
    min: f64,
    max: f64,
}

impl OutputLimits {
    /// `min < max`, both finite.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::{OutputLimits, ParamError};
    ///
    /// let limits = OutputLimits::new(0.0, 10.0)?;
    /// assert_eq!((limits.clamp(-1.0), limits.clamp(4.0), limits.clamp(12.0)), (0.0, 4.0, 10.0));
    /// assert!(limits.clamp(f64::NAN).is_nan());
    /// // an empty range is refused, naming u_min; a NaN bound is refused by name
    /// assert!(matches!(
    ///     OutputLimits::new(10.0, 10.0),
    ///     Err(ParamError::Constraint { name: "u_min", .. })
    /// ));
    /// assert!(matches!(
    ///     OutputLimits::new(0.0, f64::NAN),
    ///     Err(ParamError::NonFinite { name: "u_max", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(min: f64, max: f64) -> Result<Self, ParamError> {
        finite("u_min", min)?;
        finite("u_max", max)?;
        if min >= max {
            return Err(ParamError::Constraint {
                name: "u_min",
                requirement: "u_min < u_max",
            });
        }
        Ok(Self { min, max })
    }
    /// Lower limit (V).
    pub fn min(&self) -> f64 {
        self.min
    }
    /// Upper limit (V).
    pub fn max(&self) -> f64 {
        self.max
    }
    /// Clamp `u` into the range (NaN stays NaN). Comparisons only, so that host and target
    /// agree to the bit (`f64::max` may pick either zero of `max(-0.0, 0.0)`), and no panic
    /// path (`f64::clamp` checks its bounds).
    #[inline]
    pub fn clamp(&self, u: f64) -> f64 {
        clamp(u, self.min, self.max)
    }
    /// Would integrating with sign `push` drive an output `u_unclamped` further out of range?
    #[inline]
    pub fn winds_up(&self, u_unclamped: f64, push: f64) -> bool {
        (u_unclamped > self.max && push > 0.0) || (u_unclamped < self.min && push < 0.0)
    }

    /// Conditional integration: `integral + incr`, unless that drives the output
    /// `u_unclamped = rest + integral + incr` further out of range; then the integral only
    /// moves to the headroom `max - rest` (or `min - rest`) if it is short of it, and never the
    /// other way. An increment larger than the headroom so still takes the output to the limit
    /// rather than freezing the integrator below it.
    #[inline]
    pub fn integrate(&self, integral: f64, incr: f64, rest: f64, u_unclamped: f64) -> f64 {
        if u_unclamped > self.max && incr > 0.0 {
            let up_to = self.max - rest;
            let next = integral + incr;
            let next = if next > up_to { up_to } else { next };
            if next > integral { next } else { integral }
        } else if u_unclamped < self.min && incr < 0.0 {
            let down_to = self.min - rest;
            let next = integral + incr;
            let next = if next < down_to { down_to } else { next };
            if next < integral { next } else { integral }
        } else {
            integral + incr
        }
    }
}

/// `x` clamped to `[lo, hi]` by comparisons (NaN stays NaN; no panic whatever the bounds).
#[inline]
pub(crate) fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}
