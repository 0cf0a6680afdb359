//! Swept-sine excitation for identifying a stage on the target (the paper's Fig. 1B
//! experiment: a chirp at the amplifier input, open loop), allocation-free.
//!
//! `u(t) = offset + A sin(φ(t))` from `f0` to `f1` over `D` seconds:
//!
//! ```text
//! linear  φ(t) = 2π (f0 t + (f1 - f0) t² / (2 D))            f(t) = f0 + (f1 - f0) t / D
//! log     φ(t) = 2π f0 D / ln(f1/f0) (exp(ln(f1/f0) t / D) - 1)   f(t) = f0 (f1/f0)^(t/D)
//! ```
//!
//! The host's experiments (`nanoservo experiment chirp`) take their phase from [`phase`] too.

use crate::error::{ParamError, finite, positive};
use core::f64::consts::PI;

/// Sweep law.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Sweep {
    /// Equal time per hertz.
    Linear,
    /// Equal time per decade.
    Log,
}

impl Sweep {
    /// Both.
    pub const ALL: [Sweep; 2] = [Sweep::Linear, Sweep::Log];

    /// Name as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Sweep::Linear => "linear",
            Sweep::Log => "log",
        }
    }
}

/// Phase (rad) at `t_s` of a sweep from `f0_hz` to `f1_hz` over `duration_s`.
#[inline]
pub fn phase(sweep: Sweep, f0_hz: f64, f1_hz: f64, duration_s: f64, t_s: f64) -> f64 {
    let (f0, f1, d) = (f0_hz, f1_hz, duration_s);
    match sweep {
        Sweep::Linear => 2.0 * PI * (f0 * t_s + 0.5 * (f1 - f0) * t_s * t_s / d),
        Sweep::Log => {
            let r = libm::log(f1 / f0);
            2.0 * PI * f0 * d / r * (libm::exp(r * t_s / d) - 1.0)
        }
    }
}

/// Instantaneous frequency (Hz) at `t_s` of the same sweep.
pub fn frequency_hz(sweep: Sweep, f0_hz: f64, f1_hz: f64, duration_s: f64, t_s: f64) -> f64 {
    match sweep {
        Sweep::Linear => f0_hz + (f1_hz - f0_hz) * t_s / duration_s,
        Sweep::Log => f0_hz * libm::pow(f1_hz / f0_hz, t_s / duration_s),
    }
}

/// A validated chirp sampled every `sample_period_s`, generating one command per sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chirp {
    sweep: Sweep,
    f0_hz: f64,
    f1_hz: f64,
    duration_s: f64,
    amplitude: f64,
    offset: f64,
    sample_period_s: f64,
    samples: u64,
    k: u64,
}

impl Chirp {
    /// From `f0_hz` to `f1_hz` (`0 < f0 < f1 <` Nyquist) over `duration_s`, amplitude
    /// `amplitude` about `offset` (the caller's units, e.g. V at the amplifier input).
    ///
    /// # Errors
    /// A non-finite or non-positive value, `f0 >= f1`, `f1` at or above Nyquist, or a sweep
    /// longer than `2^53` samples.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::ParamError;
    /// use nanoservo_core::chirp::{Chirp, Sweep};
    ///
    /// // 10 Hz to 1 kHz in 1 s at 20 kHz, 0.5 V about 5 V
    /// let mut chirp = Chirp::new(Sweep::Log, 10.0, 1000.0, 1.0, 0.5, 5.0, 5e-5)?;
    /// assert_eq!(chirp.len(), 20_000);
    /// assert_eq!(chirp.next(), Some(5.0)); // sin(0)
    /// // a log sweep is at the geometric mean halfway
    /// assert!((chirp.frequency_at(10_000) - 100.0).abs() < 1e-9);
    /// assert_eq!(chirp.value(20_000), None);
    /// assert!(matches!(
    ///     Chirp::new(Sweep::Log, 10.0, 10_000.0, 1.0, 0.5, 5.0, 5e-5),
    ///     Err(ParamError::Constraint { name: "fmax_hz", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(
        sweep: Sweep,
        f0_hz: f64,
        f1_hz: f64,
        duration_s: f64,
        amplitude: f64,
        offset: f64,
        sample_period_s: f64,
    ) -> Result<Self, ParamError> {
        let f0 = positive("fmin_hz", f0_hz)?;
        let f1 = positive("fmax_hz", f1_hz)?;
        let d = positive("duration_s", duration_s)?;
        let a = positive("amplitude", amplitude)?;
        let c = finite("offset", offset)?;
        let t = positive("sample_period_s", sample_period_s)?;
        if f0 >= f1 {
            return Err(ParamError::Constraint {
                name: "fmin_hz",
                requirement: "fmin_hz < fmax_hz",
            });
        }
        if f1 >= 0.5 / t {
            return Err(ParamError::Constraint {
                name: "fmax_hz",
                requirement: "the sweep must end below Nyquist",
            });
        }
        // at most 2^53 samples: beyond, k as f64 is no longer exact
        const MAX_SAMPLES: f64 = 9.007_199_254_740_992e15;
        let samples = libm::round(d / t);
        if !(1.0..=MAX_SAMPLES).contains(&samples) {
            return Err(ParamError::OutOfRange {
                name: "duration_s",
                value: d,
                min: t,
                max: MAX_SAMPLES * t,
            });
        }
        Ok(Self {
            sweep,
            f0_hz: f0,
            f1_hz: f1,
            duration_s: d,
            amplitude: a,
            offset: c,
            sample_period_s: t,
            samples: samples as u64,
            k: 0,
        })
    }

    /// Samples in the sweep (`round(D / T)`).
    pub fn len(&self) -> u64 {
        self.samples
    }

    /// No sample (never: a chirp has at least one).
    pub fn is_empty(&self) -> bool {
        self.samples == 0
    }

    /// The command at sample `k` (`t = k T`), `None` after the sweep.
    #[inline]
    pub fn value(&self, k: u64) -> Option<f64> {
        (k < self.samples).then(|| {
            let t = k as f64 * self.sample_period_s;
            let ph = phase(self.sweep, self.f0_hz, self.f1_hz, self.duration_s, t);
            self.offset + self.amplitude * libm::sin(ph)
        })
    }

    /// Instantaneous frequency (Hz) at sample `k`.
    pub fn frequency_at(&self, k: u64) -> f64 {
        let t = k as f64 * self.sample_period_s;
        frequency_hz(self.sweep, self.f0_hz, self.f1_hz, self.duration_s, t)
    }

    /// Back to the start.
    pub fn restart(&mut self) {
        self.k = 0;
    }
}

/// One command per call, `None` once the sweep is over.
impl Iterator for Chirp {
    type Item = f64;
    fn next(&mut self) -> Option<f64> {
        let v = self.value(self.k)?;
        self.k += 1;
        Some(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn instantaneous_frequency_is_the_phase_rate() {
        // central difference of the phase against the closed-form frequency, both sweeps
        for sweep in Sweep::ALL {
            for &t in &[0.0, 0.3, 1.7, 3.999] {
                let h = 1e-6;
                let fd = (phase(sweep, 10.0, 1500.0, 4.0, t + h)
                    - phase(sweep, 10.0, 1500.0, 4.0, t - h))
                    / (2.0 * h)
                    / (2.0 * PI);
                let f = frequency_hz(sweep, 10.0, 1500.0, 4.0, t);
                assert!((fd - f).abs() < 1e-5 * f, "{sweep:?} t={t}: {fd} vs {f}");
            }
            assert!((frequency_hz(sweep, 10.0, 1500.0, 4.0, 4.0) - 1500.0).abs() < 1e-9);
        }
    }

    /// Sample by sample against the module's formulas written out: the linear sweep's
    /// frequency `f0 + (f1 - f0) kT/D` and command `c + A sin(2π (f0 t + (f1 - f0) t²/(2D)))`,
    /// the log sweep's `f0 (f1/f0)^(kT/D)`; the sweep ends after `D/T` samples and restarts.
    #[test]
    fn samples_follow_the_sweep_formulas() {
        let (f0, f1, d, a, c, t) = (10.0, 1500.0, 0.01, 0.3, 2.0, 1e-4);
        let mut lin = Chirp::new(Sweep::Linear, f0, f1, d, a, c, t).unwrap();
        let log = Chirp::new(Sweep::Log, f0, f1, d, a, c, t).unwrap();
        assert!(!lin.is_empty());
        assert_eq!(lin.len(), 100);
        for k in [0u64, 1, 37, 99] {
            let tk = k as f64 * t;
            let f = f0 + (f1 - f0) * tk / d;
            assert!((lin.frequency_at(k) - f).abs() < 1e-12 * f, "k = {k}");
            let u = c + a * (2.0 * PI * (f0 * tk + (f1 - f0) * tk * tk / (2.0 * d))).sin();
            assert!((lin.value(k).unwrap() - u).abs() < 1e-12, "k = {k}");
            let f = f0 * (f1 / f0).powf(tk / d);
            assert!((log.frequency_at(k) - f).abs() < 1e-12 * f, "k = {k}");
            // the log sweep's phase, 2π f0 D (exp(r t/D) - 1)/r with r = ln(f1/f0)
            let r = (f1 / f0).ln();
            let th = 2.0 * PI * f0 * d * ((r * tk / d).exp() - 1.0) / r;
            let u = c + a * th.sin();
            assert!((log.value(k).unwrap() - u).abs() < 1e-12, "log, k = {k}");
        }
        assert_eq!(lin.value(100), None);
        let first: std::vec::Vec<f64> = lin.by_ref().take(3).collect();
        let want: std::vec::Vec<f64> = (0..3).map(|k| lin.value(k).unwrap()).collect();
        assert_eq!(first, want);
        assert_eq!(lin.by_ref().count(), 97);
        lin.restart();
        assert_eq!(lin.next(), Some(first[0]));
        assert_eq!((Sweep::Linear.name(), Sweep::Log.name()), ("linear", "log"));
    }

    #[test]
    fn zero_crossings_count_the_cycles() {
        // a linear sweep 10 -> 1000 Hz over 2 s has (10 + 1000)/2 * 2 = 1010 cycles, so 2020
        // sign changes of sin (the count is exact up to the last, partial one)
        let c = Chirp::new(Sweep::Linear, 10.0, 1000.0, 2.0, 0.5, 5.0, 1e-5).unwrap();
        assert_eq!(c.len(), 200_000);
        let mut prev = 0.0;
        let mut crossings = 0;
        let mut n = 0;
        for (k, u) in c.enumerate() {
            assert!((u - 5.0).abs() <= 0.5 + 1e-12);
            let s = u - 5.0;
            if k > 0 && (s > 0.0) != (prev > 0.0) {
                crossings += 1;
            }
            prev = s;
            n += 1;
        }
        assert_eq!(n, 200_000);
        assert!((crossings as i64 - 2020).abs() <= 1, "{crossings}");
    }

    #[test]
    fn bad_sweeps_are_refused() {
        let ok = |f0, f1, d, a, t| Chirp::new(Sweep::Log, f0, f1, d, a, 0.0, t).is_ok();
        assert!(ok(10.0, 1500.0, 1.0, 0.2, 5e-5));
        assert!(!ok(1500.0, 10.0, 1.0, 0.2, 5e-5));
        assert!(!ok(10.0, 10_000.0, 1.0, 0.2, 5e-5)); // at Nyquist
        assert!(!ok(0.0, 1500.0, 1.0, 0.2, 5e-5));
        assert!(!ok(10.0, 1500.0, f64::NAN, 0.2, 5e-5));
        assert!(!ok(10.0, 1500.0, 1.0, -0.2, 5e-5));
        assert!(!ok(10.0, 1500.0, 1e300, 0.2, 5e-5)); // more samples than a u64 counts exactly
    }
}
