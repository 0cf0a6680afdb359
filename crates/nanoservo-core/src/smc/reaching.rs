//! Reaching laws for the last surface `s = s_{n-1}`, behind one interface.
//!
//! - [`ReachingKind::FractionalFastFixedTime`], the paper's law, eq. (23)-(25) with the scaling
//!   that (35)-(37) imply (no `1/β^(n-1)` factor, see the notes):
//!   `ds/dt = -(φ1 D^-μ1 sig(s)^λ̌ + φ2 D^-μ2 sig(s)^(λ3/λ4))`,
//!   `λ̌ = λ1/λ2` for `|s| > 1`, `1` for `|s| < 1` (eq. 24-25);
//! - [`ReachingKind::FiniteTime`], eq. (26): `-φ1 sig^(λ1/λ2) - φ2 sig^(λ3/λ4) - φ3 s`;
//! - [`ReachingKind::FixedTime`], eq. (27): `-φ1 sig^(λ1/λ2) - φ2 sig^(λ3/λ4)`;
//! - [`ReachingKind::FastFixedTime`], eq. (28): `-φ1 sig^λ̌ - φ2 sig^(λ3/λ4)`;
//! - [`ReachingKind::FractionalAsProved`], eq. (23) read the way section 4 proves it: eq. (43)
//!   takes `D^-μ` with respect to `|s|` itself, which by Lemma 2 (eq. 46-47) makes the law
//!   `-φ'1 sig^(λ̌+μ1) - φ'2 sig^(λ3/λ4+μ2)`, an integer-order law to which Lemma 3 (hence the
//!   bound 56) applies exactly. The time-domain law (Oustaloup, as section 3.1 says it was
//!   implemented) has a fractional memory: it overshoots and then decays as a power law, so it
//!   is *not* covered by (56); the tests measure both.
//!
//! The fractional integrals `D^-μ` are Oustaloup operators in seconds ([`crate::filter::fractional`]).
//! `φ3` is not printed in the paper; it only enters eq. (26).

use super::jet::pow_pos;
use crate::codec::{LoadError, Reader, Writer};
use crate::error::{ParamError, finite, non_negative, positive};
use crate::filter::fractional::{MAX_OUSTALOUP_N, Oustaloup, OustaloupParams};

/// Which law.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReachingKind {
    /// eq. (23), the paper's.
    FractionalFastFixedTime,
    /// eq. (26).
    FiniteTime,
    /// eq. (27).
    FixedTime,
    /// eq. (28).
    FastFixedTime,
    /// eq. (23) with `D^-μ` in `|s|` (eq. 43-47), the form the stability proof uses.
    FractionalAsProved,
}

/// Validated gains and exponents (with the integers they were built from, for export).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReachingParams {
    phi1: f64,
    phi2: f64,
    phi3: f64,
    mu_ratios: [[u32; 2]; 2],
    lambda: [u32; 4],
    mu1: f64,
    mu2: f64,
    l12: f64,
    l34: f64,
}

fn ratio(name: &'static str, num: u32, den: u32, num_even: bool) -> Result<f64, ParamError> {
    let ok = den % 2 == 1 && num > 0 && (num % 2 == 0) == num_even;
    if !ok {
        return Err(ParamError::Constraint {
            name,
            requirement: if num_even {
                "mu must be a positive even over a positive odd integer"
            } else {
                "lambda_i must be positive odd integers"
            },
        });
    }
    Ok(num as f64 / den as f64)
}

impl ReachingParams {
    /// `phi1 > 0`, `phi2 >= 0` (0 switches the second term off: an ablation, not the paper's
    /// law) and `phi3 >= 0` (eq. 26 only); `mu1 = [even, odd]` in `(0, 1)`,
    /// `mu2 = [even, odd]` in `(0, 1/2)`; `lambda = [λ1, λ2, λ3, λ4]` odd with `λ1/λ2 > 1` and
    /// `0 < λ3/λ4 < 1/2`.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::ParamError;
    /// use nanoservo_core::smc::reaching::ReachingParams;
    ///
    /// // the paper's: phi1 = 820, phi2 = 40, mu1 = 6/115, mu2 = 4/115, lambda = 5/3, 3/7
    /// let p = ReachingParams::new(820.0, 40.0, 0.0, [6, 115], [4, 115], [5, 3, 3, 7])?;
    /// assert_eq!((p.mu1(), p.mu2()), (6.0 / 115.0, 4.0 / 115.0));
    /// assert_eq!((p.lambda12(), p.lambda34()), (5.0 / 3.0, 3.0 / 7.0));
    /// // mu is an even over an odd integer; mu2 below 1/2
    /// assert!(matches!(
    ///     ReachingParams::new(820.0, 40.0, 0.0, [5, 115], [4, 115], [5, 3, 3, 7]),
    ///     Err(ParamError::Constraint { name: "mu1", .. })
    /// ));
    /// assert!(matches!(
    ///     ReachingParams::new(820.0, 40.0, 0.0, [6, 115], [60, 115], [5, 3, 3, 7]),
    ///     Err(ParamError::OutOfRange { name: "mu2", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(
        phi1: f64,
        phi2: f64,
        phi3: f64,
        mu1: [u32; 2],
        mu2: [u32; 2],
        lambda: [u32; 4],
    ) -> Result<Self, ParamError> {
        positive("phi1", phi1)?;
        non_negative("phi2", phi2)?;
        finite("phi3", phi3)?;
        if phi3 < 0.0 {
            return Err(ParamError::OutOfRange {
                name: "phi3",
                value: phi3,
                min: 0.0,
                max: f64::INFINITY,
            });
        }
        let mu1v = ratio("mu1", mu1[0], mu1[1], true)?;
        let mu2v = ratio("mu2", mu2[0], mu2[1], true)?;
        if mu1v >= 1.0 {
            return Err(ParamError::OutOfRange {
                name: "mu1",
                value: mu1v,
                min: 0.0,
                max: 1.0,
            });
        }
        if mu2v >= 0.5 {
            return Err(ParamError::OutOfRange {
                name: "mu2",
                value: mu2v,
                min: 0.0,
                max: 0.5,
            });
        }
        let l12 = ratio("lambda", lambda[0], lambda[1], false)?;
        let l34 = ratio("lambda", lambda[2], lambda[3], false)?;
        if l12 <= 1.0 {
            return Err(ParamError::Constraint {
                name: "lambda",
                requirement: "lambda1/lambda2 must exceed 1",
            });
        }
        if l34 >= 0.5 {
            return Err(ParamError::Constraint {
                name: "lambda",
                requirement: "lambda3/lambda4 must lie in (0, 1/2)",
            });
        }
        Ok(Self {
            phi1,
            phi2,
            phi3,
            mu_ratios: [mu1, mu2],
            lambda,
            mu1: mu1v,
            mu2: mu2v,
            l12,
            l34,
        })
    }

    /// `φ1`.
    pub fn phi1(&self) -> f64 {
        self.phi1
    }
    /// `φ2`.
    pub fn phi2(&self) -> f64 {
        self.phi2
    }
    /// `φ3`.
    pub fn phi3(&self) -> f64 {
        self.phi3
    }
    /// `μ1`.
    pub fn mu1(&self) -> f64 {
        self.mu1
    }
    /// `μ2`.
    pub fn mu2(&self) -> f64 {
        self.mu2
    }
    /// `μ1` and `μ2` as `[numerator, denominator]`, as given.
    pub fn mu_ratios(&self) -> [[u32; 2]; 2] {
        self.mu_ratios
    }
    /// `λ1..λ4` as given.
    pub fn lambda(&self) -> [u32; 4] {
        self.lambda
    }
    /// `λ1/λ2`.
    pub fn lambda12(&self) -> f64 {
        self.l12
    }
    /// `λ3/λ4`.
    pub fn lambda34(&self) -> f64 {
        self.l34
    }

    /// `λ̌` of eq. (24) at `s`.
    pub fn lambda_check(&self, s: f64) -> f64 {
        let a = libm::fabs(s);
        if a > 1.0 {
            self.l12
        } else if a < 1.0 {
            1.0
        } else {
            0.5 + 0.5 * self.l12
        }
    }
}

/// `Γ(λ + 1)/Γ(μ + λ + 1)`, the factor Lemma 2 puts in front of `|s|^(λ+μ)` (eq. 46-47): the
/// law as proved (eq. 43) and the stability numbers ([`super::stability`]) both use it.
pub fn lemma2_factor(lambda: f64, mu: f64) -> f64 {
    libm::tgamma(lambda + 1.0) / libm::tgamma(mu + lambda + 1.0)
}

/// `sign(s) |s|^r`.
#[inline]
pub fn sig(s: f64, r: f64) -> f64 {
    if s == 0.0 {
        0.0
    } else if s > 0.0 {
        pow_pos(s, r)
    } else {
        -pow_pos(-s, r)
    }
}

/// A reaching law with its (fractional) state.
#[derive(Clone, Copy, Debug)]
pub struct ReachingLaw {
    kind: ReachingKind,
    p: ReachingParams,
    d1: Oustaloup,
    d2: Oustaloup,
}

impl ReachingLaw {
    /// `d_mu1`, `d_mu2`: the Oustaloup operators for `D^-μ1`, `D^-μ2` (their orders must be
    /// `-μ1`, `-μ2`; they are used by the fractional law only).
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::ParamError;
    /// use nanoservo_core::filter::OustaloupParams;
    /// use nanoservo_core::smc::reaching::{ReachingKind, ReachingLaw, ReachingParams};
    ///
    /// let p = ReachingParams::new(820.0, 40.0, 0.0, [6, 115], [4, 115], [5, 3, 3, 7])?;
    /// let d = |mu: f64| OustaloupParams::new(-mu, 1.0, 2000.0, 4, 5e-5);
    /// // eq. (26) at s = 1: every sig(1, r) is 1, so ds/dt = -(phi1 + phi2 + phi3)
    /// let mut law = ReachingLaw::new(ReachingKind::FiniteTime, p, d(p.mu1())?, d(p.mu2())?)?;
    /// assert_eq!(law.rate(1.0), -(820.0 + 40.0));
    /// assert_eq!(law.sample_period_s(), 5e-5);
    /// // the operators must be D^-mu1 and D^-mu2, in that order
    /// assert!(matches!(
    ///     ReachingLaw::new(ReachingKind::FiniteTime, p, d(p.mu2())?, d(p.mu1())?),
    ///     Err(ParamError::Constraint { name: "mu1", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(
        kind: ReachingKind,
        p: ReachingParams,
        d_mu1: OustaloupParams,
        d_mu2: OustaloupParams,
    ) -> Result<Self, ParamError> {
        let close = |a: f64, b: f64| libm::fabs(a - b) <= 1e-12 * libm::fabs(b);
        if !close(d_mu1.order(), -p.mu1) || !close(d_mu2.order(), -p.mu2) {
            return Err(ParamError::Constraint {
                name: "mu1",
                requirement: "the Oustaloup operators must have orders -mu1 and -mu2",
            });
        }
        if !close(d_mu1.sample_period_s(), d_mu2.sample_period_s()) {
            return Err(ParamError::Constraint {
                name: "sample_period_s",
                requirement: "the two Oustaloup operators must share one sample period",
            });
        }
        Ok(Self {
            kind,
            p,
            d1: Oustaloup::new(d_mu1),
            d2: Oustaloup::new(d_mu2),
        })
    }

    /// Sample period of its fractional operators (s).
    pub fn sample_period_s(&self) -> f64 {
        self.d1.params().sample_period_s()
    }

    /// Which law.
    pub fn kind(&self) -> ReachingKind {
        self.kind
    }
    /// Parameters.
    pub fn params(&self) -> &ReachingParams {
        &self.p
    }

    /// Fractional memory back to rest.
    pub fn reset(&mut self) {
        self.d1.reset();
        self.d2.reset();
    }

    /// The Oustaloup operators of `D^-μ1` and `D^-μ2`.
    pub fn operators(&self) -> [&Oustaloup; 2] {
        [&self.d1, &self.d2]
    }

    /// Desired `ds/dt` (1/s times the unit of `s`) for the current sample of `s`.
    #[inline]
    pub fn rate(&mut self, s: f64) -> f64 {
        let r = self.rate_pending(s);
        self.commit();
        r
    }

    /// [`ReachingLaw::rate`] with the fractional memory's new states kept pending: until
    /// [`ReachingLaw::commit`] the law is as it was. NaN if a new state is not finite.
    #[inline]
    pub fn rate_pending(&mut self, s: f64) -> f64 {
        let p = &self.p;
        match self.kind {
            ReachingKind::FractionalFastFixedTime => {
                let a = self.d1.step_pending(sig(s, p.lambda_check(s)));
                let b = self.d2.step_pending(sig(s, p.l34));
                -(p.phi1 * a + p.phi2 * b)
            }
            ReachingKind::FiniteTime => {
                -p.phi1 * sig(s, p.l12) - p.phi2 * sig(s, p.l34) - p.phi3 * s
            }
            ReachingKind::FixedTime => -p.phi1 * sig(s, p.l12) - p.phi2 * sig(s, p.l34),
            ReachingKind::FastFixedTime => {
                -p.phi1 * sig(s, p.lambda_check(s)) - p.phi2 * sig(s, p.l34)
            }
            ReachingKind::FractionalAsProved => {
                let l = p.lambda_check(s);
                -p.phi1 * lemma2_factor(l, p.mu1) * sig(s, l + p.mu1)
                    - p.phi2 * lemma2_factor(p.l34, p.mu2) * sig(s, p.l34 + p.mu2)
            }
        }
    }

    /// The pending step of [`ReachingLaw::rate_pending`] becomes current.
    #[inline]
    pub fn commit(&mut self) {
        if self.kind == ReachingKind::FractionalFastFixedTime {
            self.d1.commit();
            self.d2.commit();
        }
    }
}

/// The reaching kinds in the order of their byte in the export image.
const IMAGE_KINDS: [ReachingKind; 5] = [
    ReachingKind::FractionalFastFixedTime,
    ReachingKind::FiniteTime,
    ReachingKind::FixedTime,
    ReachingKind::FastFixedTime,
    ReachingKind::FractionalAsProved,
];

/// The reaching law's part of the export image's body of the proposed controller (layout on
/// [`Kind`](crate::any_controller::Kind)).
impl ReachingLaw {
    /// Writes `kind | phi1 | phi2 | phi3 | mu1 [2] | mu2 [2] | lambda [4]`, then each
    /// operator's `order | band_lo_hz | band_hi_hz | N`.
    pub(crate) fn write_image(&self, w: &mut Writer<'_>) {
        let tag = IMAGE_KINDS
            .iter()
            .position(|k| *k == self.kind())
            .unwrap_or(0);
        w.count(tag);
        let p = self.params();
        w.f64s(&[p.phi1(), p.phi2(), p.phi3()]);
        for mu in p.mu_ratios() {
            w.u32(mu[0]);
            w.u32(mu[1]);
        }
        for l in p.lambda() {
            w.u32(l);
        }
        for op in self.operators() {
            let o = op.params();
            let [lo, hi] = o.band_hz();
            w.f64s(&[o.order(), lo, hi]);
            w.count(o.n());
        }
    }

    /// Reads what [`ReachingLaw::write_image`] writes, through [`ReachingParams::new`],
    /// [`OustaloupParams::new`] at the loop's period `t` (s) and [`ReachingLaw::new`].
    pub(crate) fn read_image(r: &mut Reader<'_>, t: f64) -> Result<Self, LoadError> {
        let kind = IMAGE_KINDS[r.count("reaching.kind", 0, IMAGE_KINDS.len() - 1)?];
        let phi1 = r.f64("reaching.phi1")?;
        let phi2 = r.f64("reaching.phi2")?;
        let phi3 = r.f64("reaching.phi3")?;
        let mut ints = [0u32; 8];
        for v in &mut ints {
            *v = r.u32("reaching.mu_lambda")?;
        }
        let p = ReachingParams::new(
            phi1,
            phi2,
            phi3,
            [ints[0], ints[1]],
            [ints[2], ints[3]],
            [ints[4], ints[5], ints[6], ints[7]],
        )?;
        let d1 = read_operator(r, t)?;
        let d2 = read_operator(r, t)?;
        Ok(Self::new(kind, p, d1, d2)?)
    }
}

/// One fractional operator of the reaching law, at the loop's period `t` (s).
fn read_operator(r: &mut Reader<'_>, t: f64) -> Result<OustaloupParams, LoadError> {
    let order = r.f64("oustaloup.order")?;
    let lo = r.f64("oustaloup.band_lo_hz")?;
    let hi = r.f64("oustaloup.band_hi_hz")?;
    let n = r.count("oustaloup.n", 1, MAX_OUSTALOUP_N)?;
    Ok(OustaloupParams::new(order, lo, hi, n, t)?)
}
