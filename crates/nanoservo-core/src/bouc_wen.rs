//! Bouc-Wen hysteresis, eq. (2), and its inverse compensator (Fig. 3).
//!
//! ```text
//! w = d u - h                                   (eq. 2, first line: H(t) = d u - h)
//! dh/dt = α1 du/dt - α2 |du/dt| h - α3 du/dt |h|  (eq. 2, second line)
//! ```
//!
//! The element is rate independent: dividing by `du/dt` gives an ODE in the *input* variable,
//! `dh/du = α1 - α2 σ h - α3 |h|` with `σ = sign(du/dt)`. On a monotone input segment and a
//! fixed sign of `h` this is linear in `h`, so it is integrated here in closed form, splitting
//! the segment where `h` crosses zero. Stepping is therefore exact for any input that is
//! monotone between the points it is evaluated at (a sampled staircase, a first-order
//! amplifier's exponential approach, ...), and independent of time and step size.
//!
//! Units follow the caller: `u` in input units (V), `w` and `h` in output units,
//! `d` and `α1` in output/input units, `α2`, `α3` in 1/input units.

use crate::error::{ParamError, positive};

/// How far `alpha3` may exceed `alpha2`, as a fraction of `alpha2 + alpha3`: the symmetric
/// element (`alpha2 = alpha3`, the common piezo case and the reference stage) sits on the
/// boundary of the class-I condition `alpha2 >= alpha3`, so an identified or perturbed one
/// falls either side of it. Inside the tolerance the element is in Ikhouane & Rodellar's
/// class II (`alpha2 >= 0 > alpha2 - alpha3`), bounded from every state below
/// `alpha1/(alpha3 - alpha2) >= h_bound / 0.05`, twenty times the bound it reaches from rest.
pub const ALPHA3_TOLERANCE: f64 = 0.05;

/// Validated Bouc-Wen parameters of the bounded class.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoucWenParams {
    d: f64,
    alpha1: f64,
    alpha2: f64,
    alpha3: f64,
}

impl BoucWenParams {
    /// `d` (output/input, > 0), `alpha1` (output/input, > 0), `alpha2`, `alpha3` (1/input).
    ///
    /// Requires the bounded-input bounded-output class of Ikhouane & Rodellar (*Systems with
    /// Hysteresis*, Wiley 2007, ch. 2; Ikhouane, Mañosa & Rodellar, Systems & Control Letters
    /// 56, 2007: with `A = alpha1`, `beta = alpha2`, `gamma = alpha3`, `n = 1`, class I is
    /// `A > 0`, `beta + gamma > 0`, `beta - gamma >= 0`, bounded from every initial state and
    /// thermodynamically admissible, Erlicher & Point 2004): `alpha1 > 0`,
    /// `alpha2 + alpha3 > 0` and `alpha2 >= alpha3` within [`ALPHA3_TOLERANCE`]. Then
    /// `|h| <= alpha1/(alpha2 + alpha3)` for every input when starting from `h = 0`.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::ParamError;
    /// use nanoservo_core::bouc_wen::BoucWenParams;
    ///
    /// // Low & Guo's element (µm/V): symmetric, so |h| stays below alpha1/(alpha2 + alpha3)
    /// let p = BoucWenParams::new(1.0773, 0.40648, 0.00833, 0.00833)?;
    /// assert_eq!(p.h_bound(), 0.40648 / (0.00833 + 0.00833));
    /// // alpha3 well above alpha2 leaves the bounded class: refused, naming alpha2
    /// let e = BoucWenParams::new(1.0, 0.4, 0.001, 0.01).unwrap_err();
    /// assert!(matches!(e, ParamError::Constraint { name: "alpha2", .. }));
    /// assert!(matches!(
    ///     BoucWenParams::new(0.0, 0.4, 0.01, 0.01),
    ///     Err(ParamError::NonPositive { name: "d", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(d: f64, alpha1: f64, alpha2: f64, alpha3: f64) -> Result<Self, ParamError> {
        positive("d", d)?;
        positive("alpha1", alpha1)?;
        crate::error::finite("alpha2", alpha2)?;
        crate::error::finite("alpha3", alpha3)?;
        if alpha2 + alpha3 <= 0.0 {
            return Err(ParamError::Constraint {
                name: "alpha2",
                requirement: "alpha2 + alpha3 > 0 (bounded hysteresis)",
            });
        }
        if alpha2 < alpha3 - ALPHA3_TOLERANCE * (alpha2 + alpha3) {
            return Err(ParamError::Constraint {
                name: "alpha2",
                requirement: "alpha2 >= alpha3, within 5 % of alpha2 + alpha3 (Ikhouane & \
                              Rodellar's bounded class: beyond it h grows without bound after a \
                              reversal from a state above alpha1/(alpha3 - alpha2))",
            });
        }
        Ok(Self {
            d,
            alpha1,
            alpha2,
            alpha3,
        })
    }

    /// Piezo constant `d`.
    pub fn d(&self) -> f64 {
        self.d
    }
    /// `α1`.
    pub fn alpha1(&self) -> f64 {
        self.alpha1
    }
    /// `α2`.
    pub fn alpha2(&self) -> f64 {
        self.alpha2
    }
    /// `α3`.
    pub fn alpha3(&self) -> f64 {
        self.alpha3
    }

    /// Bound on `|h|` reached from `h = 0`: `α1/(α2 + α3)`.
    pub fn h_bound(&self) -> f64 {
        self.alpha1 / (self.alpha2 + self.alpha3)
    }

    /// Largest `dh/du` over `|h| <= h_max`: `α1 + max(α2 - α3, 0) h_max` (at `h = -h_max`
    /// loading, or at `h = 0` when `α3 > α2`).
    fn max_slope(&self, h_max: f64) -> f64 {
        self.alpha1 + libm::fmax(self.alpha2 - self.alpha3, 0.0) * h_max
    }

    /// Smallest slope `dw/du = d - dh/du` over the states reached from rest:
    /// `d - α1 max(1, 2 α2/(α2 + α3))`; positive exactly when the element is invertible.
    pub fn min_slope(&self) -> f64 {
        self.d - self.max_slope(self.h_bound())
    }

    /// `dh/du` at state `h` moving in direction `sigma` (±1).
    pub fn slope(&self, h: f64, sigma: f64) -> f64 {
        self.alpha1 - self.alpha2 * sigma * h - self.alpha3 * libm::fabs(h)
    }

    /// `h` after moving the input a distance `xi >= 0` in direction `sigma` (±1) from state `h0`.
    pub fn advance(&self, h0: f64, sigma: f64, xi: f64) -> f64 {
        let a = sigma * self.alpha1; // dh/dξ = a - k h, ξ = σ (u - u0)
        let mut h = h0;
        let mut xi = xi;
        // At most one zero crossing per monotone segment (dh/dξ has the sign of σ throughout
        // the bounded class), so two passes suffice.
        for _ in 0..2 {
            let s_h = if h > 0.0 {
                1.0
            } else if h < 0.0 {
                -1.0
            } else {
                sigma
            };
            let k = self.alpha2 + sigma * s_h * self.alpha3; // >= alpha2 - alpha3 >= 0
            if h * sigma < 0.0 {
                // Moving towards zero: distance to the crossing.
                let xi_zero = if k > 0.0 {
                    libm::log1p(-k * h / a) / k
                } else {
                    -h / a
                };
                if xi_zero < xi {
                    xi -= xi_zero;
                    h = 0.0;
                    continue;
                }
            }
            return linear_response(h, a, k, xi);
        }
        linear_response(h, a, self.alpha2 + self.alpha3, xi)
    }
}

/// Solution of `dh/dξ = a - k h` after `xi`, stable for small `k xi`.
fn linear_response(h0: f64, a: f64, k: f64, xi: f64) -> f64 {
    if k > 0.0 {
        let kx = k * xi;
        h0 * libm::exp(-kx) - a * libm::expm1(-kx) / k
    } else {
        h0 + a * xi
    }
}

/// A Bouc-Wen element: parameters and its state `(u, h)`.
#[derive(Clone, Copy, Debug)]
pub struct BoucWen {
    params: BoucWenParams,
    u: f64,
    h: f64,
}

impl BoucWen {
    /// Virgin element (`h = 0`) at input `u0`.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::bouc_wen::{BoucWen, BoucWenParams};
    ///
    /// let (d, a1, a2, a3) = (1.0773, 0.40648, 0.00833, 0.00833);
    /// let mut e = BoucWen::new(BoucWenParams::new(d, a1, a2, a3)?, 0.0);
    /// assert_eq!((e.h(), e.output()), (0.0, 0.0));
    /// // rising from rest, dh/du = a1 - (a2 + a3) h: h = a1 (1 - exp(-k u))/k, k = a2 + a3
    /// let w = e.step(10.0);
    /// let k = a2 + a3;
    /// let h = a1 * (1.0 - (-k * 10.0f64).exp()) / k;
    /// assert!((w - (d * 10.0 - h)).abs() < 1e-12, "{w}");
    /// # Ok::<(), nanoservo_core::ParamError>(())
    /// ```
    pub fn new(params: BoucWenParams, u0: f64) -> Self {
        Self::with_state(params, u0, 0.0)
    }

    /// Element at input `u` with hysteretic state `h`.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::bouc_wen::{BoucWen, BoucWenParams};
    ///
    /// let p = BoucWenParams::new(1.0773, 0.40648, 0.00833, 0.00833)?;
    /// let mut e = BoucWen::with_state(p, 2.0, 0.1);
    /// assert_eq!(e.output(), 1.0773 * 2.0 - 0.1);
    /// // the same input again is no motion: the state and the output stay
    /// assert_eq!(e.step(2.0), 1.0773 * 2.0 - 0.1);
    /// assert_eq!(e.h(), 0.1);
    /// # Ok::<(), nanoservo_core::ParamError>(())
    /// ```
    pub fn with_state(params: BoucWenParams, u: f64, h: f64) -> Self {
        Self { params, u, h }
    }

    /// Parameters.
    pub fn params(&self) -> &BoucWenParams {
        &self.params
    }

    /// Current input.
    pub fn input(&self) -> f64 {
        self.u
    }

    /// Current hysteretic state `h`.
    pub fn h(&self) -> f64 {
        self.h
    }

    /// Current output `w = d u - h`, eq. (2).
    pub fn output(&self) -> f64 {
        self.params.d * self.u - self.h
    }

    /// Move the input to `u` along a monotone path and return the output `w`.
    /// Non-finite input leaves the state untouched and returns NaN, so the caller can detect it.
    pub fn step(&mut self, u: f64) -> f64 {
        if !u.is_finite() {
            return f64::NAN;
        }
        let du = u - self.u;
        if du != 0.0 {
            let sigma = if du > 0.0 { 1.0 } else { -1.0 };
            self.h = self.params.advance(self.h, sigma, libm::fabs(du));
            self.u = u;
        }
        self.output()
    }
}

/// Inverse-hysteresis compensator of Fig. 3: `u = (v + ĥ)/d`, with `ĥ` from the model driven by
/// `u` itself.
///
/// The implicit equation `d u - ĥ(u) = v` is solved exactly on each step (safeguarded Newton on
/// the closed-form segment solution), so a matched element in series with the compensator is
/// the identity at the sample points rather than lagging by one step.
#[derive(Clone, Copy, Debug)]
pub struct InverseBoucWen {
    model: BoucWen,
}

impl InverseBoucWen {
    /// Compensator for `params` with the model at input `u0`, `h = 0`.
    ///
    /// Requires [`BoucWenParams::min_slope`] `> 0` (`d > 2 α1 α2/(α2 + α3)`, and `d > α1`):
    /// then `w(u)` is strictly increasing on every branch and the inverse exists and is
    /// unique.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::ParamError;
    /// use nanoservo_core::bouc_wen::{BoucWen, BoucWenParams, InverseBoucWen};
    ///
    /// let p = BoucWenParams::new(1.0773, 0.40648, 0.00833, 0.00833)?;
    /// let mut inverse = InverseBoucWen::new(p, 0.0)?;
    /// let mut element = BoucWen::new(p, 0.0);
    /// // the compensator in front of a matched element: the identity, reversals included
    /// for v in [1.0, 5.0, 3.0, 8.0, -2.0] {
    ///     let w = element.step(inverse.step(v));
    ///     assert!((w - v).abs() < 1e-9, "{w} for {v}");
    /// }
    /// // d below the hysteresis' largest slope alpha1: no inverse, refused naming d
    /// let weak = BoucWenParams::new(0.3, 0.40648, 0.00833, 0.00833)?;
    /// assert!(matches!(
    ///     InverseBoucWen::new(weak, 0.0),
    ///     Err(ParamError::Constraint { name: "d", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(params: BoucWenParams, u0: f64) -> Result<Self, ParamError> {
        if params.d <= params.max_slope(params.h_bound()) {
            return Err(ParamError::Constraint {
                name: "d",
                requirement: "inverse hysteresis needs d > 2 alpha1 alpha2 / (alpha2 + alpha3) \
                              and d > alpha1",
            });
        }
        Ok(Self {
            model: BoucWen::new(params, u0),
        })
    }

    /// Place the internal model at input `u` with state `h` (for a bumpless start).
    pub fn set_state(&mut self, u: f64, h: f64) {
        self.model = BoucWen::with_state(self.model.params, u, h);
    }

    /// The internal model.
    pub fn model(&self) -> &BoucWen {
        &self.model
    }

    /// Command `u` that makes the modelled element output `v`.
    /// Non-finite `v`, or a `v` so large that the command overflows, returns NaN and leaves
    /// the state untouched.
    pub fn step(&mut self, v: f64) -> f64 {
        let (u, h) = self.solve(v);
        if u.is_finite() && h.is_finite() {
            self.model.u = u;
            self.model.h = h;
        }
        u
    }

    /// What [`InverseBoucWen::step`] would do, without doing it: the command `u` and the
    /// model's state `h` after it (`u` NaN if `v` is not finite or the command overflows).
    pub fn solve(&self, v: f64) -> (f64, f64) {
        if !v.is_finite() {
            return (f64::NAN, self.model.h);
        }
        let p = self.model.params;
        let u0 = self.model.u;
        let h0 = self.model.h;
        let gap = v - self.model.output();
        if gap == 0.0 {
            return (u0, h0);
        }
        let sigma = if gap > 0.0 { 1.0 } else { -1.0 };
        let target = libm::fabs(gap);
        // g(ξ) = σ (w(u0 + σ ξ) - v) + ... is increasing with slope in [m_min, d].
        let h_max = libm::fmax(p.h_bound(), libm::fabs(h0));
        let m_min = libm::fmax(p.d - p.max_slope(h_max), 1e-12 * p.d);
        let g = |xi: f64| -> (f64, f64) {
            let h = p.advance(h0, sigma, xi);
            // progress of w along the segment minus the required progress
            let val = p.d * xi - sigma * (h - h0) - target;
            let der = p.d - p.slope(h, sigma);
            (val, der)
        };
        let mut lo = 0.0;
        let mut hi = target / m_min;
        let mut xi = libm::fmin(target / (p.d - p.slope(h0, sigma)).max(m_min), hi);
        for _ in 0..60 {
            let (val, der) = g(xi);
            if val == 0.0 {
                break;
            }
            if val < 0.0 {
                lo = xi;
            } else {
                hi = xi;
            }
            let mut next = xi - val / der;
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            if libm::fabs(next - xi)
                <= 1e-15 * libm::fmax(libm::fabs(u0), 1.0) + 4.0 * f64::EPSILON * next
            {
                xi = next;
                break;
            }
            xi = next;
        }
        let u = u0 + sigma * xi;
        if !u.is_finite() {
            return (f64::NAN, h0); // |v| beyond what a double can invert
        }
        (u, p.advance(h0, sigma, xi))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> BoucWenParams {
        // Low & Guo style piezo set (um, V).
        BoucWenParams::new(1.0773, 0.40648, 0.00833, 0.00833).unwrap()
    }

    /// From rest, a step to the largest finite input either way leaves `h` finite and inside
    /// its bound `α1/(α2 + α3)` (the loop's rest state relies on it: `SmcCore::at_rest`).
    #[test]
    fn the_largest_step_from_rest_leaves_h_finite_and_bounded() {
        let p = params();
        let bound = p.alpha1() / (p.alpha2() + p.alpha3());
        for u in [f64::MAX, -f64::MAX] {
            let mut el = BoucWen::new(p, 0.0);
            el.step(u);
            let h = el.h();
            assert!(
                h.is_finite() && h.abs() <= bound * (1.0 + 1e-12),
                "{u}: h = {h}"
            );
            assert!(
                h * u > 0.0 && (h.abs() - bound).abs() < 1e-9 * bound,
                "{u}: h = {h}"
            );
            assert_eq!(el.input(), u);
        }
    }

    #[test]
    fn rejects_unbounded_classes() {
        assert!(matches!(
            BoucWenParams::new(1.0, 0.3, 0.001, 0.002),
            Err(ParamError::Constraint { name: "alpha2", .. })
        ));
        assert!(matches!(
            BoucWenParams::new(1.0, 0.3, -0.01, 0.0),
            Err(ParamError::Constraint { name: "alpha2", .. })
        ));
        assert!(matches!(
            BoucWenParams::new(1.0, 0.0, 0.01, 0.0),
            Err(ParamError::NonPositive { name: "alpha1", .. })
        ));
        assert!(matches!(
            BoucWenParams::new(f64::NAN, 0.1, 0.01, 0.0),
            Err(ParamError::NonFinite { name: "d", .. })
        ));
    }

    #[test]
    fn the_symmetric_boundary_has_a_tolerance_and_the_right_lowest_slope() {
        // 4 % of alpha2 + alpha3 past alpha2 = alpha3: accepted; the steepest dh/du is then
        // alpha1 at h = 0, so the lowest slope is d - alpha1 (not below it)
        let p = BoucWenParams::new(1.0, 0.3, 0.0096, 0.0104).unwrap();
        assert_eq!(p.min_slope(), 1.0 - 0.3);
        // on the loading branch from the far side the slope is alpha1 + (alpha2 - alpha3) h
        let q = BoucWenParams::new(1.0, 0.3, 0.03, 0.01).unwrap();
        let expected = 1.0 - (0.3 + 0.02 * 0.3 / 0.04);
        assert!((q.min_slope() - expected).abs() < 1e-15);
        // 6 % is not
        assert!(BoucWenParams::new(1.0, 0.3, 0.0094, 0.0106).is_err());
    }

    #[test]
    fn closed_form_matches_fine_euler_integration() {
        // Independent method: explicit Euler in u with 1e6 steps over a reversal.
        let p = params();
        let mut h_euler = 0.0;
        let path = [(0.0, 80.0), (80.0, -30.0), (-30.0, 50.0)];
        let mut bw = BoucWen::new(p, 0.0);
        for &(a, b) in &path {
            let n = 1_000_000;
            let du = (b - a) / n as f64;
            let sigma = if du > 0.0 { 1.0 } else { -1.0 };
            for _ in 0..n {
                h_euler += p.slope(h_euler, sigma) * du;
            }
            bw.step(b);
            // Euler's global error is O(du): here ~1e-4 relative.
            assert!(
                (bw.h() - h_euler).abs() < 1e-4 * p.h_bound(),
                "{} vs {}",
                bw.h(),
                h_euler
            );
        }
    }

    /// A deterministic pseudo-random input path (LCG), values in [-100, 100].
    fn path(n: usize, seed: u64) -> impl Iterator<Item = f64> {
        let mut x = seed;
        (0..n).map(move |_| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((x >> 11) as f64 / (1u64 << 53) as f64) * 200.0 - 100.0
        })
    }

    #[test]
    fn rate_independent_under_resampling_of_monotone_segments() {
        // Visiting the same turning points with 1 or 1000 intermediate samples per monotone
        // segment gives the same state at the turning points (to rounding).
        let p = params();
        let mut coarse = BoucWen::new(p, 0.0);
        let mut fine = BoucWen::new(p, 0.0);
        let mut prev = 0.0;
        for target in path(200, 3) {
            coarse.step(target);
            for k in 1..=1000 {
                fine.step(prev + (target - prev) * k as f64 / 1000.0);
            }
            prev = target;
            assert!(
                (coarse.h() - fine.h()).abs() < 1e-11 * p.h_bound(),
                "{} vs {}",
                coarse.h(),
                fine.h()
            );
        }
    }

    #[test]
    fn hysteretic_state_stays_within_its_bound() {
        for (i, &(a2, a3)) in [(0.00833, 0.00833), (0.02, 0.001), (0.01, -0.005)]
            .iter()
            .enumerate()
        {
            let p = BoucWenParams::new(1.0, 0.4, a2, a3).unwrap();
            let mut bw = BoucWen::new(p, 0.0);
            let mut worst: f64 = 0.0;
            for u in path(20_000, i as u64 + 1) {
                bw.step(u * 5.0);
                worst = worst.max(bw.h().abs());
            }
            assert!(
                worst <= p.h_bound() * (1.0 + 1e-12),
                "{worst} > {}",
                p.h_bound()
            );
            // and the bound is approached under large monotone excursions
            bw.step(1e4);
            assert!(bw.h() > 0.99 * p.h_bound());
        }
    }

    #[test]
    fn inverse_linearises_a_matched_element_to_a_tenth_of_a_percent() {
        let p = params();
        let mut inv = InverseBoucWen::new(p, 0.0).unwrap();
        let mut plant = BoucWen::new(p, 0.0);
        let (mut worst, mut lo, mut hi) = (0.0f64, f64::INFINITY, f64::NEG_INFINITY);
        for k in 0..20_000 {
            let t = k as f64 * 5e-5;
            let v = 60.0 * libm::sin(2.0 * core::f64::consts::PI * 5.0 * t) * (1.0 + t);
            let w = plant.step(inv.step(v));
            worst = worst.max((w - v).abs());
            lo = lo.min(v);
            hi = hi.max(v);
        }
        assert!(worst < 1e-3 * (hi - lo), "{worst}");
        assert!(
            worst < 1e-9 * (hi - lo),
            "exact solve expected, got {worst}"
        );
    }

    #[test]
    fn parameters_keep_the_values_they_were_built_from() {
        let p = BoucWenParams::new(1.5, 0.4, 0.03, -0.01).unwrap();
        assert_eq!(
            (p.d(), p.alpha1(), p.alpha2(), p.alpha3()),
            (1.5, 0.4, 0.03, -0.01)
        );
        assert!((p.h_bound() - 20.0).abs() < 1e-13);
    }

    /// Next to the invertibility limit (`d` 1e-9 above the largest slope `α1 + (α2 - α3) h_max`,
    /// the bracket 1e9 times the step) the matched pair is still the identity to rounding
    /// (1.4e-14 achieved on a 66 µm span).
    #[test]
    fn inverse_is_exact_next_to_the_invertibility_limit() {
        let (a1, a2, a3) = (0.5, 0.03, 0.01);
        let d = 2.0 * a1 * a2 / (a2 + a3) * (1.0 + 1e-9);
        let p = BoucWenParams::new(d, a1, a2, a3).unwrap();
        let mut inv = InverseBoucWen::new(p, 0.0).unwrap();
        let mut plant = BoucWen::new(p, 0.0);
        let mut worst = 0.0f64;
        for k in 0..3000 {
            let v = 30.0 * libm::sin(k as f64 * 0.01) + 3.0 * libm::sin(k as f64 * 0.137);
            let w = plant.step(inv.step(v));
            worst = worst.max((w - v).abs());
        }
        assert!(worst < 1e-13, "{worst}");
    }

    /// Large jumps of either sign from any state (across the loop, from saturation to the
    /// opposite one, tiny steps after big ones), on elements with `α3` of either sign and one
    /// next to the invertibility limit: the compensator in series with a matched element is the
    /// identity at every sample.
    #[test]
    fn inverse_is_exact_for_jumps_from_any_state() {
        let sets = [
            (1.0773, 0.40648, 0.00833, 0.00833),
            (1.5, 0.4, 0.03, -0.01),
            (1.0, 0.2, 0.05, 0.03),
            (2.0 * 0.5 * 0.03 / 0.04 * (1.0 + 1e-6), 0.5, 0.03, 0.01),
        ];
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for (d, a1, a2, a3) in sets {
            let p = BoucWenParams::new(d, a1, a2, a3).unwrap();
            let span = 4.0 * p.h_bound() * d;
            let mut inv = InverseBoucWen::new(p, 0.0).unwrap();
            let mut plant = BoucWen::new(p, 0.0);
            let mut v = 0.0;
            for k in 0..4000 {
                let x = uniform();
                v = match k % 4 {
                    0 => span * (2.0 * x - 1.0),       // anywhere
                    1 => -v + 1e-3 * span * (x - 0.5), // the opposite side
                    2 => v + 1e-6 * span * (x - 0.5),  // a tiny step
                    _ => v * (1.0 - 2.0 * x),          // back towards zero, maybe past it
                };
                let w = plant.step(inv.step(v));
                assert!(
                    (w - v).abs() <= 1e-12 * span,
                    "set {:?}, k {k}: w {w} for v {v}",
                    (d, a1, a2, a3)
                );
            }
        }
    }

    #[test]
    fn inverse_rejects_non_invertible_element() {
        // d below the largest slope 2 alpha1 alpha2 / (alpha2 + alpha3) = 0.8
        let p = BoucWenParams::new(0.7, 0.5, 0.03, 0.01).unwrap();
        assert!(matches!(
            InverseBoucWen::new(p, 0.0),
            Err(ParamError::Constraint { name: "d", .. })
        ));
    }

    #[test]
    fn non_finite_input_is_reported_not_absorbed() {
        let mut bw = BoucWen::new(params(), 1.0);
        bw.step(5.0);
        let h = bw.h();
        assert!(bw.step(f64::NAN).is_nan());
        assert_eq!(bw.h(), h);
        let mut inv = InverseBoucWen::new(params(), 0.0).unwrap();
        assert!(inv.step(f64::INFINITY).is_nan());
        assert!(inv.step(1.0).is_finite());
    }

    #[test]
    fn inverse_solves_implicit_equation() {
        let p = params();
        let mut inv = InverseBoucWen::new(p, 0.0).unwrap();
        let mut plant = BoucWen::new(p, 0.0);
        for k in 0..2000 {
            let v = 40.0 * libm::sin(k as f64 * 0.01) + 10.0 * libm::sin(k as f64 * 0.137);
            let u = inv.step(v);
            let w = plant.step(u);
            assert!((w - v).abs() < 1e-9, "k={k}: w={w} v={v}");
        }
    }
}
