//! Notch-PID: the PID followed by up to two notch filters, the configuration of commercial
//! nanopositioning controllers (PI E-727 and its kind). Beyond the paper.
//!
//! Each notch is `N(s) = (s^2 + 2 ζ_z ω s + ω^2)/(s^2 + 2 ζ_p ω s + ω^2)`: unit gain at DC
//! and far from `ω`, gain `ζ_z/ζ_p` at `ω` (its depth). With `ζ_z` the damping of a stage
//! mode at `ω` it cancels that mode's peak and puts a pair of damping `ζ_p` in its place.
//! Discretised by Tustin prewarped at `ω`, so the notch sits exactly on the mode.
//!
//! The notches act on the PID's (clamped) command; their output is clamped again to the
//! [`OutputLimits`](crate::OutputLimits). The PID's anti-windup is its own (the notches have unit DC gain, so the
//! steady state is the PID's).

use super::pid::{PidParams, PidState};
use crate::codec::{LoadError, LoopContext, Reader, Writer};
use crate::controller::{
    Controller, Fault, FaultLatch, OperatingPoint, StepInput, finite_op, position_input,
};
use crate::error::{ParamError, positive};
use crate::filter::biquad::{Biquad, BiquadState};

pub use crate::limits::MAX_NOTCHES;

/// One notch: centre frequency and the dampings of its zeros (depth) and poles (width).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Notch {
    /// Centre frequency (Hz).
    pub freq_hz: f64,
    /// Damping of the zero pair `ζ_z` (`>= 0`; the gain at the centre is `ζ_z/ζ_p`).
    pub zeta_zero: f64,
    /// Damping of the pole pair `ζ_p` (`> 0`, the notch's width).
    pub zeta_pole: f64,
}

impl Notch {
    /// The notch as a biquad at `sample_period_s` (Tustin prewarped at its centre).
    ///
    /// # Errors
    /// A non-finite or non-positive value, `ζ_z > ζ_p` (that is a peak, not a notch), or a
    /// centre at or above Nyquist.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::ParamError;
    /// use nanoservo_core::filter::Biquad;
    /// use nanoservo_core::linear::Notch;
    ///
    /// let t = 5e-5;
    /// let notch = Notch { freq_hz: 716.0, zeta_zero: 0.01, zeta_pole: 0.4 };
    /// let s = notch.section(t)?;
    /// // |N(e^{jwT})| of the biquad, written out
    /// let gain = |s: &Biquad, wt: f64| {
    ///     let (c1, s1, c2, s2) = (wt.cos(), -wt.sin(), (2.0 * wt).cos(), -(2.0 * wt).sin());
    ///     let num = (s.b[0] + s.b[1] * c1 + s.b[2] * c2, s.b[1] * s1 + s.b[2] * s2);
    ///     let den = (1.0 + s.a[0] * c1 + s.a[1] * c2, s.a[0] * s1 + s.a[1] * s2);
    ///     num.0.hypot(num.1) / den.0.hypot(den.1)
    /// };
    /// // unit gain at DC, depth zeta_zero/zeta_pole exactly at the centre (prewarped there)
    /// assert!((gain(&s, 0.0) - 1.0).abs() < 1e-12);
    /// let centre = 2.0 * core::f64::consts::PI * 716.0 * t;
    /// assert!((gain(&s, centre) - 0.01 / 0.4).abs() < 1e-9, "{}", gain(&s, centre));
    /// // a peak is not a notch
    /// let peak = Notch { zeta_zero: 0.5, ..notch };
    /// assert!(matches!(
    ///     peak.section(t),
    ///     Err(ParamError::Constraint { name: "notch zeta_zero", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn section(&self, sample_period_s: f64) -> Result<Biquad, ParamError> {
        let f = positive("notch freq_hz", self.freq_hz)?;
        let zp = positive("notch zeta_pole", self.zeta_pole)?;
        let zz = crate::error::non_negative("notch zeta_zero", self.zeta_zero)?;
        let t = positive("sample_period_s", sample_period_s)?;
        if zz > zp {
            return Err(ParamError::Constraint {
                name: "notch zeta_zero",
                requirement: "the zeros' damping must not exceed the poles' (a notch, not a peak)",
            });
        }
        let w = 2.0 * core::f64::consts::PI * f;
        if w * t >= core::f64::consts::PI {
            return Err(ParamError::Constraint {
                name: "notch freq_hz",
                requirement: "a notch must lie below Nyquist",
            });
        }
        Biquad::tustin(
            [1.0, 2.0 * zz * w, w * w],
            [1.0, 2.0 * zp * w, w * w],
            t,
            Some(w),
        )
    }
}

/// Validated notch-PID parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NotchPidParams {
    pid: PidParams,
    specs: [Notch; MAX_NOTCHES],
    notches: [Biquad; MAX_NOTCHES],
    count: usize,
}

impl NotchPidParams {
    /// `pid` followed by `notches` (at most [`MAX_NOTCHES`]), discretised at `sample_period_s`.
    ///
    /// # Errors
    /// Too many notches, or a notch [`Notch::section`] refuses.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::linear::{Notch, NotchPidParams, PidParams};
    /// use nanoservo_core::{OutputLimits, ParamError};
    ///
    /// let limits = OutputLimits::new(0.0, 10.0)?;
    /// let pid = PidParams::new(1.5, 6500.0, 5e-4, 5000.0, 5e-5, 2e5, limits)?;
    /// let notch = Notch { freq_hz: 716.0, zeta_zero: 0.01, zeta_pole: 0.4 };
    /// let p = NotchPidParams::new(pid, &[notch], 5e-5)?;
    /// assert_eq!(p.notches(), &[notch]);
    /// assert!((p.notch_sections()[0].dc_gain() - 1.0).abs() < 1e-12);
    /// // at most MAX_NOTCHES (2)
    /// assert!(matches!(
    ///     NotchPidParams::new(pid, &[notch; 3], 5e-5),
    ///     Err(ParamError::OutOfRange { name: "notches", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(
        pid: PidParams,
        notches: &[Notch],
        sample_period_s: f64,
    ) -> Result<Self, ParamError> {
        if notches.len() > MAX_NOTCHES {
            return Err(ParamError::OutOfRange {
                name: "notches",
                value: notches.len() as f64,
                min: 0.0,
                max: MAX_NOTCHES as f64,
            });
        }
        let unused = Notch {
            freq_hz: 0.0,
            zeta_zero: 0.0,
            zeta_pole: 0.0,
        };
        let mut specs = [unused; MAX_NOTCHES];
        let mut sections = [Biquad::IDENTITY; MAX_NOTCHES];
        for ((s, spec), n) in sections.iter_mut().zip(&mut specs).zip(notches) {
            *s = n.section(sample_period_s)?;
            *spec = *n;
        }
        Ok(Self {
            pid,
            specs,
            notches: sections,
            count: notches.len(),
        })
    }

    /// The PID in front of the notches.
    pub fn pid(&self) -> &PidParams {
        &self.pid
    }

    /// The notches as given, in signal order.
    pub fn notches(&self) -> &[Notch] {
        &self.specs[..self.count]
    }

    /// The notch sections, in signal order (for analysis).
    pub fn notch_sections(&self) -> &[Biquad] {
        &self.notches[..self.count]
    }
}

/// The export image's notch-PID body (layout on [`Kind`](crate::any_controller::Kind)).
impl NotchPidParams {
    /// Writes the PID's body, then `count | count x (freq_hz, zeta_zero, zeta_pole)`.
    pub(crate) fn write_image(&self, w: &mut Writer<'_>) {
        self.pid().write_image(w);
        w.count(self.notches().len());
        for n in self.notches() {
            w.f64s(&[n.freq_hz, n.zeta_zero, n.zeta_pole]);
        }
    }

    /// Reads what [`NotchPidParams::write_image`] writes, through [`PidParams::new`] and
    /// [`NotchPidParams::new`] in the loop `cx`.
    pub(crate) fn read_image(r: &mut Reader<'_>, cx: &LoopContext) -> Result<Self, LoadError> {
        let pid = PidParams::read_image(r, cx)?;
        let count = r.count("notch_pid.notches", 0, MAX_NOTCHES)?;
        let mut notches = [Notch {
            freq_hz: 0.0,
            zeta_zero: 0.0,
            zeta_pole: 0.0,
        }; MAX_NOTCHES];
        for n in notches.iter_mut().take(count) {
            n.freq_hz = r.f64("notch.freq_hz")?;
            n.zeta_zero = r.f64("notch.zeta_zero")?;
            n.zeta_pole = r.f64("notch.zeta_pole")?;
        }
        Ok(Self::new(pid, &notches[..count], cx.sample_period_s)?)
    }
}

/// Notch-PID controller: parameters and state.
#[derive(Clone, Copy, Debug)]
pub struct NotchPid {
    p: NotchPidParams,
    pid: PidState,
    states: [BiquadState; MAX_NOTCHES],
    latch: FaultLatch,
}

impl NotchPid {
    /// Controller at rest.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::linear::{Notch, NotchPid, NotchPidParams, PidParams};
    /// use nanoservo_core::{Controller, OperatingPoint, OutputLimits, StepInput};
    ///
    /// let limits = OutputLimits::new(0.0, 10.0)?;
    /// let pid = PidParams::new(1.5, 6500.0, 5e-4, 5000.0, 5e-5, 2e5, limits)?;
    /// let notch = Notch { freq_hz: 716.0, zeta_zero: 0.01, zeta_pole: 0.4 };
    /// let mut c = NotchPid::new(NotchPidParams::new(pid, &[notch], 5e-5)?);
    /// // reset at 5 V: on the reference the notch (unit DC gain) passes the PID's command
    /// assert_eq!(c.reset(OperatingPoint { y: 1.4e-5, u: 5.0 }), Ok(()));
    /// for _ in 0..100 {
    ///     let u = c.step(&StepInput::new(&[1.4e-5], 1.4e-5));
    ///     assert!((u - 5.0).abs() < 1e-12, "{u}");
    /// }
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new(p: NotchPidParams) -> Self {
        Self {
            p,
            pid: PidState::default(),
            states: [BiquadState::default(); MAX_NOTCHES],
            latch: FaultLatch::default(),
        }
    }

    /// Parameters.
    pub fn params(&self) -> &NotchPidParams {
        &self.p
    }

    /// The PID's state (in front of the notches).
    pub fn pid_state(&self) -> &PidState {
        &self.pid
    }
}

impl Controller for NotchPid {
    #[inline(never)]
    fn step(&mut self, input: &StepInput<'_>) -> f64 {
        let Some((r, y)) = position_input(input) else {
            return self.latch.trip(Fault::BadInput);
        };
        let Some((pid, mut u)) = self.pid.next(&self.p.pid, r, y) else {
            return self.latch.trip(Fault::NonFiniteLaw);
        };
        let mut states = self.states;
        for (s, st) in self.p.notch_sections().iter().zip(&mut states) {
            u = s.step(st, u);
        }
        let check: f64 = states.iter().map(BiquadState::sum).sum();
        if !(u + check).is_finite() {
            return self.latch.trip(Fault::NonFiniteLaw);
        }
        self.pid = pid;
        self.states = states;
        self.latch.pass(self.p.pid.limits().clamp(u))
    }

    fn reset(&mut self, op: OperatingPoint) -> Result<(), Fault> {
        let Some(pid) = finite_op(op)
            .ok()
            .and_then(|op| PidState::at_rest(&self.p.pid, op.u))
        else {
            self.latch.trip(Fault::BadInput);
            return Err(Fault::BadInput);
        };
        let u = self.p.pid.limits().clamp(op.u);
        self.pid = pid;
        for (s, st) in self.p.notches.iter().zip(&mut self.states) {
            *st = s.steady_state(u, u);
        }
        self.latch = FaultLatch::new(u);
        Ok(())
    }

    fn fault(&self) -> Option<Fault> {
        self.latch.fault()
    }

    fn last_step_fault(&self) -> Option<Fault> {
        self.latch.last_step_fault()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::OutputLimits;
    use crate::linear::Pid;

    const T: f64 = 5e-5;

    fn pid() -> PidParams {
        let l = OutputLimits::new(-1e9, 1e9).unwrap();
        PidParams::new(1.5, 6500.0, 0.0005, 5000.0, T, 2e5, l).unwrap()
    }

    /// `|N(e^{jωT})|` of a biquad.
    fn gain(b: &Biquad, f_hz: f64) -> f64 {
        let w = 2.0 * core::f64::consts::PI * f_hz * T;
        let (c1, s1, c2, s2) = (
            libm::cos(w),
            -libm::sin(w),
            libm::cos(2.0 * w),
            -libm::sin(2.0 * w),
        );
        let nr = b.b[0] + b.b[1] * c1 + b.b[2] * c2;
        let ni = b.b[1] * s1 + b.b[2] * s2;
        let dr = 1.0 + b.a[0] * c1 + b.a[1] * c2;
        let di = b.a[0] * s1 + b.a[1] * s2;
        libm::sqrt((nr * nr + ni * ni) / (dr * dr + di * di))
    }

    #[test]
    fn notch_has_unit_dc_gain_and_its_depth_at_the_centre() {
        let n = Notch {
            freq_hz: 716.0,
            zeta_zero: 0.008,
            zeta_pole: 0.4,
        };
        let b = n.section(T).unwrap();
        assert!((b.dc_gain() - 1.0).abs() < 1e-12);
        // prewarped: exactly ζz/ζp at the centre
        assert!((gain(&b, 716.0) - 0.02).abs() < 1e-9, "{}", gain(&b, 716.0));
        // a decade below: the continuous notch at x = 0.1 (Tustin's warping there is 4e-3 in
        // frequency, 3e-5 in gain)
        let x: f64 = 0.1;
        let cont = libm::sqrt(
            ((1.0 - x * x).powi(2) + (2.0 * 0.008 * x).powi(2))
                / ((1.0 - x * x).powi(2) + (2.0 * 0.4 * x).powi(2)),
        );
        assert!(
            (gain(&b, 71.6) - cont).abs() < 1e-4,
            "{} {cont}",
            gain(&b, 71.6)
        );
        // a decade above, near Nyquist: within 1 % of unity
        assert!((gain(&b, 7160.0) - 1.0).abs() < 0.01);
    }

    #[test]
    fn bad_notches_are_refused() {
        let ok = Notch {
            freq_hz: 716.0,
            zeta_zero: 0.01,
            zeta_pole: 0.4,
        };
        assert!(
            Notch {
                zeta_zero: 0.5,
                ..ok
            }
            .section(T)
            .is_err()
        );
        assert!(
            Notch {
                freq_hz: 12e3,
                ..ok
            }
            .section(T)
            .is_err()
        );
        assert!(NotchPidParams::new(pid(), &[ok, ok, ok], T).is_err());
        // equal dampings are the limit of a notch, not a peak: accepted, and flat (the
        // section's zeros are its poles)
        let flat = Notch {
            zeta_zero: 0.4,
            ..ok
        }
        .section(T)
        .unwrap();
        for f in [10.0, 716.0, 5000.0] {
            assert!(
                (gain(&flat, f) - 1.0).abs() < 1e-12,
                "{f} Hz: {}",
                gain(&flat, f)
            );
        }
    }

    #[test]
    fn without_notches_it_is_the_pid() {
        let mut a = NotchPid::new(NotchPidParams::new(pid(), &[], T).unwrap());
        let mut b = Pid::new(pid());
        let op = OperatingPoint { y: 1e-6, u: 2.0 };
        a.reset(op).unwrap();
        b.reset(op).unwrap();
        for k in 0..500 {
            let r = [1e-6 + 1e-7 * libm::sin(k as f64 * 0.01)];
            let inp = StepInput::new(&r, 1e-6);
            assert_eq!(a.step(&inp), b.step(&inp));
        }
    }

    #[test]
    fn bumpless_reset_and_bad_input_hold() {
        let n = Notch {
            freq_hz: 716.0,
            zeta_zero: 0.01,
            zeta_pole: 0.4,
        };
        let mut c = NotchPid::new(NotchPidParams::new(pid(), &[n], T).unwrap());
        c.reset(OperatingPoint { y: 2e-5, u: 4.2 }).unwrap();
        for _ in 0..10 {
            let u = c.step(&StepInput::new(&[2e-5], 2e-5));
            assert!((u - 4.2).abs() < 1e-12, "{u}");
        }
        let before = c.step(&StepInput::new(&[2e-5], 2e-5));
        assert_eq!(c.step(&StepInput::new(&[2e-5], f64::NAN)), before);
        assert_eq!(c.fault(), Some(Fault::BadInput));
    }
}
