//! PPF+I benchmark (section 5.3): positive position feedback damping plus integral tracking.
//!
//! `C_PPF(s) = 6.320e7 / (s^2 + 11740 s + 4.855e7)` in *positive* feedback on the measured
//! position, and the integral tracking loop `K_I/s` (`K_I = 1494`) around the damped plant:
//!
//! ```text
//! u = K_I/s (r - y) + C_PPF(s) y      (signals in sensor volts)
//! ```
//!
//! Discretised section by section: `C_PPF` by Tustin prewarped at its natural frequency
//! `sqrt(4.855e7)` rad/s, the integral by the trapezoidal rule. Anti-windup by conditional
//! integration at the [`OutputLimits`] (the integrator rises only to the headroom the PPF term
//! leaves, see [`OutputLimits::integrate`]), and the integral is kept inside the actuator range
//! less the PPF's static output, `[u_min, u_max] - C_PPF(0) y`, with the measurement `y` taken
//! within one actuator span (through `C_PPF(0)`) of the reference: in steady state that is the
//! range of integrals that keep the command in range, and one absurd measurement cannot wind
//! it up by more than a span.
//!
//! A step is computed aside and committed only when everything it produced is finite.

use crate::codec::{LoadError, LoopContext, Reader, Writer};
use crate::controller::{
    Controller, Fault, FaultLatch, OperatingPoint, OutputLimits, StepInput, all_finite, clamp,
    finite_op, position_input,
};
use crate::error::{ParamError, non_negative, positive};
use crate::filter::biquad::{Biquad, BiquadState};

/// Validated PPF+I parameters (with the values they were built from, for export).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PpfIParams {
    ppf_num: [f64; 3],
    ppf_den: [f64; 3],
    ki: f64,
    sample_period_s: f64,
    ppf: Biquad,
    ppf_dc: f64,
    /// the actuator span over `|C_PPF(0)|` (sensor V; infinite for a PPF without static gain)
    span_v: f64,
    ki_t2: f64,
    sensor_v_per_m: f64,
    limits: OutputLimits,
}

impl PpfIParams {
    /// `ppf_num = [n2, n1, n0]` and `ppf_den = [d2, d1, d0]` of `C_PPF(s)` (V/V, s in rad/s);
    /// `ki` integral gain (1/s); `sample_period_s` (s); `sensor_v_per_m` (V/m); command `limits`.
    ///
    /// # Errors
    /// A negative `ki`, a non-positive period or sensitivity, a PPF denominator without
    /// positive coefficients, or a section Tustin refuses.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::linear::PpfIParams;
    /// use nanoservo_core::{OutputLimits, ParamError};
    ///
    /// // the paper's PPF+I: C_PPF = 6.320e7 / (s^2 + 11740 s + 4.855e7), K_I = 1494
    /// let limits = OutputLimits::new(0.0, 10.0)?;
    /// let (num, den) = ([0.0, 0.0, 6.32e7], [1.0, 11740.0, 4.855e7]);
    /// let p = PpfIParams::new(num, den, 1494.0, 5e-5, 2e5, limits)?;
    /// // the discretised PPF keeps its static gain n0/d0
    /// let dc = p.ppf_section().dc_gain();
    /// assert!((dc - 6.32e7 / 4.855e7).abs() < 1e-9, "{dc}");
    /// assert!(matches!(
    ///     PpfIParams::new(num, [1.0, 0.0, 4.855e7], 1494.0, 5e-5, 2e5, limits),
    ///     Err(ParamError::Constraint { name: "ppf_den", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(
        ppf_num: [f64; 3],
        ppf_den: [f64; 3],
        ki: f64,
        sample_period_s: f64,
        sensor_v_per_m: f64,
        limits: OutputLimits,
    ) -> Result<Self, ParamError> {
        non_negative("ki", ki)?;
        let t = positive("sample_period_s", sample_period_s)?;
        positive("sensor_v_per_m", sensor_v_per_m)?;
        if !(ppf_den[0] > 0.0 && ppf_den[1] > 0.0 && ppf_den[2] > 0.0) {
            return Err(ParamError::Constraint {
                name: "ppf_den",
                requirement: "PPF denominator s^2 + 2 zeta w s + w^2 must have positive coefficients",
            });
        }
        let w = libm::sqrt(ppf_den[2] / ppf_den[0]);
        let prewarp = if w * t < 0.9 * core::f64::consts::PI {
            Some(w)
        } else {
            None
        };
        let ppf = Biquad::tustin(ppf_num, ppf_den, t, prewarp)?;
        let ppf_dc = ppf.dc_gain();
        if !ppf_dc.is_finite() {
            return Err(ParamError::Constraint {
                name: "ppf_num",
                requirement: "the PPF's static gain must be finite",
            });
        }
        let span_v = (limits.max() - limits.min()) / libm::fabs(ppf_dc);
        Ok(Self {
            ppf_num,
            ppf_den,
            ki,
            sample_period_s: t,
            ppf,
            ppf_dc,
            span_v,
            ki_t2: 0.5 * ki * t,
            sensor_v_per_m,
            limits,
        })
    }

    /// `C_PPF` numerator `[n2, n1, n0]`.
    pub fn ppf_num(&self) -> [f64; 3] {
        self.ppf_num
    }
    /// `C_PPF` denominator `[d2, d1, d0]`.
    pub fn ppf_den(&self) -> [f64; 3] {
        self.ppf_den
    }
    /// Integral gain (1/s).
    pub fn ki(&self) -> f64 {
        self.ki
    }
    /// Sample period (s).
    pub fn sample_period_s(&self) -> f64 {
        self.sample_period_s
    }
    /// The discretised PPF section, for analysis.
    pub fn ppf_section(&self) -> Biquad {
        self.ppf
    }
    /// The integral section as a biquad, for analysis.
    pub fn integral_section(&self) -> Biquad {
        Biquad {
            b: [self.ki_t2, self.ki_t2, 0.0],
            a: [-1.0, 0.0],
        }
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

/// The export image's PPF+I body (layout on [`Kind`](crate::any_controller::Kind)).
impl PpfIParams {
    /// Writes `ppf_num [3] | ppf_den [3] | ki`.
    pub(crate) fn write_image(&self, w: &mut Writer<'_>) {
        w.f64s(&self.ppf_num());
        w.f64s(&self.ppf_den());
        w.f64(self.ki());
    }

    /// Reads what [`PpfIParams::write_image`] writes, through [`PpfIParams::new`] in the loop
    /// `cx`.
    pub(crate) fn read_image(r: &mut Reader<'_>, cx: &LoopContext) -> Result<Self, LoadError> {
        let mut num = [0.0; 3];
        let mut den = [0.0; 3];
        r.f64s("ppfi.ppf_num", &mut num)?;
        r.f64s("ppfi.ppf_den", &mut den)?;
        let ki = r.f64("ppfi.ki")?;
        let (t, s) = (cx.sample_period_s, cx.sensor_v_per_m);
        Ok(Self::new(num, den, ki, t, s, cx.limits)?)
    }
}

/// PPF+I controller: parameters and state.
#[derive(Clone, Copy, Debug)]
pub struct PpfI {
    p: PpfIParams,
    ppf: BiquadState,
    integral: f64,
    e_prev: f64,
    latch: FaultLatch,
}

impl PpfI {
    /// Controller at rest.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::linear::{PpfI, PpfIParams};
    /// use nanoservo_core::{Controller, OperatingPoint, OutputLimits, StepInput};
    ///
    /// let limits = OutputLimits::new(0.0, 10.0)?;
    /// let (num, den) = ([0.0, 0.0, 6.32e7], [1.0, 11740.0, 4.855e7]);
    /// let p = PpfIParams::new(num, den, 1494.0, 5e-5, 2e5, limits)?;
    /// let mut c = PpfI::new(p);
    /// // reset at rest at 14 µm and 5 V: on the reference, the command stays at 5 V (bumpless)
    /// assert_eq!(c.reset(OperatingPoint { y: 1.4e-5, u: 5.0 }), Ok(()));
    /// for _ in 0..100 {
    ///     let u = c.step(&StepInput::new(&[1.4e-5], 1.4e-5));
    ///     assert!((u - 5.0).abs() < 1e-9, "{u}");
    /// }
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new(p: PpfIParams) -> Self {
        Self {
            p,
            ppf: BiquadState::default(),
            integral: 0.0,
            e_prev: 0.0,
            latch: FaultLatch::default(),
        }
    }
    /// Parameters.
    pub fn params(&self) -> &PpfIParams {
        &self.p
    }
    /// The integral (V).
    pub fn integral(&self) -> f64 {
        self.integral
    }
}

impl Controller for PpfI {
    #[inline(never)]
    fn step(&mut self, input: &StepInput<'_>) -> f64 {
        let Some((r, y)) = position_input(input) else {
            return self.latch.trip(Fault::BadInput);
        };
        let p = &self.p;
        let s = p.sensor_v_per_m;
        let r = r * s;
        let y = y * s;
        let e = r - y;
        let mut ppf = self.ppf;
        let damping = p.ppf.step(&mut ppf, y); // positive feedback
        let incr = p.ki_t2 * (e + self.e_prev);
        let u_free = damping + self.integral + incr;
        let integral = p.limits.integrate(self.integral, incr, damping, u_free);
        // the integral keeps the command in range together with the PPF's static output at
        // the measurement, the measurement taken within one actuator span of the reference
        // (through the PPF's static gain), so that an absurd reading cannot move the bound
        let y_plausible = clamp(y, r - p.span_v, r + p.span_v);
        let held = p.ppf_dc * y_plausible;
        let integral = clamp(integral, p.limits.min() - held, p.limits.max() - held);
        let u = damping + integral;
        // one test for all (a non-finite term makes the sum non-finite)
        if !(u + e + incr + ppf.sum()).is_finite() {
            return self.latch.trip(Fault::NonFiniteLaw);
        }
        self.ppf = ppf;
        self.integral = integral;
        self.e_prev = e;
        self.latch.pass(p.limits.clamp(u))
    }

    fn reset(&mut self, op: OperatingPoint) -> Result<(), Fault> {
        let Ok(op) = finite_op(op) else {
            self.latch.trip(Fault::BadInput);
            return Err(Fault::BadInput);
        };
        let p = &self.p;
        let u = p.limits.clamp(op.u);
        let y = op.y * p.sensor_v_per_m;
        let damping = p.ppf_dc * y;
        let ppf = p.ppf.steady_state(y, damping);
        let integral = u - damping;
        if !(all_finite(&[y, damping, integral]) && ppf.is_finite()) {
            self.latch.trip(Fault::BadInput);
            return Err(Fault::BadInput);
        }
        self.ppf = ppf;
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

    fn ppfi(ki: f64) -> PpfI {
        let l = OutputLimits::new(0.0, 10.0).unwrap();
        let p = PpfIParams::new(
            [0.0, 0.0, 6.32e7],
            [1.0, 11740.0, 4.855e7],
            ki,
            5e-5,
            2e5,
            l,
        )
        .unwrap();
        PpfI::new(p)
    }

    /// The paper's PPF+I at 20 kHz, `sensor_v_per_m` V/m, command range +-1000 V (never
    /// reached by the tests' small signals).
    fn wide(sensor_v_per_m: f64) -> PpfI {
        let l = OutputLimits::new(-1e3, 1e3).unwrap();
        let p = PpfIParams::new(
            [0.0, 0.0, 6.320e7],
            [1.0, 11740.0, 4.855e7],
            1494.0,
            5e-5,
            sensor_v_per_m,
            l,
        )
        .unwrap();
        PpfI::new(p)
    }

    /// `u/y` of the whole controller (r = 0) against the transfer function written out from
    /// section 5.3, `s (C_PPF - K_I/s)` with `s` the sensor sensitivity, mapped by Tustin:
    /// `C_PPF` at the analog frequency `c tan(wT/2)`, `c = w0/tan(w0 T/2)` (prewarped at its
    /// natural frequency `w0`), the integral at `(2/T) tan(wT/2)` (the plain trapezoid).
    #[test]
    fn the_step_realises_the_ppf_i_transfer_function() {
        let (t, ki, sv): (f64, f64, f64) = (5e-5, 1494.0, 2e5);
        let (num, den): ([f64; 3], [f64; 3]) = ([0.0, 0.0, 6.320e7], [1.0, 11740.0, 4.855e7]);
        let w0 = (den[2] / den[0]).sqrt();
        let c = w0 / (0.5 * w0 * t).tan();
        // periods of 200, 20, 16, 8 and 5 samples (the natural frequency is 1109 Hz)
        for f in [100.0, 1000.0, 1250.0, 2500.0, 4000.0] {
            let half = core::f64::consts::PI * f * t;
            let got = measured_u_over_y(&mut wide(sv), f, t, 1e-6);
            let wa = c * half.tan();
            let ppf = cdiv(
                (num[2] - num[0] * wa * wa, num[1] * wa),
                (den[2] - den[0] * wa * wa, den[1] * wa),
            );
            let wi = (2.0 / t) * half.tan();
            let want = (sv * ppf.0, sv * (ppf.1 + ki / wi)); // - K_I/(j wi) = +j K_I/wi
            // 3e-15 achieved
            assert!(
                close(got, want, 1e-11),
                "{f} Hz: u/y = {got:?} against {want:?}"
            );
        }
    }

    /// A constant error `e` (y = 0) through the trapezoid from rest: `u_k = K_I T (k + 1/2) s e`.
    #[test]
    fn a_constant_error_ramps_the_command_by_the_trapezoid() {
        let (t, ki, sv): (f64, f64, f64) = (5e-5, 1494.0, 2e5);
        let mut ctl = wide(sv);
        let r = 1e-6;
        for k in 0..50 {
            let u = ctl.step(&StepInput::new(&[r], 0.0));
            let expect = ki * t * (k as f64 + 0.5) * sv * r;
            assert!(
                (u - expect).abs() <= 1e-12 * expect,
                "k = {k}: {u} against {expect}"
            );
        }
    }

    /// Reset at an operating point `(y, u)` and held there (r = y): the command stays `u`, the
    /// integral `u - C_PPF(0) s y` with `C_PPF(0) = 6.32e7 / 4.855e7`; a non-finite point is
    /// refused and latched.
    #[test]
    fn reset_starts_bumpless_at_the_operating_point() {
        let sv = 2e5;
        let mut ctl = wide(sv);
        let (y, u0) = (2e-5, 3.0);
        ctl.reset(OperatingPoint { y, u: u0 }).unwrap();
        let dc = 6.32e7 / 4.855e7;
        assert!((ctl.integral() - (u0 - dc * sv * y)).abs() < 1e-12);
        for _ in 0..20 {
            let u = ctl.step(&StepInput::new(&[y], y));
            assert!((u - u0).abs() < 1e-12, "{u}");
        }
        assert_eq!(ctl.fault(), None);
        let before = ctl.integral();
        assert_eq!(
            ctl.reset(OperatingPoint {
                y: f64::NAN,
                u: 0.0
            }),
            Err(Fault::BadInput)
        );
        assert_eq!(ctl.fault(), Some(Fault::BadInput));
        assert_eq!(ctl.integral(), before);
    }

    #[test]
    fn parameters_keep_the_values_they_were_built_from() {
        let c = wide(2e5);
        let p = c.params();
        assert_eq!(p.ppf_num(), [0.0, 0.0, 6.320e7]);
        assert_eq!(p.ppf_den(), [1.0, 11740.0, 4.855e7]);
        assert_eq!(p.ki(), 1494.0);
        assert_eq!(p.sample_period_s(), 5e-5);
        assert_eq!(p.sensor_v_per_m(), 2e5);
        assert_eq!((p.limits().min(), p.limits().max()), (-1e3, 1e3));
        let l = OutputLimits::new(-1e3, 1e3).unwrap();
        let bad = |den: [f64; 3], ki: f64, t: f64, sv: f64| {
            PpfIParams::new([0.0, 0.0, 1.0], den, ki, t, sv, l).is_err()
        };
        assert!(bad([1.0, 11740.0, 0.0], 1494.0, 5e-5, 2e5));
        assert!(bad([1.0, 0.0, 4.855e7], 1494.0, 5e-5, 2e5));
        assert!(bad([0.0, 11740.0, 4.855e7], 1494.0, 5e-5, 2e5));
        assert!(bad([1.0, 11740.0, 4.855e7], -1.0, 5e-5, 2e5));
        assert!(bad([1.0, 11740.0, 4.855e7], 1494.0, 0.0, 2e5));
        assert!(bad([1.0, 11740.0, 4.855e7], 1494.0, 5e-5, 0.0));
        assert!(!bad([1.0, 11740.0, 4.855e7], 0.0, 5e-5, 2e5));
    }

    #[test]
    fn an_increment_beyond_the_headroom_reaches_the_limit_instead_of_freezing() {
        // at rest at 9.9 V, then increments of 0.25 V against the 0.1 V left (ki T/2 = 2.5)
        let mut c = ppfi(1e5);
        let y = 1e-5; // 2 V of sensor signal, held
        c.reset(OperatingPoint { y, u: 9.9 }).unwrap();
        let r = [y + 0.1 / 2e5];
        let u: std::vec::Vec<f64> = (0..3).map(|_| c.step(&StepInput::new(&r, y))).collect();
        assert_eq!(u, [10.0, 10.0, 10.0]);
    }

    /// Conditional integration against the PPF output of the step itself: the measurement
    /// drops 0.2 V below rest (the PPF's output lags, the static `C_PPF(0) y` drops at once)
    /// while an increment of 0.5 V pushes the command over 10 V: the integral rises only to the
    /// headroom `10 - damping`, `damping` the PPF section stepped here from its rest.
    #[test]
    fn an_increment_over_the_limit_stops_at_the_headroom_left_by_the_ppf() {
        let s = 2e5;
        // at 2.8 V of sensor signal and near 0 (PPF output 3.6 V and 0.03 V)
        for y0 in [1.4e-5, 1e-7] {
            let mut c = ppfi(1e5); // ki T/2 = 2.5
            c.reset(OperatingPoint { y: y0, u: 9.9 }).unwrap();
            let ppf = c.params().ppf_section();
            let dc = ppf.dc_gain();
            let mut st = ppf.steady_state(y0 * s, dc * y0 * s);
            let y1 = y0 - 1e-6;
            let damping = ppf.step(&mut st, y1 * s);
            let before = c.integral();
            let u = c.step(&StepInput::new(&[y0], y1));
            assert_eq!(u, 10.0);
            let want = 10.0 - damping;
            assert!(want > before && want < before + 0.5 && want < 10.0 - dc * y1 * s);
            let got = c.integral();
            assert!((got - want).abs() < 1e-12, "y0 = {y0}: {got} vs {want}");
        }
    }

    /// The integral's bounds are `[u_min, u_max] - C_PPF(0) y`: at rest at 5 V with the PPF
    /// holding 3.64 V (`y` = 2.8 V of sensor signal), the integral is 1.36 V, inside
    /// `[-3.64, 6.36]`, and the command holds 5 V; it is not lifted to `u_min + C_PPF(0) y`.
    #[test]
    fn at_rest_in_range_the_integral_is_not_moved_by_its_bounds() {
        let mut c = ppfi(1494.0);
        let y0 = 1.4e-5;
        c.reset(OperatingPoint { y: y0, u: 5.0 }).unwrap();
        let held = c.params().ppf_section().dc_gain() * y0 * 2e5;
        assert!((c.integral() - (5.0 - held)).abs() < 1e-12 && c.integral() < held);
        for _ in 0..20 {
            let u = c.step(&StepInput::new(&[y0], y0));
            assert!((u - 5.0).abs() < 1e-12, "{u}");
            assert!((c.integral() - (5.0 - held)).abs() < 1e-12);
        }
    }

    /// A reading far below the reference is taken one span below it: the integral then stops
    /// at exactly `u_max - C_PPF(0) (r - span)`, `span = (u_max - u_min)/C_PPF(0)`.
    #[test]
    fn an_absurdly_low_reading_is_taken_one_span_below_the_reference() {
        let mut c = ppfi(1494.0);
        let y0 = 1.4e-5;
        c.reset(OperatingPoint { y: y0, u: 5.0 }).unwrap();
        let dc = c.params().ppf_section().dc_gain();
        c.step(&StepInput::new(&[y0], -1e10));
        let r = y0 * 2e5;
        let want = 10.0 - dc * (r - 10.0 / dc);
        let got = c.integral();
        assert!((got - want).abs() < 1e-12 * want, "{got} against {want}");
    }

    #[test]
    fn an_absurd_measurement_winds_the_integral_by_one_span_at_most() {
        let mut c = ppfi(1494.0);
        let y0 = 1.4e-5;
        c.reset(OperatingPoint { y: y0, u: 5.0 }).unwrap();
        let dc = c.params().ppf_section().dc_gain();
        let held = dc * y0 * 2e5;
        for y in [y0, 1e10, y0, -1e10, y0, y0] {
            let u = c.step(&StepInput::new(&[y0], y));
            let i = c.integral();
            // within [u_min, u_max] - C_PPF(0) (r +- span / C_PPF(0))
            assert!(
                i >= -held - 10.0 - 1e-9 && i <= 10.0 - held + 10.0 + 1e-9,
                "y = {y}: integral {i}"
            );
            assert!((0.0..=10.0).contains(&u), "y = {y}: command {u}");
        }
        // a reading whose sensor volts overflow is held, the state as it was
        let i = c.integral();
        let u = c.step(&StepInput::new(&[y0], 1e305));
        assert_eq!(c.last_step_fault(), Some(Fault::NonFiniteLaw));
        assert_eq!(c.integral(), i);
        assert!(u.is_finite());
    }
}
