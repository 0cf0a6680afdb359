//! Non-causal FIR filters on stored signals: `y[k] = Σ_i c_i x[k + first + i]`.
//!
//! Learning runs on the error and feedforward of a stored period, so its filters may look
//! ahead: a tap at a positive index reads a later sample (a phase lead, `e^{+jω n}`), which
//! is how the learning filter covers the loop's delay and how the Q-filter is zero-phase
//! (symmetric taps about index 0).

use crate::error::{ParamError, finite};

/// `value` (a count) outside `min..=max`.
pub(crate) fn count_error(name: &'static str, value: usize, min: usize, max: usize) -> ParamError {
    ParamError::OutOfRange {
        name,
        value: value as f64,
        min: min as f64,
        max: max as f64,
    }
}

/// A fixed-capacity FIR with an index offset: `y[k] = Σ_{i<len} taps[i] · x[k + first + i]`.
/// Plain data (no references), so a byte format can hold it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fir<const CAP: usize> {
    taps: [f64; CAP],
    len: usize,
    first: i32,
}

impl<const CAP: usize> Fir<CAP> {
    /// `taps` applied from index offset `first` (`first > 0`: every tap looks ahead).
    ///
    /// # Errors
    /// No taps, more than `CAP`, a non-finite tap, or an offset beyond ±2^20 samples.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::ParamError;
    /// use nanoservo_core::learn::Fir;
    ///
    /// // a three-tap average centred on the sample: unit gain at DC, none at Nyquist
    /// let f = Fir::<8>::new(&[0.25, 0.5, 0.25], -1)?;
    /// assert_eq!((f.first(), f.last()), (-1, 1));
    /// assert_eq!(f.response(0.0), (1.0, 0.0));
    /// assert!(f.response(core::f64::consts::PI).0.abs() < 1e-16);
    /// // more taps than the capacity, a NaN tap: refused by name
    /// assert!(matches!(
    ///     Fir::<2>::new(&[0.25, 0.5, 0.25], -1),
    ///     Err(ParamError::OutOfRange { name: "fir_taps", .. })
    /// ));
    /// assert!(matches!(
    ///     Fir::<8>::new(&[f64::NAN], 0),
    ///     Err(ParamError::NonFinite { name: "fir_tap", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(taps: &[f64], first: i32) -> Result<Self, ParamError> {
        if taps.is_empty() || taps.len() > CAP {
            return Err(count_error("fir_taps", taps.len(), 1, CAP));
        }
        for &c in taps {
            finite("fir_tap", c)?;
        }
        if first.unsigned_abs() > 1 << 20 {
            return Err(ParamError::OutOfRange {
                name: "fir_first",
                value: first as f64,
                min: -((1 << 20) as f64),
                max: (1 << 20) as f64,
            });
        }
        let mut t = [0.0; CAP];
        t[..taps.len()].copy_from_slice(taps);
        Ok(Self {
            taps: t,
            len: taps.len(),
            first,
        })
    }

    /// A zero-phase (symmetric) filter from its centre tap and one side:
    /// `c_0 = half[0]`, `c_{±i} = half[i]`.
    ///
    /// # Errors
    /// As [`Fir::new`], with `2 half.len() - 1` taps.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::learn::Fir;
    ///
    /// let q = Fir::<8>::zero_phase(&[0.5, 0.25])?;
    /// assert_eq!((q.taps(), q.first()), (&[0.25, 0.5, 0.25][..], -1));
    /// // symmetric about offset 0: a real response, 0.5 + 0.5 cos w, at every frequency
    /// let (re, im) = q.response(1.0);
    /// assert_eq!(im, 0.0);
    /// assert!((re - (0.5 + 0.5 * 1.0f64.cos())).abs() < 1e-15);
    /// # Ok::<(), nanoservo_core::ParamError>(())
    /// ```
    pub fn zero_phase(half: &[f64]) -> Result<Self, ParamError> {
        let m = half.len();
        if m == 0 || 2 * m - 1 > CAP {
            return Err(count_error("fir_taps", 2 * m.max(1) - 1, 1, CAP));
        }
        let mut t = [0.0; CAP];
        for i in 0..m {
            t[m - 1 - i] = half[i];
            t[m - 1 + i] = half[i];
        }
        Self::new(&t[..2 * m - 1], 1 - m as i32)
    }

    /// The identity (`y[k] = x[k]`): no Q-filtering.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::learn::Fir;
    ///
    /// let q = Fir::<4>::identity();
    /// assert_eq!((q.taps(), q.first()), (&[1.0][..], 0));
    /// assert_eq!(q.response(0.7), (1.0, 0.0));
    /// ```
    pub fn identity() -> Self {
        Self::new(&[1.0], 0).expect("one finite tap")
    }

    /// P-type learning, `y[k] = gain · x[k + lead]`.
    ///
    /// # Errors
    /// A non-finite gain.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::learn::Fir;
    ///
    /// // gain 0.3 two samples ahead: a phase lead of 2 w at every frequency w
    /// let l = Fir::<4>::p_type(0.3, 2)?;
    /// let (re, im) = l.response(0.1);
    /// assert!((re.hypot(im) - 0.3).abs() < 1e-15);
    /// assert!((im.atan2(re) - 0.2).abs() < 1e-12);
    /// # Ok::<(), nanoservo_core::ParamError>(())
    /// ```
    pub fn p_type(gain: f64, lead: i32) -> Result<Self, ParamError> {
        Self::new(&[gain], lead)
    }

    /// PD-type learning, `y[k] = kp x[k + lead] + kd (x[k + lead] - x[k + lead - 1])`.
    ///
    /// # Errors
    /// A non-finite gain.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::learn::Fir;
    ///
    /// // kp x[k+1] + kd (x[k+1] - x[k]): the taps -kd at offset 0 and kp + kd at offset 1
    /// let l = Fir::<4>::pd_type(2.0, 0.5, 1)?;
    /// assert_eq!((l.taps(), l.first()), (&[-0.5, 2.5][..], 0));
    /// assert_eq!(l.response(0.0), (2.0, 0.0)); // the difference has no static gain
    /// # Ok::<(), nanoservo_core::ParamError>(())
    /// ```
    pub fn pd_type(kp: f64, kd: f64, lead: i32) -> Result<Self, ParamError> {
        Self::new(&[-kd, kp + kd], lead - 1)
    }

    /// The taps.
    pub fn taps(&self) -> &[f64] {
        &self.taps[..self.len]
    }

    /// Index offset of the first tap.
    pub fn first(&self) -> i32 {
        self.first
    }

    /// Index offset of the last tap.
    pub fn last(&self) -> i32 {
        self.first + self.len as i32 - 1
    }

    /// Frequency response at `omega` (rad/sample) as `(re, im)`:
    /// `Σ_i c_i e^{+j ω (first + i)}` (a look-ahead tap leads).
    pub fn response(&self, omega: f64) -> (f64, f64) {
        let (mut re, mut im) = (0.0, 0.0);
        for (i, &c) in self.taps().iter().enumerate() {
            let a = omega * f64::from(self.first + i as i32);
            re += c * libm::cos(a);
            im += c * libm::sin(a);
        }
        (re, im)
    }

    /// `Σ_i c_i x[(start + i) mod x.len()]`, with `start` already reduced modulo `x.len()`:
    /// the filter on a circular buffer, without a division per tap. Four partial sums (taps
    /// `i mod 4`) hide the adder's latency; their order is fixed, so the result is the same
    /// bit for bit on every IEEE target.
    #[inline]
    pub(crate) fn dot_circular(&self, x: &[f64], start: usize) -> f64 {
        let n = x.len();
        let mut acc = [0.0f64; 4];
        let mut j = start;
        let mut taps = self.taps();
        // in runs up to the end of the buffer: one bounds check per run, not per tap
        while !taps.is_empty() {
            let run = (n - j).min(taps.len());
            let (c, v) = (&taps[..run], &x[j..j + run]);
            let (c4, v4) = (c.chunks_exact(4), v.chunks_exact(4));
            for (i, (cr, vr)) in c4.remainder().iter().zip(v4.remainder()).enumerate() {
                acc[i] += cr * vr;
            }
            for (cq, vq) in c4.zip(v4) {
                for i in 0..4 {
                    acc[i] += cq[i] * vq[i];
                }
            }
            taps = &taps[run..];
            j = 0;
        }
        (acc[0] + acc[1]) + (acc[2] + acc[3])
    }
}

/// `a ∗ b` (linear convolution) into a filter of capacity `CAP`, offsets added.
///
/// # Errors
/// The product has more than `CAP` taps.
pub fn convolve<const A: usize, const B: usize, const CAP: usize>(
    a: &Fir<A>,
    b: &Fir<B>,
) -> Result<Fir<CAP>, ParamError> {
    let len = a.len + b.len - 1;
    if len > CAP {
        return Err(count_error("fir_taps", len, 1, CAP));
    }
    let mut t = [0.0; CAP];
    for (i, &x) in a.taps().iter().enumerate() {
        for (j, &y) in b.taps().iter().enumerate() {
            t[i + j] += x * y;
        }
    }
    Fir::new(&t[..len], a.first + b.first)
}

/// `a ∗ b` folded onto a period of `n` samples (circular convolution): `n` taps from offset 0.
///
/// # Errors
/// `n` is 0 or more than `CAP`.
pub fn convolve_circular<const A: usize, const B: usize, const CAP: usize>(
    a: &Fir<A>,
    b: &Fir<B>,
    n: usize,
) -> Result<Fir<CAP>, ParamError> {
    if n == 0 || n > CAP {
        return Err(count_error("period_samples", n, 1, CAP));
    }
    let mut t = [0.0; CAP];
    let ni = n as i64;
    for (i, &x) in a.taps().iter().enumerate() {
        let base = i64::from(a.first) + i as i64 + i64::from(b.first);
        let mut j = base.rem_euclid(ni) as usize;
        for &y in b.taps() {
            t[j] += x * y;
            j += 1;
            if j == n {
                j = 0;
            }
        }
    }
    Fir::new(&t[..n], 0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A period of no samples, or of more than the capacity, is refused with its count.
    #[test]
    fn circular_convolution_refuses_periods_it_cannot_hold() {
        let a = Fir::<4>::new(&[1.0, 2.0], 0).unwrap();
        let b = Fir::<4>::new(&[0.5], 1).unwrap();
        for n in [0usize, 9] {
            match convolve_circular::<4, 4, 8>(&a, &b, n) {
                Err(ParamError::OutOfRange { name, value, .. }) => {
                    assert_eq!((name, value), ("period_samples", n as f64));
                }
                other => panic!("n = {n}: {other:?}"),
            }
        }
        // n = 3: taps 1, 2 at offsets 1, 2 (b shifts by one): 0.5, 1.0 there
        let c = convolve_circular::<4, 4, 8>(&a, &b, 3).unwrap();
        assert_eq!(c.taps(), &[0.0, 0.5, 1.0]);
        // n = CAP = 8, the largest period it holds: taps at offsets 7 and 8 wrap to 7 and 0
        let a = Fir::<4>::new(&[1.0, 2.0], 6).unwrap();
        let c = convolve_circular::<4, 4, 8>(&a, &b, 8).unwrap();
        assert_eq!(c.taps(), &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5]);
    }

    /// `2 m - 1` taps from `m` halves: one more than the capacity, or none, is refused with
    /// the count it would have had.
    #[test]
    fn zero_phase_refusals_name_the_tap_count() {
        let count = |half: &[f64]| match Fir::<8>::zero_phase(half) {
            Err(ParamError::OutOfRange { name, value, .. }) => (name, value),
            other => panic!("{other:?}"),
        };
        assert_eq!(count(&[0.1; 5]), ("fir_taps", 9.0));
        assert_eq!(count(&[]), ("fir_taps", 1.0));
        assert!(Fir::<8>::zero_phase(&[0.1; 4]).is_ok());
        // exactly the capacity (7 taps in 7)
        assert_eq!(Fir::<7>::zero_phase(&[0.1; 4]).unwrap().taps().len(), 7);
        // a product of exactly the capacity is formed, one tap more is refused with its count
        let a = Fir::<4>::new(&[1.0, 2.0, 3.0, 4.0], 0).unwrap();
        let b = Fir::<5>::new(&[1.0, 0.0, 0.0, 0.0, -1.0], 0).unwrap();
        let c: Fir<8> = convolve(&a, &b).unwrap();
        assert_eq!(c.taps(), &[1.0, 2.0, 3.0, 4.0, -1.0, -2.0, -3.0, -4.0]);
        match convolve::<4, 5, 7>(&a, &b) {
            Err(ParamError::OutOfRange { name, value, .. }) => {
                assert_eq!((name, value), ("fir_taps", 8.0))
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn offsets_and_responses() {
        let p = Fir::<4>::p_type(0.5, 2).unwrap();
        let (re, im) = p.response(0.3);
        assert!((re - 0.5 * libm::cos(0.6)).abs() < 1e-15);
        assert!(
            (im - 0.5 * libm::sin(0.6)).abs() < 1e-15,
            "a lead has positive phase"
        );
        let q = Fir::<8>::zero_phase(&[0.5, 0.25]).unwrap();
        assert_eq!(q.taps(), &[0.25, 0.5, 0.25]);
        assert_eq!((q.first(), q.last()), (-1, 1));
        let (_, im) = q.response(1.1);
        assert!(im.abs() < 1e-15, "symmetric taps are zero-phase");
        let pd = Fir::<4>::pd_type(1.0, 2.0, 1).unwrap();
        assert_eq!((pd.taps(), pd.first()), (&[-2.0, 3.0][..], 0));
    }

    #[test]
    fn rejects_what_it_cannot_hold() {
        assert!(Fir::<2>::new(&[1.0, 2.0, 3.0], 0).is_err());
        assert!(Fir::<2>::new(&[], 0).is_err());
        assert!(Fir::<2>::new(&[f64::NAN], 0).is_err());
        assert!(Fir::<4>::zero_phase(&[1.0, 1.0, 1.0]).is_err());
    }

    #[test]
    fn circular_dot_wraps_any_number_of_times() {
        let x = [1.0, 2.0, 3.0];
        let f = Fir::<8>::new(&[1.0, 10.0, 100.0, 1000.0, 10000.0], 0).unwrap();
        // start at 2: x[2], x[0], x[1], x[2], x[0]
        assert_eq!(f.dot_circular(&x, 2), 3.0 + 10.0 + 200.0 + 3000.0 + 10000.0);
    }

    #[test]
    fn convolutions_match_the_product_of_responses() {
        let a = Fir::<4>::new(&[1.0, -0.5, 0.25], -1).unwrap();
        let b = Fir::<4>::new(&[0.3, 0.7], 2).unwrap();
        let c: Fir<8> = convolve(&a, &b).unwrap();
        for w in [0.0, 0.4, 2.0] {
            let (ar, ai) = a.response(w);
            let (br, bi) = b.response(w);
            let (cr, ci) = c.response(w);
            assert!((cr - (ar * br - ai * bi)).abs() < 1e-14);
            assert!((ci - (ar * bi + ai * br)).abs() < 1e-14);
        }
        // on a period of 5, the circular product agrees at the period's bins
        let n = 5;
        let cc: Fir<8> = convolve_circular(&a, &b, n).unwrap();
        for k in 0..n {
            let w = 2.0 * core::f64::consts::PI * k as f64 / n as f64;
            let (cr, ci) = c.response(w);
            let (dr, di) = cc.response(w);
            assert!(
                (cr - dr).abs() < 1e-13 && (ci - di).abs() < 1e-13,
                "bin {k}"
            );
        }
    }
}
