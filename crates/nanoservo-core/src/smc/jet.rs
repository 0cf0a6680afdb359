//! Truncated Taylor arithmetic ("jets"): a value and its first derivatives, propagated exactly
//! through `+`, scaling, time differentiation and `sig(x)^r = sign(x)|x|^r`.
//!
//! A jet stores normalised Taylor coefficients `c_k = f^(k)(t)/k!`, `k < len`. This is how the
//! high derivatives of the nested surfaces of eq. (19)-(22) are computed: no symbolic
//! expansion, no numerical differencing.

pub use crate::limits::JET_CAPACITY;

/// `1/k!` for `k < JET_CAPACITY`.
const INV_FACT: [f64; JET_CAPACITY] = {
    let mut t = [1.0; JET_CAPACITY];
    let mut k = 1;
    while k < JET_CAPACITY {
        t[k] = t[k - 1] / k as f64;
        k += 1;
    }
    t
};

/// A truncated Taylor expansion with `len` coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet {
    c: [f64; JET_CAPACITY],
    len: usize,
}

impl Jet {
    /// From `d[k] = f^(k)` (at most [`JET_CAPACITY`] entries are used).
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::smc::jet::Jet;
    ///
    /// // sin about 0: sin, cos, -sin, -cos = 0, 1, 0, -1; its square has (sin^2)'' = 2 cos(2t) = 2
    /// let sin = Jet::from_derivatives(&[0.0, 1.0, 0.0, -1.0]);
    /// assert_eq!(sin.coefficients(), &[0.0, 1.0, 0.0, -1.0 / 6.0]);
    /// let sq = sin.mul(&sin);
    /// assert_eq!([sq.value(), sq.derivative(1), sq.derivative(2)], [0.0, 0.0, 2.0]);
    /// ```
    pub fn from_derivatives(d: &[f64]) -> Self {
        let len = d.len().min(JET_CAPACITY);
        let mut c = [0.0; JET_CAPACITY];
        for k in 0..len {
            c[k] = d[k] * INV_FACT[k];
        }
        Self { c, len }
    }

    /// Number of known coefficients.
    pub fn len(&self) -> usize {
        self.len
    }

    /// No coefficient known.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// `f^(k)` (zero beyond the known order).
    pub fn derivative(&self, k: usize) -> f64 {
        if k < self.len {
            self.c[k] / INV_FACT[k]
        } else {
            0.0
        }
    }

    /// The value `f`.
    pub fn value(&self) -> f64 {
        if self.len > 0 { self.c[0] } else { 0.0 }
    }

    /// `self + other` (truncated to the shorter).
    pub fn add(&self, other: &Jet) -> Jet {
        let len = self.len.min(other.len);
        let mut c = [0.0; JET_CAPACITY];
        for k in 0..len {
            c[k] = self.c[k] + other.c[k];
        }
        Jet { c, len }
    }

    /// `a * self`.
    pub fn scale(&self, a: f64) -> Jet {
        let mut out = *self;
        for k in 0..self.len {
            out.c[k] *= a;
        }
        out
    }

    /// `self * other` (Cauchy product, truncated to the shorter).
    pub fn mul(&self, other: &Jet) -> Jet {
        let len = self.len.min(other.len);
        let mut c = [0.0; JET_CAPACITY];
        for k in 0..len {
            let mut acc = 0.0;
            for j in 0..=k {
                acc += self.c[j] * other.c[k - j];
            }
            c[k] = acc;
        }
        Jet { c, len }
    }

    /// Time derivative: one coefficient fewer.
    pub fn d(&self) -> Jet {
        let len = self.len.saturating_sub(1);
        let mut c = [0.0; JET_CAPACITY];
        for k in 0..len {
            c[k] = (k + 1) as f64 * self.c[k + 1];
        }
        Jet { c, len }
    }

    /// `sig(f)^r = sign(f) |f|^r` for `r > 0`. At `f_0 = 0` the coefficients of order `>= r`
    /// (singular there) are returned as zero; callers that need them keep `r` above the jet's
    /// order, as the manifold's non-singularity condition does.
    pub fn sig_pow(&self, r: f64) -> Jet {
        let mut c = [0.0; JET_CAPACITY];
        let mut work = [0.0; JET_CAPACITY];
        sig_pow_into(&self.c[..self.len], r, &mut c[..self.len], &mut work);
        Jet { c, len: self.len }
    }

    /// Raw coefficients.
    pub fn coefficients(&self) -> &[f64] {
        &self.c[..self.len]
    }

    /// From raw normalised coefficients `c_k = f^(k)/k!`.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::smc::jet::Jet;
    ///
    /// // 1 + 2t + 3t^2: f'' = 2! 3 = 6, and its time derivative is 2 + 6t
    /// let f = Jet::from_coefficients(&[1.0, 2.0, 3.0]);
    /// assert_eq!((f.len(), f.derivative(2)), (3, 6.0));
    /// assert_eq!(f.d().coefficients(), &[2.0, 6.0]);
    /// ```
    pub fn from_coefficients(c: &[f64]) -> Self {
        let len = c.len().min(JET_CAPACITY);
        let mut out = [0.0; JET_CAPACITY];
        out[..len].copy_from_slice(&c[..len]);
        Self { c: out, len }
    }
}

/// `sig(f)^r` coefficients `g[..out.len()]` from `f[..]` (`out.len() <= f.len()`);
/// `work` is scratch of at least `f.len()` entries.
///
/// Recurrence for `g = f^r` (valid for either sign of `f_0 != 0`, with `g_0 = sig(f_0)^r`):
/// `g_k = 1/(k f_0) sum_{j=1..k} ((r+1) j - k) f_j g_{k-j}`.
/// At `f_0 = 0` every coefficient is zero; this is exact for the orders `k < r`, which is
/// what the surfaces' validation (`p_j/q_j > n - 1 - j`) guarantees.
#[inline]
pub fn sig_pow_into(f: &[f64], r: f64, out: &mut [f64], work: &mut [f64]) {
    let len = out.len().min(f.len());
    out[len..].iter_mut().for_each(|x| *x = 0.0);
    if len == 0 || f[0] == 0.0 {
        out.iter_mut().for_each(|x| *x = 0.0);
        return;
    }
    let f0 = f[0];
    let m = pow_pos(libm::fabs(f0), r);
    if m == 0.0 {
        // |f0|^r underflowed: the whole expansion is below the double range
        out.iter_mut().for_each(|x| *x = 0.0);
        return;
    }
    out[0] = if f0 > 0.0 { m } else { -m };
    let inv_f0 = 1.0 / f0;
    // w_j = (r + 1) j f_j, so that ((r+1) j - k) f_j = w_j - k f_j
    let w = &mut work[..len];
    for j in 1..len {
        w[j] = (r + 1.0) * j as f64 * f[j];
    }
    for k in 1..len {
        let (mut a, mut b) = (0.0, 0.0);
        for ((wj, fj), g) in w[1..=k].iter().zip(&f[1..=k]).zip(out[..k].iter().rev()) {
            a += wj * g;
            b += fj * g;
        }
        out[k] = (a - k as f64 * b) * inv_f0 * INV_K[k];
    }
}

/// `1/k`.
const INV_K: [f64; JET_CAPACITY] = {
    let mut t = [0.0; JET_CAPACITY];
    let mut k = 1;
    while k < JET_CAPACITY {
        t[k] = 1.0 / k as f64;
        k += 1;
    }
    t
};

/// `a^r` for `a > 0` as `exp(r ln a)`: relative error about `|r ln a|/2` ulp (some 70 ulp for
/// `a = 1e-6`, `r = 9.9`, far below the signals' own precision), several times faster than a
/// correctly rounded `pow` on targets without a hardware libm; `a^1` is exact.
#[inline]
pub fn pow_pos(a: f64, r: f64) -> f64 {
    if r == 1.0 {
        a
    } else {
        libm::exp(r * libm::log(a))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn product_and_derivative_of_polynomials() {
        // f = 1 + 2t + 3t^2, g = t - t^3 at t = 0: (fg)' (0) = f'g + fg' = 1
        let f = Jet::from_derivatives(&[1.0, 2.0, 6.0, 0.0, 0.0]);
        let g = Jet::from_derivatives(&[0.0, 1.0, 0.0, -6.0, 0.0]);
        let h = f.mul(&g); // = t + 2t^2 + 2t^3 - 2t^4 - 3t^5
        let want = [0.0, 1.0, 4.0, 12.0, -48.0];
        for (k, &w) in want.iter().enumerate() {
            assert!((h.derivative(k) - w).abs() < 1e-12, "k={k}");
        }
        let dh = h.d();
        assert_eq!(dh.len(), 4);
        assert!((dh.derivative(0) - 1.0).abs() < 1e-12 && (dh.derivative(3) + 48.0).abs() < 1e-12);
        // a constant's derivative knows no coefficient
        assert!(!h.is_empty() && !dh.is_empty());
        let c = Jet::from_derivatives(&[3.0]).d();
        assert!(c.is_empty());
        // beyond the known order the derivative is zero, also at the capacity
        assert_eq!(dh.derivative(4), 0.0);
        // sig(f)^r of no coefficient, or into no room, is nothing (and no panic)
        let mut out = [7.0; 3];
        sig_pow_into(&[], 1.5, &mut out, &mut [0.0; 3]);
        assert_eq!(out, [0.0; 3]);
        sig_pow_into(&[2.0, 1.0], 1.5, &mut [], &mut [0.0; 3]);
        let full = Jet::from_derivatives(&[1.0; JET_CAPACITY]);
        assert_eq!(full.derivative(JET_CAPACITY - 1), 1.0);
        assert_eq!(full.derivative(JET_CAPACITY), 0.0);
        assert_eq!(c.len(), 0);
    }

    #[test]
    fn nested_compositions_match_closed_forms() {
        // g = sig(sig(1 + t)^r1)^r2 = (1 + t)^(r1 r2): d^k/dt^k at 0 = falling factorial of r1 r2
        let f = Jet::from_derivatives(&[1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let (r1, r2) = (115.0 / 13.0, 25.0 / 13.0);
        let g = f.sig_pow(r1).sig_pow(r2);
        let r = r1 * r2;
        let mut ff = 1.0;
        for k in 0..11 {
            assert!(
                (g.derivative(k) - ff).abs() < 1e-9 * ff.abs().max(1.0),
                "k={k}: {} vs {ff}",
                g.derivative(k)
            );
            ff *= r - k as f64;
        }
        // h = e^{2t} + sig(e^{t})^3 = e^{2t} + e^{3t}, then d/dt: 2^(k+1) + 3^(k+1)
        let e1 = Jet::from_derivatives(&[1.0; 11]);
        let e2 = Jet::from_derivatives(&core::array::from_fn::<f64, 11, _>(|k| {
            libm::pow(2.0, k as f64)
        }));
        let h = e2.add(&e1.sig_pow(3.0)).d();
        for k in 0..10 {
            let want = libm::pow(2.0, k as f64 + 1.0) + libm::pow(3.0, k as f64 + 1.0);
            assert!((h.derivative(k) - want).abs() < 1e-10 * want, "k={k}");
        }
        // product rule through sig: (e^t sig(e^t)^2)^(k) = 3^k
        let p = e1.mul(&e1.sig_pow(2.0));
        for k in 0..11 {
            assert!(
                (p.derivative(k) - libm::pow(3.0, k as f64)).abs()
                    < 1e-10 * libm::pow(3.0, k as f64),
                "k={k}"
            );
        }
    }

    #[test]
    fn sig_pow_at_zero_vanishes_to_the_orders_below_r() {
        // |t|^r with r = 25/13 > 1: value and first derivative are zero at t = 0
        let f = Jet::from_derivatives(&[0.0, 1.0, 0.0]);
        let g = f.sig_pow(25.0 / 13.0);
        assert_eq!((g.derivative(0), g.derivative(1)), (0.0, 0.0));
        // continuity: just off zero the first derivative is r |t|^(r-1), tiny
        let f = Jet::from_derivatives(&[1e-12, 1.0, 0.0]);
        let g = f.sig_pow(25.0 / 13.0);
        assert!(g.derivative(1).abs() < 1e-9);
    }

    #[test]
    fn sig_pow_of_exponential_is_exponential() {
        // f = -e^{t} at t = 0: sig(f)^r = -e^{r t}: derivatives -r^k
        let f = Jet::from_derivatives(&[-1.0; 11]);
        let r = 129.0 / 13.0;
        let g = f.sig_pow(r);
        for k in 0..11 {
            let want = -libm::pow(r, k as f64);
            assert!(
                (g.derivative(k) - want).abs() < 1e-11 * want.abs(),
                "k={k}: {} vs {want}",
                g.derivative(k)
            );
        }
    }
}
