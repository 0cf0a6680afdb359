//! Integral resonant control with integral tracking, the damping-plus-tracking baseline of the
//! nanopositioning literature (beyond the paper).
//!
//! Integral resonant control (IRC; S. S. Aphale, A. J. Fleming, S. O. R. Moheimani, "Integral
//! resonant control of collocated smart structures", *Smart Materials and Structures* 16(2),
//! 439-446, 2007) adds a constant feedthrough `D < -G(0)` to the plant, so that `G(s) + D` has
//! its zeros *below* the first resonance, and closes an integrator `C(s) = -k/s` around it; the
//! root locus then loops far into the left half-plane and damps the mode for a wide range of
//! `k`. Tracking (A. J. Fleming, S. S. Aphale, S. O. R. Moheimani, "A new method for robust
//! damping and tracking control of scanning probe microscope positioning stages", *IEEE
//! Transactions on Nanotechnology* 9(4), 438-448, 2010) closes an integral loop around the
//! damped plant. Its proportional part places the tracking controller's zero on the pole the
//! damping loop induces (D. Russell, A. J. Fleming, S. S. Aphale, "Improving the positioning
//! bandwidth of the integral resonant control scheme through strategic zero placement", IFAC
//! World Congress, 2014); `kp = 0` is the plain integral tracking of Fleming et al.
//!
//! The feedthrough is implemented in the controller (the physical plant has none):
//! `u = C(s) (w - y - D u)` gives `u = k/(s - k D) (y - w)`, a first-order low-pass
//! `F(s) = k/(s + k |D|)` in positive feedback on the measured position (static gain
//! `1/|D| < 1/G(0)`). The damped plant `y/w` has static gain `G(0)/(G(0) + D) < 0`, so the
//! tracking controller enters with the sign that makes `y → r`:
//!
//! ```text
//! u = F(s) [ y + (k_p + k_i/s)(r - y) ]        (signals in sensor volts)
//! ```
//!
//! Discretisation section by section: `F` by Tustin prewarped at its corner `k |D|`, the
//! integral by the trapezoidal rule. Anti-windup by conditional integration at the
//! [`OutputLimits`] (the integral holds while a step would drive the command further out).

use crate::codec::{LoadError, LoopContext, Reader, Writer};
use crate::controller::{
    Controller, Fault, FaultLatch, OperatingPoint, OutputLimits, StepInput, finite_op,
    position_input,
};
use crate::error::{ParamError, non_negative, positive};
use crate::filter::biquad::{Biquad, BiquadState};

/// Validated IRC parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IrcParams {
    damping: Biquad,
    kp: f64,
    integral: Biquad,
    sensor_v_per_m: f64,
    limits: OutputLimits,
    // as given, for an export image
    damping_gain: f64,
    feedthrough: f64,
    ki: f64,
    sample_period_s: f64,
}

impl IrcParams {
    /// `damping_gain` `k` (rad/s) of `C(s) = -k/s`; `feedthrough` `D` (V/V, negative: the
    /// plant's static gain plus `D` must be negative for the damping loop to be stable on its
    /// own); `kp` (V/V) and `ki` (1/s) of the tracking controller; `sample_period_s` (s);
    /// `sensor_v_per_m` (V/m); command `limits`.
    ///
    /// # Errors
    /// A non-positive gain, `feedthrough >= 0`, a damping corner `k |D|` at or above Nyquist.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::linear::IrcParams;
    /// use nanoservo_core::{OutputLimits, ParamError};
    ///
    /// // k = 3000 rad/s, D = -1.5: the damping filter F = k/(s + k |D|) has static gain 1/|D|
    /// let limits = OutputLimits::new(0.0, 10.0)?;
    /// let p = IrcParams::new(3000.0, -1.5, 1.0, 1000.0, 5e-5, 2e5, limits)?;
    /// assert!((p.damping_section().dc_gain() - 1.0 / 1.5).abs() < 1e-12);
    /// // the feedthrough must be negative
    /// let e = IrcParams::new(3000.0, 1.5, 1.0, 1000.0, 5e-5, 2e5, limits).unwrap_err();
    /// let ParamError::NonPositive { name, .. } = e else { panic!("{e:?}") };
    /// assert!(name.starts_with("feedthrough"));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(
        damping_gain: f64,
        feedthrough: f64,
        kp: f64,
        ki: f64,
        sample_period_s: f64,
        sensor_v_per_m: f64,
        limits: OutputLimits,
    ) -> Result<Self, ParamError> {
        let k = positive("damping_gain", damping_gain)?;
        let d_abs = positive("feedthrough (its magnitude; D must be < 0)", -feedthrough)?;
        non_negative("kp", kp)?;
        non_negative("ki", ki)?;
        let t = positive("sample_period_s", sample_period_s)?;
        positive("sensor_v_per_m", sensor_v_per_m)?;
        let corner = k * d_abs;
        if corner * t >= 0.9 * core::f64::consts::PI {
            return Err(ParamError::Constraint {
                name: "damping_gain",
                requirement: "the damping filter's corner k |D| must lie below Nyquist",
            });
        }
        // F(s) = k / (s + k |D|)
        let damping = Biquad::tustin([0.0, 0.0, k], [0.0, 1.0, corner], t, Some(corner))?;
        Ok(Self {
            damping,
            kp,
            integral: Biquad::integrator(ki, t),
            sensor_v_per_m,
            limits,
            damping_gain,
            feedthrough,
            ki,
            sample_period_s: t,
        })
    }

    /// The discretised damping filter `F(z)`, for analysis.
    pub fn damping_section(&self) -> Biquad {
        self.damping
    }
    /// Proportional gain of the tracking controller (V/V).
    pub fn kp(&self) -> f64 {
        self.kp
    }
    /// The tracking integral (trapezoidal `ki/s`), for analysis.
    pub fn integral_section(&self) -> Biquad {
        self.integral
    }
    /// `k` of `C(s) = -k/s` (rad/s).
    pub fn damping_gain(&self) -> f64 {
        self.damping_gain
    }
    /// The feedthrough `D` (V/V, negative).
    pub fn feedthrough(&self) -> f64 {
        self.feedthrough
    }
    /// Integral gain of the tracking controller (1/s).
    pub fn ki(&self) -> f64 {
        self.ki
    }
    /// Sample period it was discretised at (s).
    pub fn sample_period_s(&self) -> f64 {
        self.sample_period_s
    }
    /// Sensor sensitivity used to scale positions (V/m).
    pub fn sensor_v_per_m(&self) -> f64 {
        self.sensor_v_per_m
    }
    /// Command limits.
    pub fn limits(&self) -> OutputLimits {
        self.limits
    }
}

/// The export image's IRC body (layout on [`Kind`](crate::any_controller::Kind)).
impl IrcParams {
    /// Writes `damping_gain | feedthrough | kp | ki`.
    pub(crate) fn write_image(&self, w: &mut Writer<'_>) {
        w.f64s(&[
            self.damping_gain(),
            self.feedthrough(),
            self.kp(),
            self.ki(),
        ]);
    }

    /// Reads what [`IrcParams::write_image`] writes, through [`IrcParams::new`] in the loop
    /// `cx`.
    pub(crate) fn read_image(r: &mut Reader<'_>, cx: &LoopContext) -> Result<Self, LoadError> {
        let mut v = [0.0; 4];
        r.f64s("irc", &mut v)?;
        let (t, s) = (cx.sample_period_s, cx.sensor_v_per_m);
        Ok(Self::new(v[0], v[1], v[2], v[3], t, s, cx.limits)?)
    }
}

/// IRC with integral tracking: parameters and state.
#[derive(Clone, Copy, Debug)]
pub struct Irc {
    p: IrcParams,
    damping: BiquadState,
    integral: f64,
    e_prev: f64,
    latch: FaultLatch,
}

impl Irc {
    /// Controller at rest.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::linear::{Irc, IrcParams};
    /// use nanoservo_core::{Controller, OperatingPoint, OutputLimits, StepInput};
    ///
    /// let limits = OutputLimits::new(0.0, 10.0)?;
    /// let mut c = Irc::new(IrcParams::new(3000.0, -1.5, 1.0, 1000.0, 5e-5, 2e5, limits)?);
    /// // reset at rest at 14 µm and 5 V: on the reference, the command stays at 5 V (bumpless)
    /// assert_eq!(c.reset(OperatingPoint { y: 1.4e-5, u: 5.0 }), Ok(()));
    /// for _ in 0..100 {
    ///     let u = c.step(&StepInput::new(&[1.4e-5], 1.4e-5));
    ///     assert!((u - 5.0).abs() < 1e-9, "{u}");
    /// }
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new(p: IrcParams) -> Self {
        Self {
            p,
            damping: BiquadState::default(),
            integral: 0.0,
            e_prev: 0.0,
            latch: FaultLatch::default(),
        }
    }
    /// Parameters.
    pub fn params(&self) -> &IrcParams {
        &self.p
    }
}

impl Irc {
    /// The state after one step and the command (V, clamped), or `None` if anything is not
    /// finite; the controller is not changed.
    #[inline]
    fn next(&self, r: f64, y: f64) -> Option<(BiquadState, f64, f64, f64)> {
        let p = &self.p;
        let s = p.sensor_v_per_m;
        let y = y * s;
        let r = r * s;
        let e = r - y;
        // trapezoidal: b0 = b1 = ki T/2
        let incr = p.integral.b[0] * (e + self.e_prev);
        // F has a positive static gain, so the command moves with the integral
        let mut trial = self.damping;
        let u_free = p
            .damping
            .step(&mut trial, y + p.kp * e + self.integral + incr);
        let mut integral = if p.limits.winds_up(u_free, incr) {
            self.integral
        } else {
            self.integral + incr
        };
        // the integral stays where its command at rest is inside the actuator range, for a
        // measurement within one actuator span of the reference (an absurd measurement cannot
        // wind it up)
        let f0 = p.damping.dc_gain();
        let (lo, hi) = (p.limits.min() / f0, p.limits.max() / f0);
        let span = hi - lo;
        let y_c = crate::controller::clamp(y, r - span, r + span);
        integral = crate::controller::clamp(integral, lo - y_c, hi - y_c);
        let mut damping = self.damping;
        let u = p.damping.step(&mut damping, y + p.kp * e + integral);
        if !(u + e + integral + damping.sum()).is_finite() {
            return None;
        }
        Some((damping, integral, e, p.limits.clamp(u)))
    }
}

impl Controller for Irc {
    fn step(&mut self, input: &StepInput<'_>) -> f64 {
        let Some((r, y)) = position_input(input) else {
            return self.latch.trip(Fault::BadInput);
        };
        match self.next(r, y) {
            Some((damping, integral, e, u)) => {
                self.damping = damping;
                self.integral = integral;
                self.e_prev = e;
                self.latch.pass(u)
            }
            None => self.latch.trip(Fault::NonFiniteLaw),
        }
    }

    fn reset(&mut self, op: OperatingPoint) -> Result<(), Fault> {
        let Ok(op) = finite_op(op) else {
            self.latch.trip(Fault::BadInput);
            return Err(Fault::BadInput);
        };
        let u = self.p.limits.clamp(op.u);
        let y = op.y * self.p.sensor_v_per_m;
        // at rest F's input x gives F(0) x = u
        let x = u / self.p.damping.dc_gain();
        let integral = x - y;
        if !integral.is_finite() {
            self.latch.trip(Fault::BadInput);
            return Err(Fault::BadInput);
        }
        self.damping = self.p.damping.steady_state(x, u);
        self.integral = integral;
        self.e_prev = 0.0;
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
    use crate::linear::frequency_response::{cdiv, close, measured_u_over_y};

    const T: f64 = 5e-5;

    fn params(ki: f64) -> IrcParams {
        let limits = OutputLimits::new(0.0, 10.0).unwrap();
        IrcParams::new(3000.0, -1.5, 1.0, ki, T, 2e5, limits).unwrap()
    }

    /// `u/y` (r = 0) against the module's law written out,
    /// `u = s F [1 - k_p - k_i/(jw)] y` with `F = k/(jw + k |D|)` by Tustin prewarped at the
    /// corner `k |D|` and the integral by the trapezoid (`w` warped to `(2/T) tan(wT/2)`).
    #[test]
    fn the_step_realises_the_irc_transfer_function() {
        let (k, d, kp, ki, sv): (f64, f64, f64, f64, f64) = (3000.0, -1.5, 0.4, 800.0, 2e5);
        let l = OutputLimits::new(-1e3, 1e3).unwrap();
        let p = IrcParams::new(k, d, kp, ki, T, sv, l).unwrap();
        let corner = k * d.abs();
        let c = corner / (0.5 * corner * T).tan();
        for f in [100.0, 1000.0, 2500.0, 4000.0] {
            let half = core::f64::consts::PI * f * T;
            let got = measured_u_over_y(&mut Irc::new(p), f, T, 1e-6);
            let filter = cdiv((k, 0.0), (corner, c * half.tan()));
            let wi = (2.0 / T) * half.tan();
            let tracking = (1.0 - kp, ki / wi);
            let want = (
                sv * (filter.0 * tracking.0 - filter.1 * tracking.1),
                sv * (filter.0 * tracking.1 + filter.1 * tracking.0),
            );
            assert!(
                close(got, want, 1e-11),
                "{f} Hz: u/y = {got:?} against {want:?}"
            );
        }
        assert_eq!(
            (p.damping_gain(), p.feedthrough(), p.kp(), p.ki()),
            (k, d, kp, ki)
        );
        assert_eq!((p.sample_period_s(), p.sensor_v_per_m()), (T, sv));
        assert_eq!(p.limits(), l);
    }

    /// As the PPF+I: an absurd reading moves the integral by at most one actuator span, the
    /// command stays in range, and an overflowing one is held with the state untouched.
    #[test]
    fn an_absurd_measurement_winds_the_integral_by_one_span_at_most() {
        let mut c = Irc::new(params(1000.0));
        let y0 = 1.4e-5;
        c.reset(OperatingPoint { y: y0, u: 5.0 }).unwrap();
        // the integral's range at rest: [u_min, u_max] / F(0) less the measurement (sensor V),
        // the measurement taken within one span (10 V / F(0) = 15 V) of the reference
        let (y0v, span) = (y0 * 2e5, 15.0);
        for y in [y0, 1e10, y0, -1e10, y0] {
            let u = c.step(&StepInput::new(&[y0], y));
            let i = c.integral;
            assert!(
                i >= -y0v - span - 1e-9 && i <= 15.0 - y0v + span + 1e-9,
                "y = {y}: {i}"
            );
            assert!((0.0..=10.0).contains(&u), "y = {y}: command {u}");
        }
        let i = c.integral;
        let u = c.step(&StepInput::new(&[y0], 1e305));
        assert_eq!(c.last_step_fault(), Some(Fault::NonFiniteLaw));
        assert_eq!(c.integral, i);
        assert!(u.is_finite());
    }

    /// Conditional integration: at rest 0.01 V below the limit, an increment that would take
    /// the command over it (`b0_F incr > 0.01 V`, `b0_F = k/(c + k|D|) ~ 0.067`) is not
    /// integrated; the command goes to the limit on the proportional path alone (kp = 0: it
    /// stays below). A measurement beyond a span pins the integral at the bound worked out by
    /// hand: `[u_min, u_max]/F(0) - (r -+ span)`, `F(0) = 1/1.5`, span 15 V.
    #[test]
    fn integration_holds_at_the_limit_and_the_integral_keeps_its_bounds() {
        let l = OutputLimits::new(0.0, 10.0).unwrap();
        let p = IrcParams::new(3000.0, -1.5, 0.0, 1e5, T, 2e5, l).unwrap();
        let mut c = Irc::new(p);
        let y0 = 1.4e-5; // 2.8 V
        c.reset(OperatingPoint { y: y0, u: 9.99 }).unwrap();
        let rest = c.integral;
        assert!((rest - (9.99 * 1.5 - 2.8)).abs() < 1e-12, "{rest}");
        // e = 0.06 V: incr = k_i T/2 e = 0.15 V, pushing 0.01 V over the limit
        let u = c.step(&StepInput::new(&[y0 + 0.06 / 2e5], y0));
        assert_eq!(c.integral, rest);
        assert!(u < 10.0, "{u}");
        // readings a span beyond the reference: the integral at its bound, exactly
        let mut c = Irc::new(params(1000.0));
        c.reset(OperatingPoint { y: y0, u: 5.0 }).unwrap();
        c.step(&StepInput::new(&[y0], 1e10)); // y_c = r + span = 17.8 V
        assert!(
            (c.integral - (10.0 * 1.5 - 17.8)).abs() < 1e-12,
            "{}",
            c.integral
        );
        c.step(&StepInput::new(&[y0], -1e10)); // y_c = r - span = -12.2 V
        assert!(
            (c.integral - (0.0 * 1.5 + 12.2)).abs() < 1e-12,
            "{}",
            c.integral
        );
        // on [-5, 10] V the span is 15 V / F(0) = 22.5 V: y_c = 25.3 V, the bound 15 - 25.3
        let l = OutputLimits::new(-5.0, 10.0).unwrap();
        let mut c = Irc::new(IrcParams::new(3000.0, -1.5, 1.0, 1000.0, T, 2e5, l).unwrap());
        c.reset(OperatingPoint { y: y0, u: 5.0 }).unwrap();
        c.step(&StepInput::new(&[y0], 1e10));
        let want = 10.0 * 1.5 - 25.3;
        assert!((c.integral - want).abs() < 1e-12, "{}", c.integral);
        // a huge but finite reading (1e308 sensor volts) is no fault (with kp = 1 it cancels
        // in the damping filter's input `y + kp e`): a command in range
        let mut c = Irc::new(params(1000.0));
        c.reset(OperatingPoint { y: y0, u: 5.0 }).unwrap();
        let u = c.step(&StepInput::new(&[y0], 5e302));
        assert_eq!(c.last_step_fault(), None);
        assert!((0.0..=10.0).contains(&u), "{u}");
    }

    /// The wind-up test uses the command the step would give, `F` stepped on
    /// `y + k_p e + I + ΔI`: with `k_p = 2` and a small error (0.01 V) that command moves by
    /// `b0 (k_p e + ΔI)`, a few mV from rest at 9.9 V, so the increment integrates freely.
    #[test]
    fn an_increment_that_stays_inside_the_range_integrates_freely() {
        let l = OutputLimits::new(0.0, 10.0).unwrap();
        let p = IrcParams::new(3000.0, -1.5, 2.0, 1e5, T, 2e5, l).unwrap();
        let b0 = p.damping.b[0];
        let mut c = Irc::new(p);
        let y0 = 1.4e-5;
        c.reset(OperatingPoint { y: y0, u: 9.9 }).unwrap();
        let rest = c.integral;
        let e = 0.01;
        let incr = 2.5 * e; // k_i T/2 e
        assert!(b0 * (2.0 * e + incr) < 0.1 && b0 * (2.0 + e + incr) > 0.1);
        let u = c.step(&StepInput::new(&[y0 + e / 2e5], y0));
        let want = rest + incr;
        assert!(
            (c.integral - want).abs() < 1e-12,
            "{} against {want}",
            c.integral
        );
        assert!(u < 10.0, "{u}");
    }

    #[test]
    fn feedthrough_must_be_negative_and_the_corner_below_nyquist() {
        let l = OutputLimits::new(0.0, 10.0).unwrap();
        assert!(IrcParams::new(3000.0, 1.5, 1.0, 100.0, T, 2e5, l).is_err());
        assert!(IrcParams::new(3000.0, 0.0, 1.0, 100.0, T, 2e5, l).is_err());
        assert!(IrcParams::new(1e6, -1.5, 1.0, 100.0, T, 2e5, l).is_err());
        assert!(IrcParams::new(3000.0, -1.5, -1.0, 100.0, T, 2e5, l).is_err());
    }

    #[test]
    fn damping_filter_is_k_over_s_plus_k_d() {
        // static gain 1/|D|; at the corner |F| = F(0)/sqrt(2) (exact at the prewarp frequency)
        let f = params(0.0).damping_section();
        assert!((f.dc_gain() - 1.0 / 1.5).abs() < 1e-12);
        let w = 3000.0 * 1.5;
        let z = (libm::cos(w * T), libm::sin(w * T));
        // H(z) = (b0 + b1 z^-1)/(1 + a1 z^-1) for a first-order section
        let zi = (z.0, -z.1);
        let num = (f.b[0] + f.b[1] * zi.0, f.b[1] * zi.1);
        let den = (1.0 + f.a[0] * zi.0, f.a[0] * zi.1);
        let mag = libm::hypot(num.0, num.1) / libm::hypot(den.0, den.1);
        assert!((mag * 1.5 - core::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
    }

    #[test]
    fn starts_bumpless_and_integrates_the_error() {
        let mut c = Irc::new(params(1000.0));
        let op = OperatingPoint { y: 10e-6, u: 5.0 };
        c.reset(op).unwrap();
        // at rest, zero error: the command holds
        for _ in 0..100 {
            let u = c.step(&StepInput::new(&[op.y], op.y));
            assert!((u - 5.0).abs() < 1e-12, "{u}");
        }
        // a positive error (r > y) raises the command
        let mut u = 0.0;
        for _ in 0..100 {
            u = c.step(&StepInput::new(&[op.y + 1e-7], op.y));
        }
        assert!(u > 5.0, "{u}");
        assert_eq!(c.fault(), None);
        // non-finite input holds the command and latches the fault
        let held = c.step(&StepInput::new(&[f64::NAN], op.y));
        assert_eq!(held, u);
        assert_eq!(c.fault(), Some(Fault::BadInput));
    }
}
