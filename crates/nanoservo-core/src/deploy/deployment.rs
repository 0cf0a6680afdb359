//! [`DeployedLoop`] ([`Deployment`], [`LearnedDeployment`]): a designed controller with
//! everything the loop around it needs: sample period, sensor sensitivity, limits, the
//! operating point it starts from and the reference wave generator it tracks. What `nanoservo
//! export` writes, what the firmware and the C ABI load and step with one sensor reading per
//! sample.

use super::deployable::Deployable;
use super::loop_spec::LoopSpec;
use crate::any_controller::AnyController;
use crate::codec::{EncodeError, LoadError};
use crate::controller::{Fault, StepInput};
use crate::learn::{Learned, MAX_PERIOD};
use crate::reference::{REFERENCE_DERIVATIVES, ReferenceClock};
use crate::smc::MAX_DELAY;

/// What one step gave.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutcome {
    /// The command (V): finite, inside the limits.
    pub u_v: f64,
    /// `Some` if this step was held (the command is the last good one).
    pub fault: Option<Fault>,
}

/// Signals a deployed loop can record (see [`crate::recorder::Recorder`]), as of its last step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Signal {
    /// The sensor reading given to the controller (V).
    SensorV,
    /// The command it returned (V).
    CommandV,
    /// The reference position (m).
    ReferenceM,
    /// The measured position (m).
    PositionM,
    /// The tracking error `y - y_ref` (m), eq. (16).
    ErrorM,
}

/// A feedback controller deployed in its loop (export format version 1).
pub type Deployment = DeployedLoop<AnyController>;

/// A feedback controller with a learned feedforward (ILC or repetitive control, see
/// [`crate::learn`]) deployed in its loop (export format version 2). `CAP`: the most samples
/// per period the build holds; the learner's state is `4 CAP` doubles plus its `CAP`-tap
/// update filter (about 160 KiB at the default 4096; a firmware picks its own). In an
/// expression name the capacity, `LearnedDeployment::<1024>::from_bytes(image)`, or the type
/// (`let d: LearnedDeployment = LearnedDeployment::from_bytes(image)?`): Rust does not apply
/// an alias's default there.
pub type LearnedDeployment<const CAP: usize = MAX_PERIOD> =
    DeployedLoop<Learned<AnyController, CAP>>;

/// A controller deployed in its loop ([`Deployment`] or [`LearnedDeployment`]).
/// Allocation-free, `no_std`; `step` never panics.
///
/// ```
/// # use nanoservo_core::deploy::{Deployment, LoopSpec};
/// # use nanoservo_core::linear::{Pid, PidParams};
/// # use nanoservo_core::reference::{AnyReference, Triangle};
/// # use nanoservo_core::{AnyController, OperatingPoint, OutputLimits};
/// let limits = OutputLimits::new(0.0, 10.0)?;
/// let pid = PidParams::new(1.5, 6500.0, 5e-4, 5000.0, 5e-5, 2e5, limits)?;
/// let spec = LoopSpec {
///     sample_period_s: 5e-5,
///     sensor_v_per_m: 2e5,
///     limits,
///     operating_point: OperatingPoint { y: 1.4e-5, u: 5.0 },
///     reference: AnyReference::Triangle(Triangle::new(1.4e-5, 2e-6, 50.0)?),
///     ahead_samples: 1,
/// };
/// let mut d = Deployment::new(AnyController::Pid(Pid::new(pid)), spec)?;
/// let mut image = [0u8; 512];
/// let n = d.to_bytes(&mut image)?;
/// let mut loaded = Deployment::from_bytes(&image[..n])?;
/// assert_eq!(d.step(2.8, None), loaded.step(2.8, None));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub struct DeployedLoop<C: Deployable> {
    controller: C,
    clock: ReferenceClock,
    spec: LoopSpec,
    k: u64,
    now: [f64; REFERENCE_DERIVATIVES],
    ahead: [f64; REFERENCE_DERIVATIVES],
    last_y_v: f64,
    last_u_v: f64,
}

impl<C: Deployable> DeployedLoop<C> {
    /// `controller` in the loop `spec`, reset at its operating point.
    ///
    /// # Errors
    /// [`LoadError::Inconsistent`] if the controller was discretised at another period, has
    /// other limits (the feedback controller's or the learned sum's) or another sensor
    /// sensitivity than the loop, or needs more derivatives than a reference holds;
    /// [`LoadError::Param`] for a non-positive period or sensitivity; [`LoadError::Reset`] if
    /// the controller refuses the operating point.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::deploy::{Deployment, LoadError, LoopSpec};
    /// use nanoservo_core::linear::{Pid, PidParams};
    /// use nanoservo_core::reference::{AnyReference, Triangle};
    /// use nanoservo_core::{AnyController, OperatingPoint, OutputLimits};
    ///
    /// let limits = OutputLimits::new(0.0, 10.0)?;
    /// let pid = |t| PidParams::new(1.5, 6500.0, 5e-4, 2000.0, t, 2e5, limits);
    /// let spec = LoopSpec {
    ///     sample_period_s: 5e-5,
    ///     sensor_v_per_m: 2e5,
    ///     limits,
    ///     operating_point: OperatingPoint { y: 1.4e-5, u: 5.0 },
    ///     reference: AnyReference::Triangle(Triangle::new(1.4e-5, 2e-6, 50.0)?),
    ///     ahead_samples: 1,
    /// };
    /// let mut d = Deployment::new(AnyController::Pid(Pid::new(pid(5e-5)?)), spec)?;
    /// // reset at the operating point: the first command holds it
    /// assert_eq!(d.steps(), 0);
    /// assert!((d.step(1.4e-5 * 2e5, None).u_v - 5.0).abs() < 1e-9);
    /// // a controller discretised at 10 kHz does not run in a 20 kHz loop
    /// let slow = AnyController::Pid(Pid::new(pid(1e-4)?));
    /// assert!(matches!(
    ///     Deployment::new(slow, spec),
    ///     Err(LoadError::Inconsistent { .. })
    /// ));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new(controller: C, spec: LoopSpec) -> Result<Self, LoadError> {
        if controller.command_limits() != spec.limits {
            return Err(LoadError::Inconsistent {
                what: "the learned command's limits are not the loop's",
            });
        }
        let feedback = controller.feedback();
        crate::error::positive("sample_period_s", spec.sample_period_s)?;
        crate::error::positive("sensor_v_per_m", spec.sensor_v_per_m)?;
        if spec.ahead_samples > MAX_DELAY {
            return Err(LoadError::Inconsistent {
                what: "the reference looks ahead at most 3 samples",
            });
        }
        let same_period = match feedback {
            AnyController::Fotsmc(c) => {
                c.reaching().sample_period_s() == spec.sample_period_s
                    && feedback.sample_period_s() == spec.sample_period_s
            }
            _ => feedback.sample_period_s() == spec.sample_period_s,
        };
        if !same_period {
            return Err(LoadError::Inconsistent {
                what: "the controller is discretised at another sample period than the loop's",
            });
        }
        if feedback.limits() != spec.limits {
            return Err(LoadError::Inconsistent {
                what: "the controller's command limits are not the loop's",
            });
        }
        if feedback
            .sensor_v_per_m()
            .is_some_and(|s| s != spec.sensor_v_per_m)
        {
            return Err(LoadError::Inconsistent {
                what: "the controller's sensor sensitivity is not the loop's",
            });
        }
        let clock = ReferenceClock::new(spec.reference, spec.sample_period_s, spec.ahead_samples)?;
        let mut d = Self {
            controller,
            clock,
            spec,
            k: 0,
            now: [0.0; REFERENCE_DERIVATIVES],
            ahead: [0.0; REFERENCE_DERIVATIVES],
            last_y_v: spec.operating_point.y * spec.sensor_v_per_m,
            last_u_v: spec.operating_point.u,
        };
        d.reset().map_err(LoadError::Reset)?;
        Ok(d)
    }

    /// Loads an export image (see [`super::image`] for the layout), in the reset state.
    /// A pure function of the bytes: any slice gives a deployment or an error, never a panic.
    ///
    /// # Errors
    /// A frame error (too short, bad magic, unsupported version, length mismatch, bad
    /// checksum), a payload error (truncated, undefined tag, trailing bytes), or any check of
    /// the controllers' constructors and [`Deployment::new`].
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::deploy::{Deployment, LoadError};
    ///
    /// // (a round trip is the example of DeployedLoop) any slice gives a typed error, never a panic
    /// assert_eq!(Deployment::from_bytes(&[]).unwrap_err(), LoadError::TooShort { len: 0 });
    /// let mut junk = [0u8; 64];
    /// junk[..4].copy_from_slice(b"NSVX");
    /// assert_eq!(Deployment::from_bytes(&junk).unwrap_err(), LoadError::BadMagic);
    /// junk[..4].copy_from_slice(b"NSVC");
    /// junk[4] = 9; // format version 9
    /// assert!(matches!(
    ///     Deployment::from_bytes(&junk),
    ///     Err(LoadError::UnsupportedVersion { found: 9, .. })
    /// ));
    /// ```
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, LoadError> {
        let (controller, spec) = C::read_image(bytes)?;
        Self::new(controller, spec)
    }

    /// Writes the export image into `out`; returns its length.
    ///
    /// # Errors
    /// [`EncodeError::BufferTooSmall`] with the length needed.
    pub fn to_bytes(&self, out: &mut [u8]) -> Result<usize, EncodeError> {
        self.controller.write_image(&self.spec, out)
    }

    /// Length of the export image (bytes).
    pub fn encoded_len(&self) -> usize {
        self.controller.image_len(&self.spec)
    }

    /// The controller (for a [`LearnedDeployment`], with its learner).
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// The feedback controller.
    pub fn feedback(&self) -> &AnyController {
        self.controller.feedback()
    }

    /// The loop.
    pub fn loop_spec(&self) -> &LoopSpec {
        &self.spec
    }

    /// Samples stepped since the reset.
    pub fn steps(&self) -> u64 {
        self.k
    }

    /// Highest derivative of the position the controller needs with each reading (ideal
    /// sensing: `y^(0..=n)` in m/s^k), or `None`.
    pub fn derivative_order(&self) -> Option<usize> {
        self.controller.feedback().derivative_order()
    }

    /// Back to the operating point, time 0.
    ///
    /// # Errors
    /// The controller refuses the operating point (it cannot once [`Deployment::new`]
    /// accepted it).
    pub fn reset(&mut self) -> Result<(), Fault> {
        self.controller.reset(self.spec.operating_point)?;
        self.k = 0;
        self.last_y_v = self.spec.operating_point.y * self.spec.sensor_v_per_m;
        self.last_u_v = self.controller_command();
        Ok(())
    }

    fn controller_command(&self) -> f64 {
        self.spec.limits.clamp(self.spec.operating_point.u)
    }

    /// One sample: the sensor reading `y_v` (V) and, under ideal sensing, the derivatives
    /// `y^(0..=n)` (m/s^k) in; the command out.
    #[inline]
    pub fn step(&mut self, y_v: f64, derivatives: Option<&[f64]>) -> StepOutcome {
        self.prepare();
        self.step_prepared(y_v, derivatives)
    }

    /// The first half of [`Deployment::step`]: evaluate the reference for this sample.
    #[inline]
    pub fn prepare(&mut self) {
        self.clock.fill(self.k, &mut self.now, &mut self.ahead);
    }

    /// The second half of [`Deployment::step`]: the controller's step on the reference
    /// [`Deployment::prepare`] evaluated (firmware times this part as the control law).
    #[inline]
    pub fn step_prepared(&mut self, y_v: f64, derivatives: Option<&[f64]>) -> StepOutcome {
        let y = y_v / self.spec.sensor_v_per_m;
        let u_v = self.controller.step(&StepInput {
            reference: &self.now,
            y,
            reference_ahead: Some(&self.ahead),
            derivatives,
        });
        self.k += 1;
        self.last_y_v = y_v;
        self.last_u_v = u_v;
        StepOutcome {
            u_v,
            fault: self.controller.last_step_fault(),
        }
    }

    /// The first fault since the reset.
    pub fn fault(&self) -> Option<Fault> {
        self.controller.fault()
    }

    /// `signal` as of the last step (at the reset: the operating point).
    pub fn signal(&self, signal: Signal) -> f64 {
        let y = self.last_y_v / self.spec.sensor_v_per_m;
        let r = if self.k == 0 {
            self.spec.operating_point.y
        } else {
            self.now[0]
        };
        match signal {
            Signal::SensorV => self.last_y_v,
            Signal::CommandV => self.last_u_v,
            Signal::ReferenceM => r,
            Signal::PositionM => y,
            Signal::ErrorM => y - r,
        }
    }
}
