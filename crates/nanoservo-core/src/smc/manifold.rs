//! Recursive high-order fast terminal sliding manifold, eq. (19)-(22).
//!
//! ```text
//! s_0 = e,   s_j = s_{j-1} + α sig(s_{j-1})^{p_{j-1}/q_{j-1}} + β ds_{j-1}/dt,  j = 1..n-1   (19)
//! ```
//!
//! `ds_{n-1}/dt` is affine in `e^(n)` with coefficient `β^(n-1)` (eq. 22; every other term
//! needs only `e .. e^(n-1)`). [`ManifoldParams::evaluate`] returns the surfaces and
//! `K = ds_{n-1}/dt` evaluated with `e^(n) = 0`, so that the reaching law `ds_{n-1}/dt = R`
//! is met by `e^(n) = (R - K)/β^(n-1)` (eq. 35-37).
//!
//! Time may be scaled (`τ = ω_s t`): derivatives are then taken in `τ` and `β` becomes `β ω_s`;
//! the surfaces' values do not change.

use super::MAX_ORDER;
use super::jet::sig_pow_into;
use crate::codec::{LoadError, Reader, Writer};
use crate::error::{ParamError, positive};

/// Validated manifold parameters (with the exponents' integers, for export).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ManifoldParams {
    n: usize,
    alpha: f64,
    beta: f64,
    pq: [[u32; 2]; MAX_ORDER - 1],
    exponents: [f64; MAX_ORDER - 1],
    negligible_below: [f64; MAX_ORDER - 1],
}

/// Relative size below which a terminal term is dropped (far below double rounding).
const NEGLIGIBLE: f64 = 1e-20;

/// `|s_j|` below which `α sig(s_j)^r` changes no coefficient of `s_{j+1}` by more than
/// `NEGLIGIBLE` times its natural scale, for a jet of `len` coefficients.
///
/// With `f = f_0 (1 + u)`, `|u_k| <= ρ^k`, the coefficients of `|f|^r` are majorised by
/// `|f_0|^r binom(r+k-1, k) (2ρ)^k`, while the natural scale of the k-th coefficient is
/// `|f_0| ρ^k`; `ρ` cancels, leaving `α |f_0|^(r-1) max_k binom(r+k-1, k) 2^k < NEGLIGIBLE`.
fn negligible_threshold(alpha: f64, r: f64, len: usize) -> f64 {
    let mut c_max: f64 = 1.0;
    let mut binom = 1.0; // binom(r+k-1, k)
    for k in 1..len.saturating_sub(1) {
        binom *= (r + k as f64 - 1.0) / k as f64;
        c_max = c_max.max(binom * libm::pow(2.0, k as f64));
    }
    // α |f0|^(r-1) c_max < NEGLIGIBLE
    libm::pow(NEGLIGIBLE / (alpha * c_max), 1.0 / (r - 1.0))
}

/// Surfaces at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surfaces {
    /// `s_0 .. s_{n-1}` (entries beyond `n` are zero).
    pub s: [f64; MAX_ORDER],
    /// `ds_{n-1}/dt` with `e^(n) = 0`, in the time unit of the derivatives given.
    pub k: f64,
    /// Coefficient of `e^(n)` in `ds_{n-1}/dt`: `β^(n-1)` in that time unit.
    pub gain: f64,
}

fn odd(name: &'static str, v: u32) -> Result<f64, ParamError> {
    if v % 2 == 1 {
        Ok(v as f64)
    } else {
        Err(ParamError::Constraint {
            name,
            requirement: "p_j and q_j must be positive odd integers",
        })
    }
}

impl ManifoldParams {
    /// Design order `2 <= n <= 10`; `alpha > 0`; `beta > 0` (s); exponents `p_j/q_j`,
    /// `j = 0..n-2`, with `p_j`, `q_j` odd and `p_j/q_j > n - 1 - j` (non-singularity: the
    /// `(n-1-j)`-th derivative of `sig(s_j)^{p_j/q_j}` stays finite at `s_j = 0`).
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::ParamError;
    /// use nanoservo_core::smc::manifold::ManifoldParams;
    ///
    /// let m = ManifoldParams::new(2, 0.005, 1.25e-4, &[25], &[13])?;
    /// assert_eq!((m.order(), m.exponents()), (2, &[25.0 / 13.0][..]));
    /// assert_eq!(m.exponent_ratios(), &[[25, 13]]);
    /// // p_0/q_0 must exceed n - 1 = 1 (non-singular), and both must be odd
    /// assert!(matches!(
    ///     ManifoldParams::new(2, 0.005, 1.25e-4, &[13], &[13]),
    ///     Err(ParamError::Constraint { name: "p", .. })
    /// ));
    /// assert!(matches!(
    ///     ManifoldParams::new(2, 0.005, 1.25e-4, &[25], &[12]),
    ///     Err(ParamError::Constraint { name: "q", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(n: usize, alpha: f64, beta: f64, p: &[u32], q: &[u32]) -> Result<Self, ParamError> {
        if !(2..=MAX_ORDER).contains(&n) {
            return Err(ParamError::OutOfRange {
                name: "n",
                value: n as f64,
                min: 2.0,
                max: MAX_ORDER as f64,
            });
        }
        positive("alpha", alpha)?;
        positive("beta", beta)?;
        if p.len() != n - 1 || q.len() != n - 1 {
            return Err(ParamError::Constraint {
                name: "p",
                requirement: "p and q need n - 1 entries each",
            });
        }
        let mut exponents = [0.0; MAX_ORDER - 1];
        let mut negligible_below = [0.0; MAX_ORDER - 1];
        let mut pq = [[0; 2]; MAX_ORDER - 1];
        for j in 0..n - 1 {
            pq[j] = [p[j], q[j]];
            let r = odd("p", p[j])? / odd("q", q[j])?;
            if r <= (n - 1 - j) as f64 {
                return Err(ParamError::Constraint {
                    name: "p",
                    requirement: "p_j/q_j must exceed n - 1 - j (non-singular manifold)",
                });
            }
            exponents[j] = r;
            negligible_below[j] = negligible_threshold(alpha, r, n + 1 - j);
        }
        Ok(Self {
            n,
            alpha,
            beta,
            pq,
            exponents,
            negligible_below,
        })
    }

    /// Design order.
    pub fn order(&self) -> usize {
        self.n
    }
    /// `α`.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }
    /// `β` (s).
    pub fn beta(&self) -> f64 {
        self.beta
    }
    /// `[p_j, q_j]` as given.
    pub fn exponent_ratios(&self) -> &[[u32; 2]] {
        &self.pq[..self.n - 1]
    }
    /// `p_j/q_j`.
    pub fn exponents(&self) -> &[f64] {
        &self.exponents[..self.n - 1]
    }

    /// Surfaces from `e[k] = d^k e/dτ^k`, `k = 0..n-1`, with time scaled by `time_scale`
    /// (`τ = time_scale · t`; pass 1 for seconds). `e^(n)` is taken as zero.
    pub fn evaluate(&self, e: &[f64], time_scale: f64) -> Surfaces {
        let mut w = ManifoldWork::default();
        let (k, gain) = self.evaluate_into(e, time_scale, &mut w);
        Surfaces {
            s: *w.pending(),
            k,
            gain,
        }
    }

    /// [`ManifoldParams::evaluate`] with its buffers in `w` (no zeroing per call): the
    /// surfaces go to [`ManifoldWork::pending`] (until [`ManifoldWork::commit`] makes them
    /// the current ones); returns `(K, gain)`.
    #[inline]
    pub fn evaluate_into(&self, e: &[f64], time_scale: f64, w: &mut ManifoldWork) -> (f64, f64) {
        let n = self.n;
        let beta = self.beta * time_scale;
        // normalised Taylor coefficients of s_0 = e, with e^(n) = 0
        let f = &mut w.f;
        let m = e.len().min(n);
        for k in 0..m {
            f[k] = e[k] * INV_FACT[k];
        }
        for x in &mut f[m..=n] {
            *x = 0.0;
        }
        let s = &mut w.s[1 - w.cur];
        s[0] = f[0];
        // level j holds n + 1 - j coefficients; the next needs one fewer, so the top
        // coefficient of sig(s_j)^r (the one that would be singular at s_j = 0) is never formed
        let mut len = n + 1;
        for j in 0..n - 1 {
            let out = len - 1;
            // eq. (19): s_{j+1} = s_j + α sig(s_j)^r + β ds_j/dt, coefficient by coefficient
            if libm::fabs(f[0]) < self.negligible_below[j] {
                for k in 0..out {
                    f[k] += beta * (k + 1) as f64 * f[k + 1];
                }
            } else {
                let g = &mut w.g;
                sig_pow_into(&f[..len], self.exponents[j], &mut g[..out], &mut w.w);
                for k in 0..out {
                    f[k] = f[k] + self.alpha * g[k] + beta * (k + 1) as f64 * f[k + 1];
                }
            }
            len = out;
            s[j + 1] = f[0];
        }
        (f[1], (0..n - 1).fold(1.0, |g, _| g * beta))
    }
}

/// The manifold's part of the export image's body of the proposed controller (layout on
/// [`Kind`](crate::any_controller::Kind)).
impl ManifoldParams {
    /// Writes `alpha | beta | count (n - 1) | p [count] | q [count]`.
    pub(crate) fn write_image(&self, w: &mut Writer<'_>) {
        w.f64(self.alpha());
        w.f64(self.beta());
        w.count(self.exponent_ratios().len());
        for pq in self.exponent_ratios() {
            w.u32(pq[0]);
        }
        for pq in self.exponent_ratios() {
            w.u32(pq[1]);
        }
    }

    /// Reads what [`ManifoldParams::write_image`] writes, through [`ManifoldParams::new`] for
    /// a design of order `n`.
    pub(crate) fn read_image(r: &mut Reader<'_>, n: usize) -> Result<Self, LoadError> {
        let alpha = r.f64("manifold.alpha")?;
        let beta = r.f64("manifold.beta")?;
        let count = r.count("manifold.exponents", 1, MAX_ORDER - 1)?;
        let mut p = [0u32; MAX_ORDER - 1];
        let mut q = [0u32; MAX_ORDER - 1];
        for v in p.iter_mut().take(count) {
            *v = r.u32("manifold.p")?;
        }
        for v in q.iter_mut().take(count) {
            *v = r.u32("manifold.q")?;
        }
        Ok(Self::new(n, alpha, beta, &p[..count], &q[..count])?)
    }
}

/// Buffers of [`ManifoldParams::evaluate_into`], kept by the caller so that a step zeroes
/// and copies nothing: the surfaces of the last committed evaluation, the pending ones, and
/// scratch.
#[derive(Clone, Copy, PartialEq)]
pub struct ManifoldWork {
    s: [[f64; MAX_ORDER]; 2],
    cur: usize,
    f: [f64; MAX_ORDER + 1],
    g: [f64; MAX_ORDER + 1],
    w: [f64; MAX_ORDER + 1],
}

impl ManifoldWork {
    /// `s_0 .. s_{n-1}` of the last evaluation (entries beyond `n` are zero).
    pub fn pending(&self) -> &[f64; MAX_ORDER] {
        &self.s[1 - self.cur]
    }
    /// The surfaces of the last committed evaluation.
    pub fn committed(&self) -> &[f64; MAX_ORDER] {
        &self.s[self.cur]
    }
    /// The pending surfaces become the committed ones.
    #[inline]
    pub fn commit(&mut self) {
        self.cur = 1 - self.cur;
    }
    /// Committed surfaces back to zero.
    pub fn reset(&mut self) {
        self.s = [[0.0; MAX_ORDER]; 2];
        self.cur = 0;
    }
}

impl Default for ManifoldWork {
    fn default() -> Self {
        Self {
            s: [[0.0; MAX_ORDER]; 2],
            cur: 0,
            f: [0.0; MAX_ORDER + 1],
            g: [0.0; MAX_ORDER + 1],
            w: [0.0; MAX_ORDER + 1],
        }
    }
}

impl core::fmt::Debug for ManifoldWork {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        // the committed surfaces (diagnostics of the last step); the rest is scratch
        f.debug_struct("ManifoldWork")
            .field("surfaces", self.committed())
            .finish_non_exhaustive()
    }
}

/// `1/k!`.
const INV_FACT: [f64; MAX_ORDER + 1] = {
    let mut t = [1.0; MAX_ORDER + 1];
    let mut k = 1;
    while k <= MAX_ORDER {
        t[k] = t[k - 1] / k as f64;
        k += 1;
    }
    t
};

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> ManifoldParams {
        ManifoldParams::new(
            10,
            0.005,
            0.000035,
            &[129, 115, 103, 89, 77, 63, 51, 37, 25],
            &[13; 9],
        )
        .unwrap()
    }

    /// The threshold written out for a jet of 4 coefficients: `c_max = max(1, 2 r, 4 r (r+1)/2)`
    /// (`binom(r+k-1, k) 2^k`, k = 0..2) and `|f0| = (1e-20/(α c_max))^(1/(r-1))`.
    #[test]
    fn negligible_threshold_is_the_majorant_written_out() {
        for (alpha, r) in [(0.005, 25.0 / 13.0), (2.0, 1.5)] {
            let c_max = [1.0, 2.0 * r, 2.0 * r * (r + 1.0)]
                .into_iter()
                .fold(0.0f64, f64::max);
            let want = libm::pow(1e-20 / (alpha * c_max), 1.0 / (r - 1.0));
            let got = negligible_threshold(alpha, r, 4);
            assert!(
                (got - want).abs() < 1e-12 * want,
                "{alpha} {r}: {got} vs {want}"
            );
        }
    }

    /// `commit` swaps pending and committed, `reset` zeroes both and starts over, and `Debug`
    /// shows the committed surfaces.
    #[test]
    fn work_commits_resets_and_shows_its_committed_surfaces() {
        let m = paper();
        let e = [1e-7, 2e-4, -3e-1, 40.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut w = ManifoldWork::default();
        m.evaluate_into(&e, 1.0, &mut w);
        // s_0 = e_0: the first surface is the error itself
        assert_eq!(w.pending()[0], 1e-7);
        assert_eq!(w.committed(), &[0.0; MAX_ORDER]);
        let pending = *w.pending();
        w.commit();
        assert_eq!(w.committed(), &pending);
        let shown = std::format!("{w:?}");
        assert!(
            shown.starts_with("ManifoldWork { surfaces: [1e-7,") && shown.ends_with(", .. }"),
            "{shown}"
        );
        w.reset();
        assert_eq!(w.committed(), &[0.0; MAX_ORDER]);
        assert_eq!(w.pending(), &[0.0; MAX_ORDER]);
        // after a reset the next commit lands where a fresh work's would
        let mut fresh = ManifoldWork::default();
        m.evaluate_into(&e, 1.0, &mut fresh);
        m.evaluate_into(&e, 1.0, &mut w);
        fresh.commit();
        w.commit();
        assert_eq!(fresh.committed(), w.committed());
    }

    #[test]
    fn validation() {
        assert!(paper().order() == 10);
        let p = [129, 115, 103, 89, 77, 63, 51, 37, 25];
        assert!(matches!(
            ManifoldParams::new(
                10,
                0.005,
                3.5e-5,
                &[128, 115, 103, 89, 77, 63, 51, 37, 25],
                &[13; 9]
            ),
            Err(ParamError::Constraint { name: "p", .. })
        ));
        assert!(matches!(
            ManifoldParams::new(10, 0.005, 3.5e-5, &p, &[13, 13, 13, 13, 13, 13, 13, 13, 14]),
            Err(ParamError::Constraint { name: "q", .. })
        ));
        // 23/13 = 1.77 < 2 for the last-but-one exponent of n = 10 (needs > 1 only for j = 8)
        assert!(
            ManifoldParams::new(
                10,
                0.005,
                3.5e-5,
                &[129, 115, 103, 89, 77, 63, 51, 23, 25],
                &[13; 9]
            )
            .is_err()
        );
        assert!(matches!(
            ManifoldParams::new(1, 0.005, 3.5e-5, &[], &[]),
            Err(ParamError::OutOfRange { name: "n", .. })
        ));
        assert!(matches!(
            ManifoldParams::new(3, 0.0, 3.5e-5, &[51, 25], &[13, 13]),
            Err(ParamError::NonPositive { name: "alpha", .. })
        ));
        assert!(ManifoldParams::new(3, 0.005, 3.5e-5, &[25], &[13]).is_err());
    }

    #[test]
    fn affine_in_the_highest_derivative_with_gain_beta_power() {
        // ds_{n-1}/dt computed independently by a finite difference in time along an analytic
        // error e(t) = sum a_k t^k: compare K + gain e^(n) with it.
        let m = ManifoldParams::new(4, 0.3, 0.2, &[51, 37, 25], &[13, 13, 13]).unwrap();
        let coef = [0.7, -0.4, 0.9, 0.5, -0.3, 0.2];
        let derivs = |t: f64| -> [f64; 5] {
            let mut d = [0.0; 5];
            for (k, dk) in d.iter_mut().enumerate() {
                for (i, &a) in coef.iter().enumerate().skip(k) {
                    let mut f = 1.0;
                    for j in 0..k {
                        f *= (i - j) as f64;
                    }
                    *dk += a * f * libm::pow(t, (i - k) as f64);
                }
            }
            d
        };
        let t0 = 0.4;
        let h = 1e-5;
        let s3 = |t: f64| m.evaluate(&derivs(t)[..4], 1.0).s[3];
        let fd = (s3(t0 + h) - s3(t0 - h)) / (2.0 * h);
        let here = m.evaluate(&derivs(t0)[..4], 1.0);
        let e4 = derivs(t0)[4];
        let exact = here.k + here.gain * e4;
        assert!((here.gain - 0.2f64.powi(3)).abs() < 1e-15);
        assert!(
            (fd - exact).abs() < 1e-7 * exact.abs().max(1.0),
            "{fd} vs {exact}"
        );
    }

    #[test]
    fn linear_limit_is_the_binomial_surface() {
        // For tiny errors the terminal terms vanish and s_{n-1} = (1 + β d/dt)^{n-1} e.
        let m = paper();
        let e = [1e-12, 2e-9, -3e-6, 1e-3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let out = m.evaluate(&e, 1.0);
        let b: f64 = 0.000035;
        let mut want = 0.0;
        let mut binom = 1.0;
        for k in 0..4 {
            want += binom * libm::pow(b, k as f64) * e[k];
            binom = binom * (9 - k) as f64 / (k + 1) as f64;
        }
        assert!(
            (out.s[9] - want).abs() < 1e-12 * want.abs(),
            "{} vs {want}",
            out.s[9]
        );
    }

    #[test]
    fn dropping_negligible_terminal_terms_changes_nothing() {
        // Against a full evaluation by jets (no skipping), over errors from 1e-9 to 1e-1.
        let m = paper();
        for &scale in &[1e-9, 1e-7, 1e-5, 1e-3, 1e-1] {
            let e: [f64; 10] = core::array::from_fn(|k| {
                scale * (0.7 - 0.13 * k as f64) * libm::pow(3.0, k as f64)
            });
            let fast = m.evaluate(&e, 1.0);
            // reference: the same recursion with Jet, every term kept
            let mut d = [0.0; 11];
            d[..10].copy_from_slice(&e);
            let mut sj = crate::smc::jet::Jet::from_derivatives(&d);
            for j in 0..9 {
                sj = sj
                    .add(&sj.sig_pow(m.exponents()[j]).scale(m.alpha()))
                    .add(&sj.d().scale(m.beta()));
                assert!(
                    (sj.value() - fast.s[j + 1]).abs() <= 1e-14 * sj.value().abs().max(1e-300),
                    "s_{}",
                    j + 1
                );
            }
            let k = sj.derivative(1);
            assert!(
                (k - fast.k).abs() <= 1e-13 * k.abs(),
                "K at scale {scale}: {k} vs {}",
                fast.k
            );
        }
    }

    #[test]
    fn time_scaling_leaves_surfaces_unchanged() {
        let m = ManifoldParams::new(5, 0.05, 1e-3, &[77, 63, 51, 37], &[13; 4]).unwrap();
        let w = 4500.0;
        let e = [2e-3, 0.5, -40.0, 1e4, 0.0];
        let mut es = e;
        for (k, v) in es.iter_mut().enumerate() {
            *v /= libm::pow(w, k as f64);
        }
        let a = m.evaluate(&e, 1.0);
        let b = m.evaluate(&es, w);
        for j in 0..5 {
            assert!(
                (a.s[j] - b.s[j]).abs() < 1e-12 * a.s[j].abs().max(1e-300),
                "s_{j}"
            );
        }
        // K scales as 1/time: K_t = w K_tau
        assert!((a.k - w * b.k).abs() < 1e-9 * a.k.abs());
    }
}
