//! Tracking-error metrics, eq. (57) and (58), accumulated sample by sample.
//!
//! `e_rms(%) = sqrt(mean e^2) / (max y_d - min y_d) * 100`, eq. (57);
//! `e_max(%) = max |e| / (max y_d - min y_d) * 100`, eq. (58), with `e = y - y_d`, eq. (16).
//! The caller decides the window (the simulator uses whole periods after a warm-up).

/// Running sums for eq. (57)-(58).
#[derive(Clone, Copy, Debug)]
pub struct ErrorAccumulator {
    n: u64,
    sum_sq: f64,
    max_abs: f64,
    ref_min: f64,
    ref_max: f64,
}

/// Result of eq. (57)-(58).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorMetrics {
    /// eq. (57), percent of the reference range.
    pub rms_pct: f64,
    /// eq. (58), percent of the reference range.
    pub max_pct: f64,
    /// RMS error (m).
    pub rms: f64,
    /// Largest absolute error (m).
    pub max_abs: f64,
    /// `max y_d - min y_d` over the window (m).
    pub range: f64,
    /// Samples in the window.
    pub samples: u64,
}

impl Default for ErrorAccumulator {
    fn default() -> Self {
        Self::new()
    }
}

impl ErrorAccumulator {
    /// Empty window.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::metrics::ErrorAccumulator;
    ///
    /// let mut acc = ErrorAccumulator::new();
    /// assert_eq!(acc.finish(), None); // an empty window has no metrics
    /// // a reference spanning 2, errors of +-0.1: eq. (57) and (58) give 5 % each
    /// for (k, y_d) in [-1.0, 1.0, -1.0, 1.0].into_iter().enumerate() {
    ///     let e = if k % 2 == 0 { 0.1 } else { -0.1 };
    ///     acc.push(y_d, y_d + e);
    /// }
    /// let m = acc.finish().unwrap();
    /// assert_eq!((m.range, m.samples), (2.0, 4));
    /// assert!((m.rms_pct - 5.0).abs() < 1e-12 && (m.max_pct - 5.0).abs() < 1e-12);
    /// ```
    pub const fn new() -> Self {
        Self {
            n: 0,
            sum_sq: 0.0,
            max_abs: 0.0,
            ref_min: f64::INFINITY,
            ref_max: f64::NEG_INFINITY,
        }
    }

    /// Add one sample of reference `y_d` and position `y`.
    #[inline]
    pub fn push(&mut self, y_d: f64, y: f64) {
        let e = y - y_d; // eq. (16)
        self.n += 1;
        self.sum_sq += e * e;
        self.max_abs = self.max_abs.max(libm::fabs(e));
        self.ref_min = self.ref_min.min(y_d);
        self.ref_max = self.ref_max.max(y_d);
    }

    /// Metrics, or `None` if the window is empty, the reference range is zero, or a sample
    /// was not finite.
    pub fn finish(&self) -> Option<ErrorMetrics> {
        let range = self.ref_max - self.ref_min;
        if self.n == 0
            || range.is_nan()
            || range <= 0.0
            || !self.sum_sq.is_finite()
            || !self.max_abs.is_finite()
        {
            return None;
        }
        let rms = libm::sqrt(self.sum_sq / self.n as f64);
        Some(ErrorMetrics {
            rms_pct: 100.0 * rms / range,
            max_pct: 100.0 * self.max_abs / range,
            rms,
            max_abs: self.max_abs,
            range,
            samples: self.n,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_wave_error_on_unit_range() {
        // Error alternating ±0.1 on a reference spanning 2: RMS = MAX = 5 %.
        let mut acc = ErrorAccumulator::new();
        for k in 0..1000 {
            let yd = if k % 2 == 0 { -1.0 } else { 1.0 };
            let e = if k % 3 == 0 { 0.1 } else { -0.1 };
            acc.push(yd, yd + e);
        }
        let m = acc.finish().unwrap();
        assert!((m.rms_pct - 5.0).abs() < 1e-12);
        assert!((m.max_pct - 5.0).abs() < 1e-12);
        assert_eq!(m.samples, 1000);
    }

    #[test]
    fn nan_or_empty_gives_none() {
        assert!(ErrorAccumulator::new().finish().is_none());
        let mut acc = ErrorAccumulator::new();
        acc.push(0.0, 1.0);
        acc.push(1.0, f64::NAN);
        assert!(acc.finish().is_none());
    }

    /// A constant reference has no range to scale by; an error whose square overflows has no
    /// RMS: both are no metrics rather than infinite percentages.
    #[test]
    fn a_constant_reference_or_an_overflowing_error_gives_none() {
        let mut acc = ErrorAccumulator::new();
        acc.push(2.0, 2.5);
        acc.push(2.0, 1.5);
        assert!(acc.finish().is_none());
        let mut acc = ErrorAccumulator::new();
        acc.push(0.0, 1e200);
        acc.push(1.0, 1.0);
        assert!(acc.finish().is_none());
    }
}
