//! Stability numbers of section 4: convergence region, eq. (53)-(54), and settling-time
//! bound, eq. (49)-(51), (55)-(56), for the fractional-order fast fixed-time reaching law.

use super::reaching::ReachingParams;
pub use super::reaching::lemma2_factor;

/// `φ'1 = φ1 Γ(λ̌ + 1)/Γ(μ1 + λ̌ + 1)`, eq. (49).
pub fn phi1_prime(p: &ReachingParams, lambda_check: f64) -> f64 {
    p.phi1() * lemma2_factor(lambda_check, p.mu1())
}

/// `φ'2` at `|s|`, eq. (50): `φ2 Γ(λ3/λ4 + 1)/Γ(μ2 + λ3/λ4 + 1) - β^(n-1) Δ̄ / |s|^(λ3/λ4 + μ2)`.
/// `beta_pow` is `β^(n-1)`; `delta_bar` the TDE error bound of eq. (15).
pub fn phi2_prime(p: &ReachingParams, beta_pow: f64, delta_bar: f64, s_abs: f64) -> f64 {
    let c = p.phi2() * lemma2_factor(p.lambda34(), p.mu2());
    c - beta_pow * delta_bar / libm::pow(s_abs, p.lambda34() + p.mu2())
}

/// Radius of the convergence region `σ`, eq. (54).
pub fn convergence_radius(p: &ReachingParams, beta_pow: f64, delta_bar: f64) -> f64 {
    let c = p.phi2() * lemma2_factor(p.lambda34(), p.mu2());
    libm::pow(beta_pow * delta_bar / c, 1.0 / (p.lambda34() + p.mu2()))
}

/// Settling-time bound of eq. (56), `1/(φ'1 (λ̌ + μ1 - 1)) + 1/(φ'2 (1 - λ3/λ4 - μ2))`, for a
/// given `λ̌` and `φ'2`. `None` if `φ'2 <= 0` (inside the convergence region) or if an exponent
/// condition of Lemma 3 fails.
pub fn settling_time_bound(p: &ReachingParams, lambda_check: f64, phi2p: f64) -> Option<f64> {
    let e1 = lambda_check + p.mu1() - 1.0;
    let e2 = 1.0 - p.lambda34() - p.mu2();
    if !(phi2p > 0.0 && e1 > 0.0 && e2 > 0.0) {
        return None;
    }
    Some(1.0 / (phi1_prime(p, lambda_check) * e1) + 1.0 / (phi2p * e2))
}

/// Lemma 3 bound for `dx/dt = -a x^m1 - b x^m2` (`m1 > 1 > m2`): `1/(a(m1-1)) + 1/(b(1-m2))`,
/// eq. (10). It bounds the fixed-time law (27) directly; (28), linear for `|s| < 1`, is covered
/// only by comparison, so the bound is conservative for it.
pub fn lemma3_bound(a: f64, m1: f64, b: f64, m2: f64) -> Option<f64> {
    if a > 0.0 && b > 0.0 && m1 > 1.0 && m2 < 1.0 {
        Some(1.0 / (a * (m1 - 1.0)) + 1.0 / (b * (1.0 - m2)))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    //! The reaching laws (eq. 23, 26-28) against the bounds of Lemma 3 and eq. (56).
    use super::super::reaching::*;
    use crate::error::ParamError;
    use crate::filter::fractional::OustaloupParams;
    use crate::smc::stability;

    fn params() -> ReachingParams {
        ReachingParams::new(820.0, 40.0, 820.0, [6, 115], [4, 115], [5, 3, 3, 7]).unwrap()
    }

    fn law(kind: ReachingKind, dt: f64) -> ReachingLaw {
        let p = params();
        let d1 = OustaloupParams::new(-p.mu1(), 1.0, 0.4 / dt, 4, dt).unwrap();
        let d2 = OustaloupParams::new(-p.mu2(), 1.0, 0.4 / dt, 4, dt).unwrap();
        ReachingLaw::new(kind, p, d1, d2).unwrap()
    }

    /// Every settling time these tests expect is below this (s): a law that has not settled
    /// by then has failed, and a bound that exceeds it is wrong (this keeps a broken bound
    /// from running the Euler loop for hours).
    const SETTLE_CAP_S: f64 = 1.0;

    /// Time for `ds/dt = R(s)` (explicit Euler at `dt`) to bring `|s|` below `tol`, if within
    /// `t_max` (at most [`SETTLE_CAP_S`]).
    fn settle(kind: ReachingKind, s0: f64, dt: f64, tol: f64, t_max: f64) -> Option<f64> {
        let t_max = t_max.min(SETTLE_CAP_S);
        let mut l = law(kind, dt);
        let mut s = s0;
        let mut t = 0.0;
        while t < t_max {
            if s.abs() < tol {
                return Some(t);
            }
            s += dt * l.rate(s);
            t += dt;
        }
        None
    }

    /// `sign(s)|s|^r` written out.
    fn sig_by_hand(s: f64, r: f64) -> f64 {
        s.signum() * s.abs().powf(r)
    }

    /// The integer-order laws (eq. 26-28) and the law as proved, at values of `s` on both
    /// sides of 1 and of 0, against the formulas written out with `λ1/λ2 = 5/3`, `λ3/λ4 = 3/7`,
    /// `μ1 = 6/115`, `μ2 = 4/115` and `Γ` from libm.
    #[test]
    fn integer_order_laws_are_the_formulas_written_out() {
        let p = params();
        let (phi1, phi2, phi3) = (820.0, 40.0, 820.0);
        let (l12, l34, mu1, mu2) = (5.0 / 3.0, 3.0 / 7.0, 6.0 / 115.0, 4.0 / 115.0);
        assert_eq!((p.phi1(), p.phi2(), p.phi3()), (phi1, phi2, phi3));
        assert_eq!(
            (p.mu_ratios(), p.lambda()),
            ([[6, 115], [4, 115]], [5, 3, 3, 7])
        );
        assert!((p.mu1() - mu1).abs() < 1e-16 && (p.mu2() - mu2).abs() < 1e-16);
        assert!((p.lambda12() - l12).abs() < 1e-15 && (p.lambda34() - l34).abs() < 1e-15);
        let check = |s: f64| if s.abs() > 1.0 { l12 } else { 1.0 };
        let gamma = |l: f64, m: f64| libm::tgamma(l + 1.0) / libm::tgamma(l + m + 1.0);
        for s in [-3.0, -0.4, 0.25, 2.5] {
            let want = [
                (
                    ReachingKind::FiniteTime,
                    -phi1 * sig_by_hand(s, l12) - phi2 * sig_by_hand(s, l34) - phi3 * s,
                ),
                (
                    ReachingKind::FixedTime,
                    -phi1 * sig_by_hand(s, l12) - phi2 * sig_by_hand(s, l34),
                ),
                (
                    ReachingKind::FastFixedTime,
                    -phi1 * sig_by_hand(s, check(s)) - phi2 * sig_by_hand(s, l34),
                ),
                (
                    ReachingKind::FractionalAsProved,
                    -phi1 * gamma(check(s), mu1) * sig_by_hand(s, check(s) + mu1)
                        - phi2 * gamma(l34, mu2) * sig_by_hand(s, l34 + mu2),
                ),
            ];
            for (kind, want) in want {
                let got = law(kind, 1e-5).rate(s);
                assert!(
                    (got - want).abs() < 1e-12 * want.abs(),
                    "{kind:?} s = {s}: {got} vs {want}"
                );
            }
        }
        // λ̌ of eq. (24): λ1/λ2 outside the unit interval, 1 inside, their mean at |s| = 1
        assert_eq!(p.lambda_check(2.0), p.lambda12());
        assert_eq!(p.lambda_check(-2.0), p.lambda12());
        assert_eq!(p.lambda_check(0.5), 1.0);
        assert_eq!(p.lambda_check(-1.0), 0.5 + 0.5 * p.lambda12());
        // Lemma 2's factor: Γ(2)/Γ(3) = 1/2, Γ(3/2)/Γ(2) = √π/2
        assert!((stability::lemma2_factor(1.0, 1.0) - 0.5).abs() < 1e-15);
        let half = stability::lemma2_factor(0.5, 0.5);
        assert!((half - core::f64::consts::PI.sqrt() / 2.0).abs() < 1e-15);
        // a zero numerator is not a positive even number
        assert!(ReachingParams::new(820.0, 40.0, 0.0, [0, 115], [4, 115], [5, 3, 3, 7]).is_err());
    }

    /// Section 4's numbers written out: `φ'1`, `φ'2(|s|)` vanishing at the radius `σ` of
    /// eq. (54), the settling bound of eq. (56) and Lemma 3's bound with its conditions.
    #[test]
    fn stability_numbers_are_the_formulas_written_out() {
        let p = params();
        let (l34, mu1, mu2) = (3.0 / 7.0, 6.0 / 115.0, 4.0 / 115.0);
        let gamma = |l: f64, m: f64| libm::tgamma(l + 1.0) / libm::tgamma(l + m + 1.0);
        let lc = 5.0 / 3.0;
        let p1 = 820.0 * gamma(lc, mu1);
        assert!((stability::phi1_prime(&p, lc) - p1).abs() < 1e-12 * p1);
        let (bp, db) = (3.0, 0.7);
        let c2 = 40.0 * gamma(l34, mu2);
        let p2 = |s: f64| c2 - bp * db / s.powf(l34 + mu2);
        for s in [0.05, 0.5, 4.0] {
            let got = stability::phi2_prime(&p, bp, db, s);
            assert!((got - p2(s)).abs() < 1e-12 * c2, "s = {s}");
        }
        let sigma = stability::convergence_radius(&p, bp, db);
        let want = (bp * db / c2).powf(1.0 / (l34 + mu2));
        assert!((sigma - want).abs() < 1e-12 * want);
        assert!(stability::phi2_prime(&p, bp, db, sigma).abs() < 1e-12 * c2);
        // eq. (56)
        let phi2p = p2(4.0);
        let (e1, e2) = (lc + mu1 - 1.0, 1.0 - l34 - mu2);
        let t = stability::settling_time_bound(&p, lc, phi2p).unwrap();
        let want = 1.0 / (p1 * e1) + 1.0 / (phi2p * e2);
        assert!((t - want).abs() < 1e-12 * want);
        assert_eq!(stability::settling_time_bound(&p, lc, 0.0), None);
        assert_eq!(stability::settling_time_bound(&p, 1.0 - mu1, phi2p), None);
        assert!(stability::settling_time_bound(&p, 1.0 - mu1 + 1e-9, phi2p).is_some());
        // Lemma 3: 1/(a (m1 - 1)) + 1/(b (1 - m2)), only for a, b > 0, m1 > 1 > m2
        // (a = 3, m1 = 3: a (m1 - 1) = 6, where a + (m1 - 1) = 5 and 2 (3 - 1) = 2 + (3 - 1))
        let b3 = stability::lemma3_bound(3.0, 3.0, 4.0, 0.5).unwrap();
        assert!((b3 - (1.0 / 6.0 + 0.5)).abs() < 1e-15);
        for (a, m1, b, m2) in [
            (0.0, 3.0, 4.0, 0.5),
            (2.0, 1.0, 4.0, 0.5),
            (2.0, 3.0, 0.0, 0.5),
        ] {
            assert_eq!(stability::lemma3_bound(a, m1, b, m2), None);
        }
        assert_eq!(stability::lemma3_bound(2.0, 3.0, 4.0, 1.0), None);
    }

    #[test]
    fn validation() {
        assert!(matches!(
            ReachingParams::new(820.0, 40.0, 0.0, [5, 115], [4, 115], [5, 3, 3, 7]),
            Err(ParamError::Constraint { name: "mu1", .. })
        ));
        assert!(matches!(
            ReachingParams::new(820.0, 40.0, 0.0, [6, 114], [4, 115], [5, 3, 3, 7]),
            Err(ParamError::Constraint { name: "mu1", .. })
        ));
        assert!(matches!(
            ReachingParams::new(820.0, 40.0, 0.0, [6, 115], [60, 115], [5, 3, 3, 7]),
            Err(ParamError::OutOfRange { name: "mu2", .. })
        ));
        assert!(matches!(
            ReachingParams::new(820.0, 40.0, 0.0, [6, 115], [4, 115], [3, 5, 3, 7]),
            Err(ParamError::Constraint { name: "lambda", .. })
        ));
        assert!(matches!(
            ReachingParams::new(820.0, 40.0, 0.0, [6, 115], [4, 115], [5, 3, 5, 7]),
            Err(ParamError::Constraint { name: "lambda", .. })
        ));
        assert!(matches!(
            ReachingParams::new(820.0, 40.0, 0.0, [6, 115], [4, 115], [5, 3, 4, 7]),
            Err(ParamError::Constraint { name: "lambda", .. })
        ));
        assert!(matches!(
            ReachingParams::new(0.0, 40.0, 0.0, [6, 115], [4, 115], [5, 3, 3, 7]),
            Err(ParamError::NonPositive { name: "phi1", .. })
        ));
        let p = params();
        let d = OustaloupParams::new(-0.2, 1.0, 1000.0, 4, 1e-5).unwrap();
        assert!(
            ReachingLaw::new(ReachingKind::FractionalFastFixedTime, p, d, d).is_err(),
            "orders must be -mu"
        );
    }

    #[test]
    fn fixed_time_laws_settle_within_lemma_3_from_any_start() {
        let p = params();
        // eq. (27) and (28): a = phi1 with exponent lambda1/lambda2 > 1, b = phi2 with 3/7 < 1
        let bound =
            stability::lemma3_bound(p.phi1(), p.lambda12(), p.phi2(), p.lambda34()).unwrap();
        assert!(
            bound > 0.0 && bound < SETTLE_CAP_S,
            "Lemma 3 bound {bound} s"
        );
        for kind in [ReachingKind::FixedTime, ReachingKind::FastFixedTime] {
            for &s0 in &[0.01, 1.0, 30.0, 1e4, -1e4] {
                let t = settle(kind, s0, 1e-6, 1e-6, 2.0 * bound).unwrap_or(f64::INFINITY);
                assert!(t < bound, "{kind:?} from {s0}: {t} s >= bound {bound} s");
            }
        }
        // fixed time: a hundredfold larger start costs almost nothing more
        let t1 = settle(ReachingKind::FixedTime, 1e2, 1e-6, 1e-6, 1.0).unwrap();
        let t2 = settle(ReachingKind::FixedTime, 1e4, 1e-6, 1e-6, 1.0).unwrap();
        assert!(t2 < 1.2 * t1, "{t1} {t2}");
    }

    #[test]
    fn finite_time_law_converges() {
        for &s0 in &[0.5, 5.0, -50.0] {
            assert!(
                settle(ReachingKind::FiniteTime, s0, 1e-6, 1e-6, 1.0).is_some(),
                "from {s0}"
            );
        }
    }

    fn eq56_bound() -> f64 {
        let p = params();
        let c2 = stability::phi2_prime(&p, 0.0, 0.0, 1.0);
        let bound = stability::settling_time_bound(&p, 1.0, c2).unwrap();
        assert!(
            bound > 0.0 && bound < SETTLE_CAP_S / 4.0,
            "eq. (56) bound {bound} s"
        );
        bound
    }

    #[test]
    fn law_as_proved_settles_within_eq_56() {
        let bound = eq56_bound();
        for &s0 in &[0.05, 0.9, -5.0, 300.0] {
            let t = settle(
                ReachingKind::FractionalAsProved,
                s0,
                1e-6,
                1e-6,
                2.0 * bound,
            )
            .unwrap_or(f64::INFINITY);
            assert!(t < bound, "from {s0}: {t} s >= bound {bound} s");
        }
    }

    #[test]
    fn time_domain_fractional_law_converges_but_not_to_zero_within_eq_56() {
        // Measured behaviour of eq. (23) with Oustaloup operators: within the bound it brings
        // |s| below 1e-3 of its start, then keeps decaying (power-law memory tail), but it does
        // not reach 1e-6 within the bound. The bound (56) belongs to the law as proved.
        let bound = eq56_bound();
        for &s0 in &[0.9, 30.0, -1e4] {
            let t = settle(
                ReachingKind::FractionalFastFixedTime,
                s0,
                1e-6,
                1e-3 * s0.abs(),
                2.0 * bound,
            )
            .unwrap_or(f64::INFINITY);
            assert!(t < bound, "from {s0}: {t} s >= bound {bound} s");
            let mut l = law(ReachingKind::FractionalFastFixedTime, 1e-6);
            let (mut s, mut at_bound) = (s0, 0.0);
            let steps = (4.0 * bound / 1e-6) as usize;
            for k in 0..steps {
                s += 1e-6 * l.rate(s);
                if k == (bound / 1e-6) as usize {
                    at_bound = s.abs();
                }
            }
            assert!(
                s.abs() < at_bound,
                "from {s0}: no further decay ({at_bound} -> {})",
                s.abs()
            );
            assert!(
                at_bound > 1e-6,
                "from {s0}: reached zero within the bound after all"
            );
        }
    }
}
