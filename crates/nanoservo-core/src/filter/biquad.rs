//! Discrete second-order sections (biquads), transposed direct form II.
//!
//! `H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)`. Every linear filter in the
//! control loop is a cascade or parallel sum of these, discretised section by section from its
//! continuous prototype, never through one high-order polynomial.

use crate::error::{ParamError, finite, positive};

/// Coefficients of one section (`a0 = 1`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Biquad {
    /// Numerator `b0, b1, b2`.
    pub b: [f64; 3],
    /// Denominator `a1, a2` (`a0 = 1`).
    pub a: [f64; 2],
}

/// State of one section.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BiquadState {
    s: [f64; 2],
}

impl BiquadState {
    /// Both state values finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.s[0].is_finite() && self.s[1].is_finite()
    }
    /// Sum of the two state values (non-finite if either is).
    #[inline]
    pub fn sum(&self) -> f64 {
        self.s[0] + self.s[1]
    }
}

impl Biquad {
    /// Pass-through.
    pub const IDENTITY: Biquad = Biquad {
        b: [1.0, 0.0, 0.0],
        a: [0.0, 0.0],
    };

    /// Tustin (bilinear) image of `(n2 s^2 + n1 s + n0) / (d2 s^2 + d1 s + d0)`.
    ///
    /// `num = [n2, n1, n0]`, `den = [d2, d1, d0]` (first-order sections have `n2 = d2 = 0`).
    /// With `prewarp_rad_s = Some(w)` the map is `s = w/tan(w T/2) (z-1)/(z+1)`, exact at `w`.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::ParamError;
    /// use nanoservo_core::filter::Biquad;
    ///
    /// // a first-order low-pass w/(s + w) at 1 kHz, 20 kHz sampling: unit DC gain, stable
    /// let w = 2.0 * core::f64::consts::PI * 1000.0;
    /// let lp = Biquad::tustin([0.0, 0.0, w], [0.0, 1.0, w], 5e-5, Some(w))?;
    /// assert!((lp.dc_gain() - 1.0).abs() < 1e-15);
    /// assert!(lp.is_stable());
    /// assert_eq!(lp.b[2], 0.0); // first order: no hidden second pole
    /// // prewarping at Nyquist is refused by name
    /// let nyquist = core::f64::consts::PI / 5e-5;
    /// assert!(matches!(
    ///     Biquad::tustin([0.0, 0.0, w], [0.0, 1.0, w], 5e-5, Some(nyquist)),
    ///     Err(ParamError::Constraint { name: "prewarp_rad_s", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn tustin(
        num: [f64; 3],
        den: [f64; 3],
        sample_period_s: f64,
        prewarp_rad_s: Option<f64>,
    ) -> Result<Self, ParamError> {
        let t = positive("sample_period_s", sample_period_s)?;
        for (i, &v) in num.iter().chain(den.iter()).enumerate() {
            finite(if i < 3 { "num" } else { "den" }, v)?;
        }
        let c = match prewarp_rad_s {
            Some(w) => {
                let w = positive("prewarp_rad_s", w)?;
                if w * t >= core::f64::consts::PI {
                    return Err(ParamError::Constraint {
                        name: "prewarp_rad_s",
                        requirement: "prewarp frequency must be below Nyquist",
                    });
                }
                w / libm::tan(0.5 * w * t)
            }
            None => 2.0 / t,
        };
        // Multiply through by (z + 1)^order and divide by z^order. A first-order prototype
        // must use order 1: order 2 would add a cancelling pole-zero pair at z = -1, a
        // marginally stable hidden mode in the realisation.
        let first_order = num[0] == 0.0 && den[0] == 0.0;
        let map = |p: [f64; 3]| {
            if first_order {
                [p[1] * c + p[2], p[2] - p[1] * c, 0.0]
            } else {
                let c2 = c * c;
                [
                    p[0] * c2 + p[1] * c + p[2],
                    -2.0 * p[0] * c2 + 2.0 * p[2],
                    p[0] * c2 - p[1] * c + p[2],
                ]
            }
        };
        let bn = map(num);
        let an = map(den);
        if an[0] == 0.0 || !an[0].is_finite() {
            return Err(ParamError::Constraint {
                name: "den",
                requirement: "denominator must not vanish at s = 2/T (w/tan(wT/2) when prewarped)",
            });
        }
        Ok(Self {
            b: [bn[0] / an[0], bn[1] / an[0], bn[2] / an[0]],
            a: [an[1] / an[0], an[2] / an[0]],
        })
    }

    /// Trapezoidal integrator `gain T/2 (1 + z^-1)/(1 - z^-1)`, the Tustin image of `gain/s`.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::filter::{Biquad, BiquadState};
    ///
    /// // 2/s at T = 0.5: y_k = y_{k-1} + (x_k + x_{k-1}) / 2
    /// let i = Biquad::integrator(2.0, 0.5);
    /// let mut st = BiquadState::default();
    /// let y: Vec<f64> = (0..3).map(|_| i.step(&mut st, 1.0)).collect();
    /// assert_eq!(y, [0.5, 1.5, 2.5]);
    /// assert!(i.dc_gain().is_infinite());
    /// ```
    pub fn integrator(gain: f64, sample_period_s: f64) -> Self {
        let g = 0.5 * gain * sample_period_s;
        Self {
            b: [g, g, 0.0],
            a: [-1.0, 0.0],
        }
    }

    /// Gain at `z = 1` (infinite for an integrator).
    pub fn dc_gain(&self) -> f64 {
        (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1])
    }

    /// State at rest with constant input `x` and output `y` (for a bumpless start).
    pub fn steady_state(&self, x: f64, y: f64) -> BiquadState {
        // y = b0 x + s1 ; s1 = b1 x - a1 y + s2 ; s2 = b2 x - a2 y
        let s2 = self.b[2] * x - self.a[1] * y;
        BiquadState {
            s: [y - self.b[0] * x, s2],
        }
    }

    /// One sample.
    #[inline]
    pub fn step(&self, st: &mut BiquadState, x: f64) -> f64 {
        let y = self.b[0] * x + st.s[0];
        st.s[0] = self.b[1] * x - self.a[0] * y + st.s[1];
        st.s[1] = self.b[2] * x - self.a[1] * y;
        y
    }

    /// One sample from state `from` into `to` (the same arithmetic as [`Biquad::step`]), so
    /// that a step can be computed aside and committed later.
    #[inline]
    pub fn step_from(&self, from: &BiquadState, to: &mut BiquadState, x: f64) -> f64 {
        let y = self.b[0] * x + from.s[0];
        to.s[0] = self.b[1] * x - self.a[0] * y + from.s[1];
        to.s[1] = self.b[2] * x - self.a[1] * y;
        y
    }

    /// Poles are inside the unit circle (Jury conditions for a second-order denominator).
    pub fn is_stable(&self) -> bool {
        let (a1, a2) = (self.a[0], self.a[1]);
        a2.abs() < 1.0 && a1.abs() < 1.0 + a2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A denominator that vanishes at `s = 2/T` (a pole there) has no Tustin image: refused
    /// by name, never a section with infinite coefficients.
    #[test]
    fn a_denominator_vanishing_at_two_over_t_is_refused() {
        let t = 5e-5;
        let r = Biquad::tustin([0.0, 0.0, 1.0], [0.0, 1.0, -2.0 / t], t, None);
        assert!(
            matches!(r, Err(ParamError::Constraint { name: "den", .. })),
            "{r:?}"
        );
    }

    /// Both steppers against the difference equation written out,
    /// `y_k = b0 x_k + b1 x_{k-1} + b2 x_{k-2} - a1 y_{k-1} - a2 y_{k-2}`, on a section with
    /// every coefficient non-zero.
    #[test]
    fn steps_are_the_difference_equation() {
        let bq = Biquad {
            b: [0.3, -0.2, 0.15],
            a: [-0.5, 0.25],
        };
        let x: std::vec::Vec<f64> = (0..12).map(|k| ((k * 7 % 5) as f64) - 1.5).collect();
        let (mut a, mut b) = (BiquadState::default(), BiquadState::default());
        let mut y = std::vec::Vec::new();
        for k in 0..x.len() {
            let at = |v: &[f64], i: usize| if k >= i { v[k - i] } else { 0.0 };
            let want = bq.b[0] * x[k] + bq.b[1] * at(&x, 1) + bq.b[2] * at(&x, 2)
                - bq.a[0] * at(&y, 1)
                - bq.a[1] * at(&y, 2);
            y.push(want);
            let got = bq.step(&mut a, x[k]);
            let mut next = BiquadState::default();
            let got_from = bq.step_from(&b, &mut next, x[k]);
            b = next;
            assert!(
                (got - want).abs() < 1e-14 && (got_from - want).abs() < 1e-14,
                "k {k}"
            );
        }
    }

    /// Stability from poles placed by hand: `1 + a1 z^-1 + a2 z^-2` with poles `r e^{±jθ}` is
    /// `a = [-2 r cos θ, r²]`, with real poles `p, q` it is `a = [-(p + q), p q]`.
    #[test]
    fn stability_is_poles_strictly_inside_the_unit_circle() {
        let pair = |r: f64, th: f64| Biquad {
            b: [1.0, 0.0, 0.0],
            a: [-2.0 * r * th.cos(), r * r],
        };
        let real = |p: f64, q: f64| Biquad {
            b: [1.0, 0.0, 0.0],
            a: [-(p + q), p * q],
        };
        assert!(pair(0.99, 0.3).is_stable());
        assert!(!pair(1.0, 0.3).is_stable());
        assert!(!pair(1.01, 0.3).is_stable());
        assert!(real(0.5, -0.9).is_stable());
        assert!(!real(1.0, 0.5).is_stable()); // a pole on the circle at z = 1
        assert!(!real(-1.0, 0.5).is_stable()); // ... at z = -1
        assert!(!real(1.2, 0.1).is_stable());
        assert!(!real(0.5, -1.5).is_stable());
    }

    /// A non-finite coefficient is refused naming its polynomial; a state with one
    /// non-finite value is not finite.
    #[test]
    fn non_finite_coefficients_and_states_are_named() {
        let t = 5e-5;
        let named = |num: [f64; 3], den: [f64; 3]| match Biquad::tustin(num, den, t, None) {
            Err(ParamError::NonFinite { name, .. }) => name,
            other => panic!("{other:?}"),
        };
        assert_eq!(named([0.0, 0.0, f64::NAN], [1.0, 1.0, 1.0]), "num");
        assert_eq!(named([f64::INFINITY, 0.0, 1.0], [1.0, 1.0, 1.0]), "num");
        assert_eq!(named([0.0, 0.0, 1.0], [f64::NAN, 1.0, 1.0]), "den");
        assert_eq!(named([0.0, 0.0, 1.0], [1.0, 1.0, f64::NAN]), "den");
        let bq = Biquad::tustin([0.0, 0.0, 1.0], [1.0, 2.0, 1.0], t, None).unwrap();
        assert!(bq.steady_state(1.0, 1.0).is_finite());
        // s = [y - b0 x, b2 x - a2 y]
        let want = (2.0 - bq.b[0] * 3.0) + (bq.b[2] * 3.0 - bq.a[1] * 2.0);
        assert_eq!(bq.steady_state(3.0, 2.0).sum(), want);
        assert!(!bq.steady_state(f64::NAN, 1.0).is_finite());
        let mut st = BiquadState::default();
        bq.step(&mut st, 1.0);
        assert!(st.is_finite());
        let mut one_bad = st;
        one_bad.s[1] = f64::NAN;
        assert!(!one_bad.is_finite());
        let mut one_bad = st;
        one_bad.s[0] = f64::INFINITY;
        assert!(!one_bad.is_finite());
    }

    #[test]
    fn tustin_preserves_dc_gain_and_steady_state() {
        let t = 5e-5;
        let bq = Biquad::tustin([0.0, 0.0, 6.32e7], [1.0, 11740.0, 4.855e7], t, None).unwrap();
        assert!((bq.dc_gain() - 6.32e7 / 4.855e7).abs() < 1e-12);
        assert!(bq.is_stable());
        let mut st = bq.steady_state(2.0, 2.0 * bq.dc_gain());
        for _ in 0..10 {
            let y = bq.step(&mut st, 2.0);
            assert!((y - 2.0 * bq.dc_gain()).abs() < 1e-12);
        }
    }

    #[test]
    fn first_order_prototype_gives_a_first_order_section() {
        // Tustin of 1/(s/w + 1): one pole at (c - w)/(c + w), no hidden pole at z = -1.
        let t = 5e-5;
        let w = 2.0 * core::f64::consts::PI * 1000.0;
        let bq = Biquad::tustin([0.0, 0.0, 1.0], [0.0, 1.0 / w, 1.0], t, None).unwrap();
        let c = 2.0 / t;
        assert_eq!(bq.b[2], 0.0);
        assert_eq!(bq.a[1], 0.0);
        assert!((-bq.a[0] - (c - w) / (c + w)).abs() < 1e-15);
        assert!((bq.dc_gain() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn integrator_integrates_a_constant() {
        let t = 1e-3;
        let bq = Biquad::integrator(3.0, t);
        let mut st = BiquadState::default();
        let mut y = 0.0;
        for _ in 0..1000 {
            y = bq.step(&mut st, 1.0);
        }
        // trapezoid from a step at k = 0: y_k = 3 (k + 1/2) T
        assert!((y - 3.0 * 999.5 * t).abs() < 1e-12);
    }

    #[test]
    fn prewarp_is_exact_at_its_frequency() {
        let t = 5e-5;
        let w0 = 2.0 * core::f64::consts::PI * 3000.0;
        // Lowpass 1/(s/w0 + 1) has |H(j w0)| = 1/sqrt 2.
        let bq = Biquad::tustin([0.0, 0.0, 1.0], [0.0, 1.0 / w0, 1.0], t, Some(w0)).unwrap();
        let (c, s) = (libm::cos(w0 * t), libm::sin(w0 * t));
        let re_num = bq.b[0] + bq.b[1] * c + bq.b[2] * (c * c - s * s);
        let im_num = -bq.b[1] * s - bq.b[2] * 2.0 * s * c;
        let re_den = 1.0 + bq.a[0] * c + bq.a[1] * (c * c - s * s);
        let im_den = -bq.a[0] * s - bq.a[1] * 2.0 * s * c;
        let mag2 = (re_num * re_num + im_num * im_num) / (re_den * re_den + im_den * im_den);
        assert!((mag2 - 0.5).abs() < 1e-12);
    }
}
