//! PID benchmark (section 5.3): `C(s) = kp + ki/s + kd s`, as printed
//! (`C_PID = 1.5 + 6500/s + 0.0005 s`).
//!
//! Choices the paper leaves open, stated here and in the output:
//! - The gains act on the error in *sensor volts* (the paper's loop signal), so the position
//!   error (m) is first scaled by the nominal sensor sensitivity `sensor_v_per_m`.
//! - The derivative is filtered, `kd s / (1 + s/wf)`, `wf = 2 pi derivative_cutoff_hz`, and acts
//!   on the error as printed (no set-point weighting).
//! - Discretisation section by section: the integral by the trapezoidal rule (Tustin image of
//!   `ki/s`), the filtered derivative by plain Tustin. Prewarping at `wf` is deliberately not
//!   used: with `wf` near Nyquist it rescales the low-frequency derivative gain by
//!   `(wf T/2)/tan(wf T/2)` (0.79 at 5 kHz, 20 kHz sampling), i.e. it would change the printed
//!   `kd`; plain Tustin keeps `kd` exact at low frequency and moves only the filter corner.
//! - Anti-windup by conditional integration: while the command is clamped and the error would
//!   drive it further out of [`OutputLimits`], the integrator only rises (or falls) to the
//!   headroom left by the proportional and derivative terms, never beyond it; and the integral,
//!   which is the command at zero error, is kept inside the actuator range whatever the input
//!   (one absurd measurement cannot wind it up).
//!
//! A step is computed aside ([`PidState::next`]) and committed only when everything it produced
//! is finite: a measurement so far out that the error or the derivative overflows latches
//! [`Fault::NonFiniteLaw`] with the state untouched.

use crate::codec::{LoadError, LoopContext, Reader, Writer};
use crate::controller::{
    Controller, Fault, FaultLatch, OperatingPoint, OutputLimits, StepInput, finite_op,
    position_input,
};
use crate::error::{ParamError, non_negative, positive};
use crate::filter::biquad::{Biquad, BiquadState};

/// Validated PID parameters (with the values they were built from, for export).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidParams {
    kp: f64,
    ki: f64,
    kd: f64,
    derivative_cutoff_hz: f64,
    sample_period_s: f64,
    ki_t2: f64,
    derivative: Biquad,
    sensor_v_per_m: f64,
    limits: OutputLimits,
}

impl PidParams {
    /// `kp` (V/V), `ki` (V/(V s)), `kd` (V s/V) as printed; `derivative_cutoff_hz` (Hz) of the
    /// derivative filter; `sample_period_s` (s); `sensor_v_per_m` (V/m) converting position
    /// error to sensor volts; `limits` of the command (V).
    ///
    /// # Errors
    /// A negative gain, a non-positive period, corner or sensitivity, or a corner at or above
    /// Nyquist.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::linear::PidParams;
    /// use nanoservo_core::{OutputLimits, ParamError};
    ///
    /// // the paper's PID, C = 1.5 + 6500/s + 0.0005 s, at 20 kHz
    /// let limits = OutputLimits::new(0.0, 10.0)?;
    /// let p = PidParams::new(1.5, 6500.0, 5e-4, 5000.0, 5e-5, 2e5, limits)?;
    /// assert_eq!(p.integral_section().b, [0.5 * 6500.0 * 5e-5, 0.5 * 6500.0 * 5e-5, 0.0]);
    /// // the filtered derivative has no static gain
    /// assert!(p.derivative_section().dc_gain().abs() < 1e-12);
    /// assert!(matches!(
    ///     PidParams::new(1.5, -1.0, 5e-4, 5000.0, 5e-5, 2e5, limits),
    ///     Err(ParamError::OutOfRange { name: "ki", .. })
    /// ));
    /// // a derivative corner at Nyquist (10 kHz) is refused
    /// assert!(matches!(
    ///     PidParams::new(1.5, 6500.0, 5e-4, 10_000.0, 5e-5, 2e5, limits),
    ///     Err(ParamError::Constraint { name: "derivative_cutoff_hz", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(
        kp: f64,
        ki: f64,
        kd: f64,
        derivative_cutoff_hz: f64,
        sample_period_s: f64,
        sensor_v_per_m: f64,
        limits: OutputLimits,
    ) -> Result<Self, ParamError> {
        non_negative("kp", kp)?;
        non_negative("ki", ki)?;
        non_negative("kd", kd)?;
        let t = positive("sample_period_s", sample_period_s)?;
        let fc = positive("derivative_cutoff_hz", derivative_cutoff_hz)?;
        positive("sensor_v_per_m", sensor_v_per_m)?;
        let wf = 2.0 * core::f64::consts::PI * fc;
        if wf * t >= core::f64::consts::PI {
            return Err(ParamError::Constraint {
                name: "derivative_cutoff_hz",
                requirement: "derivative filter cutoff must be below Nyquist",
            });
        }
        // kd s / (s/wf + 1)
        let derivative = Biquad::tustin([0.0, kd, 0.0], [0.0, 1.0 / wf, 1.0], t, None)?;
        Ok(Self {
            kp,
            ki,
            kd,
            derivative_cutoff_hz: fc,
            sample_period_s: t,
            ki_t2: 0.5 * ki * t,
            derivative,
            sensor_v_per_m,
            limits,
        })
    }

    /// Proportional gain (V/V).
    pub fn kp(&self) -> f64 {
        self.kp
    }
    /// Integral gain (1/s).
    pub fn ki(&self) -> f64 {
        self.ki
    }
    /// Derivative gain (s).
    pub fn kd(&self) -> f64 {
        self.kd
    }
    /// Derivative filter corner (Hz).
    pub fn derivative_cutoff_hz(&self) -> f64 {
        self.derivative_cutoff_hz
    }
    /// Sample period (s).
    pub fn sample_period_s(&self) -> f64 {
        self.sample_period_s
    }
    /// The integral section as a biquad (trapezoidal `ki/s`), for analysis.
    pub fn integral_section(&self) -> Biquad {
        Biquad {
            b: [self.ki_t2, self.ki_t2, 0.0],
            a: [-1.0, 0.0],
        }
    }
    /// The filtered-derivative section, for analysis.
    pub fn derivative_section(&self) -> Biquad {
        self.derivative
    }
    /// Sensor sensitivity used to scale the error (V/m).
    pub fn sensor_v_per_m(&self) -> f64 {
        self.sensor_v_per_m
    }
    /// Command limits.
    pub fn limits(&self) -> OutputLimits {
        self.limits
    }
}

/// The export image's PID body (layout on [`Kind`](crate::any_controller::Kind)).
impl PidParams {
    /// Writes `kp | ki | kd | derivative_cutoff_hz`.
    pub(crate) fn write_image(&self, w: &mut Writer<'_>) {
        w.f64s(&[self.kp(), self.ki(), self.kd(), self.derivative_cutoff_hz()]);
    }

    /// Reads what [`PidParams::write_image`] writes, through [`PidParams::new`] in the loop
    /// `cx`.
    pub(crate) fn read_image(r: &mut Reader<'_>, cx: &LoopContext) -> Result<Self, LoadError> {
        let kp = r.f64("pid.kp")?;
        let ki = r.f64("pid.ki")?;
        let kd = r.f64("pid.kd")?;
        let fc = r.f64("pid.derivative_cutoff_hz")?;
        let (t, s) = (cx.sample_period_s, cx.sensor_v_per_m);
        Ok(Self::new(kp, ki, kd, fc, t, s, cx.limits)?)
    }
}

/// The PID's state: integral (V), last error (sensor V), derivative filter.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PidState {
    integral: f64,
    e_prev: f64,
    deriv: BiquadState,
}

impl PidState {
    /// At rest holding `u` (clamped to the limits); `None` if `u` is not finite.
    pub fn at_rest(p: &PidParams, u: f64) -> Option<Self> {
        u.is_finite().then(|| Self {
            integral: p.limits.clamp(u),
            e_prev: 0.0,
            deriv: BiquadState::default(),
        })
    }

    /// The state after one step with reference `r` and measurement `y` (m), and the command
    /// it gives (V, clamped); `None` if anything it produced is not finite.
    #[inline(always)]
    pub fn next(&self, p: &PidParams, r: f64, y: f64) -> Option<(Self, f64)> {
        let e = (r - y) * p.sensor_v_per_m; // sensor volts
        let mut deriv = self.deriv;
        let d = p.derivative.step(&mut deriv, e);
        let incr = p.ki_t2 * (e + self.e_prev); // trapezoid
        let pd = p.kp * e + d;
        let u_free = pd + self.integral + incr;
        // the integral is the command at zero error: it stays inside the actuator range
        let integral = p
            .limits
            .clamp(p.limits.integrate(self.integral, incr, pd, u_free));
        let u = pd + integral;
        // one test for all: a non-finite error makes the derivative state non-finite, and a
        // non-finite term makes the sum non-finite (so does a sum of finite terms beyond
        // 1e308, which no usable state reaches)
        if !(u + e + deriv.sum()).is_finite() {
            return None;
        }
        let next = Self {
            integral,
            e_prev: e,
            deriv,
        };
        Some((next, p.limits.clamp(u)))
    }

    /// The integral (V).
    pub fn integral(&self) -> f64 {
        self.integral
    }
}

/// PID controller: parameters and state.
#[derive(Clone, Copy, Debug)]
pub struct Pid {
    p: PidParams,
    st: PidState,
    latch: FaultLatch,
}

impl Pid {
    /// Controller at rest with zero integral.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::linear::{Pid, PidParams};
    /// use nanoservo_core::{Controller, OperatingPoint, OutputLimits, StepInput};
    ///
    /// // a PI (kd = 0) at 20 kHz holding 5 V, then a constant error of 0.1 sensor volts
    /// let limits = OutputLimits::new(0.0, 10.0)?;
    /// let (kp, ki, t, s) = (1.5, 6500.0, 5e-5, 2e5);
    /// let mut pid = Pid::new(PidParams::new(kp, ki, 0.0, 5000.0, t, s, limits)?);
    /// assert_eq!(pid.reset(OperatingPoint { y: 0.0, u: 5.0 }), Ok(()));
    /// let r = [0.1 / s];
    /// let e = r[0] * s;
    /// let u1 = pid.step(&StepInput::new(&r, 0.0));
    /// let u2 = pid.step(&StepInput::new(&r, 0.0));
    /// // proportional kick, then the trapezoid's ki T/2 (e_k + e_{k-1}) per sample
    /// let g = 0.5 * ki * t;
    /// assert!((u1 - (5.0 + kp * e + g * e)).abs() < 1e-12, "{u1}");
    /// assert!((u2 - (u1 + 2.0 * g * e)).abs() < 1e-12, "{u2}");
    /// assert_eq!(pid.fault(), None);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new(p: PidParams) -> Self {
        Self {
            p,
            st: PidState::default(),
            latch: FaultLatch::default(),
        }
    }
    /// Parameters.
    pub fn params(&self) -> &PidParams {
        &self.p
    }
    /// State.
    pub fn state(&self) -> &PidState {
        &self.st
    }
}

impl Controller for Pid {
    #[inline(never)]
    fn step(&mut self, input: &StepInput<'_>) -> f64 {
        let Some((r, y)) = position_input(input) else {
            return self.latch.trip(Fault::BadInput);
        };
        match self.st.next(&self.p, r, y) {
            Some((st, u)) => {
                self.st = st;
                self.latch.pass(u)
            }
            None => self.latch.trip(Fault::NonFiniteLaw),
        }
    }

    fn reset(&mut self, op: OperatingPoint) -> Result<(), Fault> {
        let Some(st) = finite_op(op)
            .ok()
            .and_then(|op| PidState::at_rest(&self.p, op.u))
        else {
            self.latch.trip(Fault::BadInput);
            return Err(Fault::BadInput);
        };
        self.st = st;
        self.latch = FaultLatch::new(st.integral);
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

    fn pid(limits: (f64, f64)) -> Pid {
        let l = OutputLimits::new(limits.0, limits.1).unwrap();
        Pid::new(PidParams::new(1.5, 6500.0, 0.0005, 5000.0, 5e-5, 2e5, l).unwrap())
    }

    /// The parameters as given; the sections are the trapezoid `k_i T/2 (1 + z^-1)/(1 - z^-1)`
    /// and the Tustin image of `k_d s/(s/ω_f + 1)`: `(2/T) k_d (1 - z^-1) / ((2/(T ω_f) + 1) +
    /// (1 - 2/(T ω_f)) z^-1)`, written out.
    #[test]
    fn parameters_and_sections_are_the_ones_given() {
        let (kp, ki, kd, fc, t) = (1.5, 6500.0, 5e-4, 5000.0, 5e-5);
        let p = *pid((0.0, 10.0)).params();
        assert_eq!(
            (p.kp(), p.ki(), p.kd(), p.derivative_cutoff_hz()),
            (kp, ki, kd, fc)
        );
        assert_eq!((p.sample_period_s(), p.sensor_v_per_m()), (t, 2e5));
        let g = 0.5 * ki * t;
        let i = p.integral_section();
        assert_eq!((i.b, i.a), ([g, g, 0.0], [-1.0, 0.0]));
        let c = 2.0 / (t * 2.0 * core::f64::consts::PI * fc);
        let (d0, d1) = (c + 1.0, 1.0 - c);
        let n = 2.0 / t * kd;
        let d = p.derivative_section();
        let want = [n / d0, -n / d0, d1 / d0];
        let got = [d.b[0], d.b[1], d.a[0]];
        for k in 0..3 {
            assert!(
                (got[k] - want[k]).abs() < 1e-12 * want[k].abs(),
                "{got:?} vs {want:?}"
            );
        }
        assert_eq!((d.b[2], d.a[1]), (0.0, 0.0));
    }

    #[test]
    fn integral_action_of_a_constant_error() {
        // e = 1 V (sensor): u = kp + ki t (trapezoid) + decaying derivative kick
        let mut c = pid((-1e9, 1e9));
        c.reset(OperatingPoint { y: 0.0, u: 0.0 }).unwrap();
        let r = [1.0 / 2e5];
        let mut u = 0.0;
        for _ in 0..2000 {
            u = c.step(&StepInput::new(&r, 0.0));
        }
        // after 2000 samples: I = 6500 * (1999 + 1/2... ) trapezoid from the first sample
        let integral = 6500.0 * 5e-5 * (2000.0 - 0.5);
        assert!((u - (1.5 + integral)).abs() < 1e-6, "{u}");
    }

    #[test]
    fn anti_windup_releases_immediately() {
        let mut c = pid((0.0, 10.0));
        c.reset(OperatingPoint { y: 0.0, u: 5.0 }).unwrap();
        let up = [1e-5]; // 2 V of error: saturates high
        for _ in 0..20_000 {
            assert!(c.step(&StepInput::new(&up, 0.0)) <= 10.0);
        }
        // integral held at the limit, so a reversed error leaves saturation at once
        let down = [-1e-5];
        let u = c.step(&StepInput::new(&down, 0.0));
        assert!(u < 10.0, "wound up: {u}");
    }

    #[test]
    fn an_increment_beyond_the_headroom_reaches_the_limit_instead_of_freezing() {
        // an integrator alone (kp = kd = 0), 9.9 V, and increments of 0.25 V against the 0.1 V
        // left: integration that only holds would freeze the command at 9.9 V for good
        let l = OutputLimits::new(0.0, 10.0).unwrap();
        let mut c = Pid::new(PidParams::new(0.0, 1e5, 0.0, 5000.0, 5e-5, 2e5, l).unwrap());
        c.reset(OperatingPoint { y: 0.0, u: 9.9 }).unwrap();
        let r = [0.1 / 2e5]; // 0.1 V of error: 2.5 V/V x 0.1 V per step
        let u: std::vec::Vec<f64> = (0..3).map(|_| c.step(&StepInput::new(&r, 0.0))).collect();
        assert_eq!(u, [10.0, 10.0, 10.0]);
        assert_eq!(c.state().integral(), 10.0);
        // and leaves the limit as soon as the (trapezoidal) increment turns negative
        let back: std::vec::Vec<f64> = (0..2)
            .map(|_| c.step(&StepInput::new(&[-r[0]], 0.0)))
            .collect();
        assert_eq!(back[0], 10.0); // (e + e_prev) = 0
        assert!(back[1] < 10.0, "{back:?}");
    }

    /// With a proportional term the integral stops at the headroom `10 - k_p e` the command
    /// leaves it: at 9.9 V, an error of 0.1 V (`k_p e` = 0.05 V) and an increment of 0.25 V,
    /// the free command would be 10.2 V, so the integral rises to 9.95 V, not to the limit.
    #[test]
    fn the_integral_stops_at_the_headroom_the_proportional_term_leaves() {
        let l = OutputLimits::new(0.0, 10.0).unwrap();
        let mut c = Pid::new(PidParams::new(0.5, 1e5, 0.0, 5000.0, 5e-5, 2e5, l).unwrap());
        c.reset(OperatingPoint { y: 0.0, u: 9.9 }).unwrap();
        let u = c.step(&StepInput::new(&[0.1 / 2e5], 0.0));
        assert_eq!(u, 10.0);
        let i = c.state().integral();
        assert!((i - 9.95).abs() < 1e-12, "{i}");
    }

    #[test]
    fn an_absurd_measurement_cannot_wind_the_integral_out_of_the_actuator_range() {
        let mut c = pid((0.0, 10.0));
        c.reset(OperatingPoint { y: 0.0, u: 5.0 }).unwrap();
        // 1e10 m: the error, the derivative kick and the increments are huge but finite
        for y in [0.0, 1e10, 0.0, -1e10, 0.0, 0.0] {
            let u = c.step(&StepInput::new(&[0.0], y));
            let i = c.state().integral();
            assert!((0.0..=10.0).contains(&i), "y = {y}: integral {i}");
            assert!((0.0..=10.0).contains(&u), "y = {y}: command {u}");
        }
        // 1e302 m overflows the error: the step is held with the state as it was
        let before = *c.state();
        let held = c.step(&StepInput::new(&[0.0], 0.0));
        let after_good = *c.state();
        assert_ne!(before, after_good);
        assert_eq!(c.step(&StepInput::new(&[1e302], -1e302)), held);
        assert_eq!(c.last_step_fault(), Some(Fault::NonFiniteLaw));
        assert_eq!(*c.state(), after_good);
    }

    #[test]
    fn bad_input_holds_the_command_and_is_reported() {
        let mut c = pid((0.0, 10.0));
        c.reset(OperatingPoint { y: 0.0, u: 3.0 }).unwrap();
        let u = c.step(&StepInput::new(&[1e-6], 0.0));
        assert_eq!(c.fault(), None);
        for bad in [
            StepInput::new(&[1e-6], f64::NAN),
            StepInput::new(&[f64::INFINITY], 0.0),
            StepInput::new(&[], 0.0),
        ] {
            assert_eq!(c.step(&bad), u);
            assert_eq!(c.fault(), Some(Fault::BadInput));
        }
        assert!(c.step(&StepInput::new(&[1e-6], 0.0)).is_finite());
        c.reset(OperatingPoint { y: 0.0, u: 3.0 }).unwrap();
        assert_eq!(c.fault(), None);
    }

    #[test]
    fn bumpless_reset_holds_the_operating_point() {
        let mut c = pid((0.0, 10.0));
        c.reset(OperatingPoint { y: 2e-5, u: 4.2 }).unwrap();
        for _ in 0..10 {
            let u = c.step(&StepInput::new(&[2e-5], 2e-5));
            assert!((u - 4.2).abs() < 1e-12);
        }
    }
}
