//! [`AnyController`]: any of the core's controllers, by value (no allocation, static
//! dispatch inside). What the simulator runs, what an export file holds, what the firmware
//! and the C ABI step.

use crate::codec::{LoadError, LoopContext, Reader, Writer};
use crate::controller::{Controller, Fault, OperatingPoint, OutputLimits, StepInput};
use crate::linear::{Irc, IrcParams, NotchPid, NotchPidParams, Pid, PidParams, PpfI, PpfIParams};
use crate::smc::{Fotsmc, FotsmcParams, Lsmc, LsmcParams};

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
/// ([`crate::deploy::image`]), whose reader matches it exhaustively.
///
/// # Image bodies
///
/// After the tag comes the controller's body, written and read in the controller's own file
/// (`write_image` and `read_image` beside its parameters; [`AnyController`] dispatches on the
/// kind). Each kind with its tag, the file and type that define its body, and the layout, in
/// the notation of [`crate::deploy::image`] (little-endian; counts and tags `u8`):
///
/// ```text
/// pid (1)        linear/pid.rs: PidParams
///                kp f64 | ki f64 | kd f64 | derivative_cutoff_hz f64
/// ppfi (2)       linear/ppf_i.rs: PpfIParams
///                ppf_num [f64; 3] | ppf_den [f64; 3] | ki f64
/// lsmc (3)       smc/lsmc.rs: Lsmc (writer), LsmcParams (reader)
///                smc core | beta f64 | k_linear f64 | k_switch f64
/// fotsmc (4)     smc/fotsmc.rs: Fotsmc (writer), FotsmcParams (reader)
///                smc core | manifold | reaching
/// notch-pid (5)  linear/notch_pid.rs: NotchPidParams
///                pid body | count u8 (0..=2) | count x (freq_hz f64, zeta_zero f64,
///                zeta_pole f64)
/// irc (6)        linear/irc.rs: IrcParams
///                damping_gain f64 | feedthrough f64 | kp f64 | ki f64
///
/// the parts of the sliding-mode bodies:
/// smc core       smc/core.rs: SmcCoreParams
///                design | delay u8 (0..=3) | position_unit_m f64 | inverse u8 (0, 1)
///                | [1: d f64 | alpha1 f64 | alpha2 f64 | alpha3 f64 | amp_gain f64]
///                | sensing u8 (0 ideal, 1 measured) | [measured: predict_steps u8 (0..=3)
///                | observer] | disturbance estimate u8 (0 TDE eq. 12, 1 observer, 2 none)
/// design         smc/design_model.rs: DesignModel
///                n u8 (2..=10) | time_scale f64 | a_bar [f64; n] | b0_bar f64
///                | zeros u8 (0..=8) | zeros x (re f64, im f64)
/// observer       smc/observer.rs: ObserverParams
///                dim u8 (1..=14) | phi [f64; dim^2] (row-major) | gamma | c | gain
///                [f64; dim each] | deriv [f64; (n+1) dim] | rest_per_input
///                | rest_per_disturbance | disturbance [f64; dim each]
/// manifold       smc/manifold.rs: ManifoldParams
///                alpha f64 | beta f64 | count u8 (n - 1) | p [u32; count] | q [u32; count]
/// reaching       smc/reaching.rs: ReachingLaw
///                kind u8 (0 eq. 23, 1 eq. 26, 2 eq. 27, 3 eq. 28, 4 as proved) | phi1 f64
///                | phi2 f64 | phi3 f64 | mu1 [u32; 2] | mu2 [u32; 2] | lambda [u32; 4]
///                | 2 x (order f64 | band_lo_hz f64 | band_hi_hz f64 | N u8)
/// ```
///
/// Every body is stored as the values its constructors take, and read through them with the
/// loop's sample period, sensitivity and limits (from the image's loop section). A new kind
/// takes a tag never used before and adds its row here; the image's framing does not change.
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

/// The controller's body in the export image ([`crate::deploy::image`] frames it after the
/// tag [`Kind::tag`]): each controller's own writer and reader, in its file.
impl AnyController {
    /// Writes the body of the controller (its kind's tag is the image's, not the body's).
    pub(crate) fn write_body(&self, w: &mut Writer<'_>) {
        match self {
            AnyController::Pid(c) => c.params().write_image(w),
            AnyController::PpfI(c) => c.params().write_image(w),
            AnyController::Lsmc(c) => c.write_image(w),
            AnyController::Fotsmc(c) => c.write_image(w),
            AnyController::NotchPid(c) => c.params().write_image(w),
            AnyController::Irc(c) => c.params().write_image(w),
        }
    }

    /// Reads the body of a controller of `kind` through its constructors in the loop `cx`
    /// (the image's sample period, sensitivity and limits).
    pub(crate) fn read_body(
        kind: Kind,
        r: &mut Reader<'_>,
        cx: &LoopContext,
    ) -> Result<Self, LoadError> {
        Ok(match kind {
            Kind::Pid => AnyController::Pid(Pid::new(PidParams::read_image(r, cx)?)),
            Kind::PpfI => AnyController::PpfI(PpfI::new(PpfIParams::read_image(r, cx)?)),
            Kind::Lsmc => AnyController::Lsmc(Lsmc::new(LsmcParams::read_image(r, cx)?)),
            Kind::Fotsmc => AnyController::Fotsmc(Fotsmc::new(FotsmcParams::read_image(r, cx)?)),
            Kind::NotchPid => {
                AnyController::NotchPid(NotchPid::new(NotchPidParams::read_image(r, cx)?))
            }
            Kind::Irc => AnyController::Irc(Irc::new(IrcParams::read_image(r, cx)?)),
        })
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
