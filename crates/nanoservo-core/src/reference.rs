//! Reference trajectories with analytic derivatives.
//!
//! All start at `offset` at `t = 0` moving upwards, so a loop resting at `offset` starts
//! without a step. `amplitude` is the peak deviation from `offset` (half the peak-to-peak
//! range). `eval` fills `out[k]` with the k-th time derivative for `k < out.len()`.

use crate::error::{ParamError, finite, positive};
use core::f64::consts::{FRAC_PI_2, PI};

/// A reference trajectory.
pub trait Reference {
    /// Fill `out[k] = d^k y_d / dt^k` at `cycles` periods after `t = 0`.
    fn eval_cycles(&self, cycles: Cycles, out: &mut [f64]);
    /// Fundamental frequency (Hz).
    fn freq_hz(&self) -> f64;
    /// Fill `out[k] = d^k y_d / dt^k (t)` (the phase in floating point: a loop takes its
    /// references from a [`ReferenceClock`], exact at every sample).
    fn eval(&self, t: f64, out: &mut [f64]) {
        self.eval_cycles(Cycles::Float(self.freq_hz() * t), out);
    }
    /// Fundamental period (s).
    fn period(&self) -> f64 {
        1.0 / self.freq_hz()
    }
}

/// How many periods of a reference have passed since `t = 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cycles {
    /// `whole + num / den` periods, `num < den`, exactly: a sample index times a rational
    /// frequency-to-rate ratio (see [`ReferenceClock`]). Only the fraction matters.
    Exact {
        /// Numerator of the fraction of a period.
        num: u32,
        /// Its denominator (`0 < den <=` [`MAX_PHASE_DENOMINATOR`]).
        den: u32,
    },
    /// `f t` in floating point.
    Float(f64),
}

impl Cycles {
    /// The fraction of a period after a quarter period more (`frac(c + 1/4)`, the triangles'
    /// phase: zero at the trough, `t = 0` mid-rise), and whether it is in the rising half
    /// (`[0, 1/2)`). Exact for [`Cycles::Exact`]: a turn-around that falls on a sample is at
    /// `1/2` or `0` to the bit, and the half is decided on integers.
    fn shifted_quarter(self) -> (f64, bool) {
        match self {
            Cycles::Exact { num, den } => {
                // frac(num/den + 1/4) = ((4 num + den) mod 4 den) / (4 den); with num < den
                // the sum is below twice 4 den, so one subtraction reduces it
                let d4 = 4 * den;
                let mut r = 4 * num + den;
                if r >= d4 {
                    r -= d4;
                }
                (f64::from(r) / f64::from(d4), 2 * r < d4)
            }
            Cycles::Float(x) => {
                let ph = phase_of(x + 0.25);
                (ph, ph < 0.5)
            }
        }
    }

    /// The fraction of a period, `frac(c)`.
    fn fraction(self) -> f64 {
        match self {
            Cycles::Exact { num, den } => f64::from(num) / f64::from(den),
            Cycles::Float(x) => phase_of(x),
        }
    }
}

/// `frac(x)`.
fn phase_of(x: f64) -> f64 {
    x - libm::floor(x)
}

pub use crate::limits::REFERENCE_DERIVATIVES;

/// Shape parameters shared by the periodic references.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Wave {
    offset: f64,
    amplitude: f64,
    freq_hz: f64,
}

impl Wave {
    fn new(offset: f64, amplitude: f64, freq_hz: f64) -> Result<Self, ParamError> {
        Ok(Self {
            offset: finite("offset", offset)?,
            amplitude: positive("amplitude", amplitude)?,
            freq_hz: positive("freq_hz", freq_hz)?,
        })
    }
}

/// `offset` (m), `amplitude` (m, peak) and `freq_hz` (Hz) of a periodic reference, as given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WaveShape {
    /// Offset (m).
    pub offset: f64,
    /// Peak amplitude (m).
    pub amplitude: f64,
    /// Fundamental frequency (Hz).
    pub freq_hz: f64,
}

impl From<Wave> for WaveShape {
    fn from(w: Wave) -> Self {
        Self {
            offset: w.offset,
            amplitude: w.amplitude,
            freq_hz: w.freq_hz,
        }
    }
}

/// The paper's triangle (section 5.3). Derivatives: the slope `±4 A f`, then zeros; at the
/// turn-arounds the derivative does not exist and the one-sided value of the segment being
/// entered is returned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle(Wave);

impl Triangle {
    /// `offset` (m), `amplitude` (m, peak), `freq_hz` (Hz).
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::ParamError;
    /// use nanoservo_core::reference::{Reference, Triangle};
    ///
    /// // the paper's 50 Hz triangle of +-2 µm about 14 µm: at t = 0 at the offset, rising at 4 A f
    /// let tri = Triangle::new(1.4e-5, 2e-6, 50.0)?;
    /// let mut out = [0.0; 3];
    /// tri.eval(0.0, &mut out);
    /// assert_eq!(out, [1.4e-5, 4.0 * 2e-6 * 50.0, 0.0]);
    /// assert_eq!(tri.period(), 0.02);
    /// assert!(matches!(
    ///     Triangle::new(1.4e-5, 0.0, 50.0),
    ///     Err(ParamError::NonPositive { name: "amplitude", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(offset: f64, amplitude: f64, freq_hz: f64) -> Result<Self, ParamError> {
        Ok(Self(Wave::new(offset, amplitude, freq_hz)?))
    }
    /// Offset, amplitude and frequency.
    pub fn shape(&self) -> WaveShape {
        self.0.into()
    }
}

impl Reference for Triangle {
    fn eval_cycles(&self, cycles: Cycles, out: &mut [f64]) {
        let w = self.0;
        let (ph, rising) = cycles.shifted_quarter();
        let (y, v) = if rising {
            (-1.0 + 4.0 * ph, 4.0)
        } else {
            (3.0 - 4.0 * ph, -4.0)
        };
        for (k, o) in out.iter_mut().enumerate() {
            *o = match k {
                0 => w.offset + w.amplitude * y,
                1 => w.amplitude * v * w.freq_hz,
                _ => 0.0,
            };
        }
    }
    fn freq_hz(&self) -> f64 {
        self.0.freq_hz
    }
}

/// `offset + A sin(2 pi f t)`, smooth to every order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sine(Wave);

impl Sine {
    /// `offset` (m), `amplitude` (m, peak), `freq_hz` (Hz).
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::ParamError;
    /// use nanoservo_core::reference::{Reference, Sine};
    ///
    /// let sine = Sine::new(1.4e-5, 2e-6, 50.0)?;
    /// let mut out = [0.0; 2];
    /// sine.eval(0.0, &mut out);
    /// // at t = 0: the offset, rising at A 2 pi f
    /// assert_eq!(out, [1.4e-5, 2e-6 * (2.0 * core::f64::consts::PI * 50.0)]);
    /// assert!(matches!(
    ///     Sine::new(1.4e-5, 2e-6, f64::NAN),
    ///     Err(ParamError::NonFinite { name: "freq_hz", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(offset: f64, amplitude: f64, freq_hz: f64) -> Result<Self, ParamError> {
        Ok(Self(Wave::new(offset, amplitude, freq_hz)?))
    }
    /// Offset, amplitude and frequency.
    pub fn shape(&self) -> WaveShape {
        self.0.into()
    }
}

impl Reference for Sine {
    fn eval_cycles(&self, cycles: Cycles, out: &mut [f64]) {
        let w = self.0;
        let om = 2.0 * PI * w.freq_hz;
        // the phase reduced first, so that long runs keep full precision
        let th = 2.0 * PI * cycles.fraction();
        let mut scale = w.amplitude;
        for (k, o) in out.iter_mut().enumerate() {
            let s = libm::sin(th + k as f64 * FRAC_PI_2);
            *o = if k == 0 {
                w.offset + scale * s
            } else {
                scale * s
            };
            scale *= om;
        }
    }
    fn freq_hz(&self) -> f64 {
        self.0.freq_hz
    }
}

/// A triangle whose turn-arounds are replaced by quarter-cosine velocity blends.
///
/// Each turn-around spans a fraction `rounding` of the half period (`0 < rounding <= 1`), split
/// evenly about the corner. Inside it the velocity is `v0 sin(theta)`, so position, velocity and
/// acceleration are continuous (C^2) and the jerk jumps at the blend edges. The straight slope
/// `v0` is raised so that the peaks stay at `offset ± amplitude` exactly. All derivatives are
/// analytic on each piece.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoundedTriangle {
    wave: Wave,
    rounding: f64,
    /// half-width of a blend window in phase units (<= 1/4)
    delta: f64,
    /// straight slope in amplitude units per unit phase
    v0: f64,
}

impl RoundedTriangle {
    /// `offset` (m), `amplitude` (m, peak), `freq_hz` (Hz), `rounding` in `(0, 1]`.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::ParamError;
    /// use nanoservo_core::reference::{Reference, RoundedTriangle};
    ///
    /// // at 0.5 Hz the peak is at t = 0.5 s: exactly offset + amplitude, at rest
    /// let r = RoundedTriangle::new(1.4e-5, 2e-6, 0.5, 0.2)?;
    /// let mut out = [0.0; 2];
    /// r.eval(0.5, &mut out);
    /// assert_eq!(out[0], 1.4e-5 + 2e-6);
    /// assert!(out[1].abs() < 1e-18, "{}", out[1]);
    /// // mid-rise, the straight slope is steeper than the sharp triangle's 4 A f
    /// r.eval(0.0, &mut out);
    /// assert!(out[1] > 4.0 * 2e-6 * 0.5);
    /// assert!(matches!(
    ///     RoundedTriangle::new(1.4e-5, 2e-6, 0.5, 0.0),
    ///     Err(ParamError::OutOfRange { name: "rounding", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(
        offset: f64,
        amplitude: f64,
        freq_hz: f64,
        rounding: f64,
    ) -> Result<Self, ParamError> {
        let wave = Wave::new(offset, amplitude, freq_hz)?;
        finite("rounding", rounding)?;
        if !(rounding > 0.0 && rounding <= 1.0) {
            return Err(ParamError::OutOfRange {
                name: "rounding",
                value: rounding,
                min: 0.0,
                max: 1.0,
            });
        }
        let delta = 0.25 * rounding;
        // rise over half a period: v0 (1/2 - 2 delta + 4 delta / pi) = 2 (unit amplitude)
        let v0 = 2.0 / (0.5 - 2.0 * delta * (1.0 - 2.0 / PI));
        Ok(Self {
            wave,
            rounding,
            delta,
            v0,
        })
    }
    /// Offset, amplitude and frequency.
    pub fn shape(&self) -> WaveShape {
        self.wave.into()
    }
    /// The rounded fraction of each half period.
    pub fn rounding(&self) -> f64 {
        self.rounding
    }
}

impl Reference for RoundedTriangle {
    fn eval_cycles(&self, cycles: Cycles, out: &mut [f64]) {
        let w = self.wave;
        let (ph, _) = cycles.shifted_quarter();
        // Rising half on [0, 1/2]; the falling half mirrors it: y(ph) = g(1 - ph) (the peak
        // itself, where both halves meet at rest, belongs to either).
        let (x, mirror) = if ph <= 0.5 {
            (ph, false)
        } else {
            (1.0 - ph, true)
        };
        let (d, v0) = (self.delta, self.v0);
        let kappa = FRAC_PI_2 / d; // d theta / d phase
        let r = v0 / kappa;
        let mut tscale = 1.0; // f^k
        let mut pk = 1.0; // kappa^(k-1) with sign bookkeeping below
        for (k, o) in out.iter_mut().enumerate() {
            let g = if x < d {
                // trough blend: g = -1 + r (1 - cos theta), theta = kappa x
                let th = kappa * x;
                if k == 0 {
                    -1.0 + r * (1.0 - libm::cos(th))
                } else {
                    -r * pk * kappa * libm::cos(th + k as f64 * FRAC_PI_2)
                }
            } else if x > 0.5 - d {
                // peak blend: g = 1 - r (1 - cos theta'), theta' = kappa (1/2 - x)
                let th = kappa * (0.5 - x);
                if k == 0 {
                    1.0 - r * (1.0 - libm::cos(th))
                } else {
                    let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
                    r * sign * pk * kappa * libm::cos(th + k as f64 * FRAC_PI_2)
                }
            } else {
                match k {
                    0 => -1.0 + r + v0 * (x - d),
                    1 => v0,
                    _ => 0.0,
                }
            };
            let g = if mirror && k % 2 == 1 { -g } else { g };
            *o = if k == 0 {
                w.offset + w.amplitude * g
            } else {
                w.amplitude * g * tscale
            };
            tscale *= w.freq_hz;
            if k >= 1 {
                pk *= kappa;
            }
        }
    }
    fn freq_hz(&self) -> f64 {
        self.wave.freq_hz
    }
}

/// One of the core's references, by value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AnyReference {
    /// triangle
    Triangle(Triangle),
    /// sine
    Sine(Sine),
    /// rounded triangle
    Rounded(RoundedTriangle),
}

impl AnyReference {
    /// Offset, amplitude and frequency.
    pub fn shape(&self) -> WaveShape {
        match self {
            AnyReference::Triangle(r) => r.shape(),
            AnyReference::Sine(r) => r.shape(),
            AnyReference::Rounded(r) => r.shape(),
        }
    }
}

impl Reference for AnyReference {
    fn eval_cycles(&self, cycles: Cycles, out: &mut [f64]) {
        match self {
            AnyReference::Triangle(r) => r.eval_cycles(cycles, out),
            AnyReference::Sine(r) => r.eval_cycles(cycles, out),
            AnyReference::Rounded(r) => r.eval_cycles(cycles, out),
        }
    }
    fn freq_hz(&self) -> f64 {
        match self {
            AnyReference::Triangle(r) => r.freq_hz(),
            AnyReference::Sine(r) => r.freq_hz(),
            AnyReference::Rounded(r) => r.freq_hz(),
        }
    }
}

/// A reference on the loop's clock: at sample `k` (`t = k T`) the reference and its
/// derivatives now, and at the instant the command takes effect (sample `k + d`, `d` the
/// computational delay). The simulator and a deployed controller both take their references
/// from here, so they see the same numbers to the last bit.
///
/// The phase comes from the integer sample index: when the frequency is a rational multiple
/// `p/q` of the sample rate (`f T = p/q`, `q <= `[`MAX_PHASE_DENOMINATOR`], to within four
/// rounding units of `f T`),
/// sample `k` is `(k p mod q)/q` of a period, exactly. Every period of a long run is then the
/// same to the bit, and a turn-around that falls on a sample takes the entering segment's
/// one-sided values (the floating-point `f k T` put a few of them on the old segment, a
/// one-sample jump of the fed-forward slope). Any other frequency keeps `f k T`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceClock {
    wave: AnyReference,
    sample_period_s: f64,
    ahead_samples: usize,
    /// `(p, q)`: `f T = p/q`, when it is rational (`p < q <= MAX_PHASE_DENOMINATOR`).
    ratio: Option<(u32, u32)>,
}

pub use crate::limits::MAX_PHASE_DENOMINATOR;

// The phase's integer arithmetic is 32-bit wherever it can be: a Cortex-M divides and
// converts 32-bit integers in hardware and 64-bit ones in library calls (a hundred
// instructions each).

/// `k mod q`, in 32 bits while `k` fits (2.5 days of samples at 20 kHz).
#[inline]
fn index_mod(k: u64, q: u32) -> u32 {
    match u32::try_from(k) {
        Ok(k) => k % q,
        Err(_) => (k % u64::from(q)) as u32,
    }
}

/// `a b mod m` for `a, b < m <=` [`MAX_PHASE_DENOMINATOR`] without a 64-bit division: the
/// product (below `2^48`) is exact in `u64` and in `f64`, the quotient from the floating-point
/// division is the true one or one off, and one correction either way makes the remainder
/// exact.
#[inline]
fn mul_mod(a: u32, b: u32, m: u32) -> u32 {
    let prod = u64::from(a) * u64::from(b);
    let quot = (f64::from(a) * f64::from(b) / f64::from(m)) as u32;
    let r = prod as i64 - (u64::from(quot) * u64::from(m)) as i64;
    if r < 0 {
        (r + i64::from(m)) as u32
    } else if r >= i64::from(m) {
        (r - i64::from(m)) as u32
    } else {
        r as u32
    }
}

/// `x = p/q` with `q <= MAX_PHASE_DENOMINATOR`, to within four rounding units of `x`, from
/// the continued fraction of `x` (`0 < x`); `None` when no such fraction is that close.
fn rational(x: f64) -> Option<(u32, u32)> {
    if !(x.is_finite() && x > 0.0) {
        return None;
    }
    let tol = 4.0 * f64::EPSILON * x;
    // convergents h/k of the continued fraction [a0; a1, a2, ...]
    let (mut h0, mut h1, mut k0, mut k1) = (1u64, 0u64, 0u64, 1u64);
    let mut y = x;
    for _ in 0..64 {
        let a = libm::floor(y);
        if a > (MAX_PHASE_DENOMINATOR as f64) * 4.0 {
            return None;
        }
        let a = a as u64;
        let (h, k) = (
            a.checked_mul(h0)?.checked_add(h1)?,
            a.checked_mul(k0)?.checked_add(k1)?,
        );
        (h1, h0, k1, k0) = (h0, h, k0, k);
        if k > MAX_PHASE_DENOMINATOR {
            return None;
        }
        if k > 0 && libm::fabs(h as f64 / k as f64 - x) <= tol {
            // k <= MAX_PHASE_DENOMINATOR < 2^32
            return Some(((h % k) as u32, k as u32));
        }
        let rest = y - libm::floor(y);
        if rest == 0.0 {
            return None;
        }
        y = 1.0 / rest;
    }
    None
}

impl ReferenceClock {
    /// `wave` sampled every `sample_period_s`, looking `ahead_samples` ahead.
    ///
    /// # Errors
    /// A non-positive or non-finite period.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::ParamError;
    /// use nanoservo_core::reference::{AnyReference, Cycles, Reference, ReferenceClock, Triangle};
    ///
    /// let tri = Triangle::new(1.4e-5, 2e-6, 50.0)?;
    /// let clock = ReferenceClock::new(AnyReference::Triangle(tri), 5e-5, 1)?;
    /// // 50 Hz at 20 kHz: f T = 1/400, a period of 400 samples
    /// assert_eq!(clock.repeat_samples(), Some(400));
    /// let (mut now, mut ahead) = ([0.0; 2], [0.0; 2]);
    /// clock.fill(7, &mut now, &mut ahead);
    /// // sample 7 and one sample later: 7/400 and 8/400 of a period, exactly
    /// let (mut want_now, mut want_ahead) = ([0.0; 2], [0.0; 2]);
    /// tri.eval_cycles(Cycles::Exact { num: 7, den: 400 }, &mut want_now);
    /// tri.eval_cycles(Cycles::Exact { num: 8, den: 400 }, &mut want_ahead);
    /// assert_eq!((now, ahead), (want_now, want_ahead));
    /// // the peak, a quarter period in (sample 100), is the falling segment's
    /// clock.fill(100, &mut now, &mut ahead);
    /// assert_eq!(now, [1.4e-5 + 2e-6, -4.0 * 2e-6 * 50.0]);
    /// assert!(matches!(
    ///     ReferenceClock::new(AnyReference::Triangle(tri), 0.0, 1),
    ///     Err(ParamError::NonPositive { name: "sample_period_s", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(
        wave: AnyReference,
        sample_period_s: f64,
        ahead_samples: usize,
    ) -> Result<Self, ParamError> {
        let t = positive("sample_period_s", sample_period_s)?;
        Ok(Self {
            wave,
            sample_period_s: t,
            ahead_samples,
            ratio: rational(wave.freq_hz() * t),
        })
    }

    /// The waveform.
    pub fn wave(&self) -> &AnyReference {
        &self.wave
    }
    /// Sample period (s).
    pub fn sample_period_s(&self) -> f64 {
        self.sample_period_s
    }
    /// Samples looked ahead.
    pub fn ahead_samples(&self) -> usize {
        self.ahead_samples
    }

    /// The samples of one period of the sampled reference, when it repeats: `q` of
    /// `f T = p/q` (`q` samples hold `p` periods of the waveform); `None` for a frequency the
    /// clock keeps in floating point.
    pub fn repeat_samples(&self) -> Option<u64> {
        self.ratio.map(|(_, q)| u64::from(q))
    }

    /// Sample `k`'s phase.
    #[inline]
    fn cycles(&self, k: u64) -> Cycles {
        match self.ratio {
            Some((p, q)) => Cycles::Exact {
                num: mul_mod(index_mod(k, q), p, q),
                den: q,
            },
            None => Cycles::Float(self.wave.freq_hz() * (k as f64 * self.sample_period_s)),
        }
    }

    /// The reference at sample `k` into `now` and `d` samples ahead into `ahead` (each
    /// `out[j] = d^j y_d/dt^j`, as many as the slices hold).
    #[inline]
    pub fn fill(&self, k: u64, now: &mut [f64], ahead: &mut [f64]) {
        self.wave.eval_cycles(self.cycles(k), now);
        let later = k.saturating_add(self.ahead_samples as u64);
        self.wave.eval_cycles(self.cycles(later), ahead);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_modular_arithmetic_is_exact_to_the_largest_denominator() {
        let m = MAX_PHASE_DENOMINATOR as u32;
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let edges = [0, 1, 2, m / 2, m - 2, m - 1];
        for &a in &edges {
            for &b in &edges {
                for q in [m, m - 1, 400, 3] {
                    let (a, b) = (a % q, b % q);
                    let want = (u64::from(a) * u64::from(b) % u64::from(q)) as u32;
                    assert_eq!(mul_mod(a, b, q), want, "{a} {b} {q}");
                }
            }
        }
        for _ in 0..100_000 {
            let q = 1 + (next() % u64::from(m)) as u32;
            let (a, b, k) = (
                (next() % u64::from(q)) as u32,
                (next() % u64::from(q)) as u32,
                next(),
            );
            let want = (u64::from(a) * u64::from(b) % u64::from(q)) as u32;
            assert_eq!(mul_mod(a, b, q), want, "{a} {b} {q}");
            assert_eq!(u64::from(index_mod(k, q)), k % u64::from(q));
            assert_eq!(u64::from(index_mod(k >> 32, q)), (k >> 32) % u64::from(q));
        }
    }

    /// Central difference of derivative k-1 against derivative k, with an error budget
    /// `tol * mag(k)` where `mag(k)` is the scale of the k-th derivative.
    fn fd_check<R: Reference>(
        r: &R,
        t: f64,
        order: usize,
        h: f64,
        tol: f64,
        mag: impl Fn(usize) -> f64,
    ) {
        let mut a = [0.0; 8];
        let mut b = [0.0; 8];
        let mut c = [0.0; 8];
        r.eval(t - h, &mut a[..=order]);
        r.eval(t + h, &mut b[..=order]);
        r.eval(t, &mut c[..=order]);
        for k in 1..=order {
            let fd = (b[k - 1] - a[k - 1]) / (2.0 * h);
            assert!(
                (fd - c[k]).abs() <= tol * mag(k),
                "k={k} t={t}: fd {fd} vs {}",
                c[k]
            );
        }
    }

    #[test]
    fn triangle_starts_mid_rise_and_peaks() {
        let tri = Triangle::new(1.0, 2.0, 50.0).unwrap();
        let mut o = [0.0; 3];
        tri.eval(0.0, &mut o);
        assert!((o[0] - 1.0).abs() < 1e-15 && (o[1] - 400.0).abs() < 1e-12);
        tri.eval(0.005, &mut o); // quarter period: the peak
        assert!((o[0] - 3.0).abs() < 1e-12);
        tri.eval(0.015, &mut o); // three quarters: trough
        assert!((o[0] + 1.0).abs() < 1e-12);
    }

    /// The triangle written out over one period from `t = 0` (mid-rise, phase 1/4):
    /// `offset + A (-1 + 4 p)`, slope `4 A f` on the rise `p < 1/2`, `offset + A (3 - 4 p)`,
    /// slope `-4 A f` on the fall, `p = f t + 1/4` modulo 1; no higher derivatives.
    #[test]
    fn triangle_is_piecewise_linear_with_slopes_of_either_sign() {
        let (c, a, f) = (1.0, 2.0, 50.0);
        let tri = Triangle::new(c, a, f).unwrap();
        for i in 0..40 {
            let t = (i as f64 + 0.3) / (40.0 * f);
            let p = (f * t + 0.25) % 1.0;
            let (y, v) = if p < 0.5 {
                (c + a * (-1.0 + 4.0 * p), 4.0 * a * f)
            } else {
                (c + a * (3.0 - 4.0 * p), -4.0 * a * f)
            };
            let mut o = [f64::NAN; 4];
            tri.eval(t, &mut o);
            assert!((o[0] - y).abs() < 1e-12 && o[1] == v, "t = {t}: {o:?}");
            assert_eq!((o[2], o[3]), (0.0, 0.0));
        }
        assert_eq!(tri.period(), 0.02);
        assert_eq!(
            (
                tri.shape().offset,
                tri.shape().amplitude,
                tri.shape().freq_hz
            ),
            (c, a, f)
        );
    }

    /// The falling half mirrors the rising one: `y(p) = y(1 - p)` and the odd derivatives
    /// change sign, the even ones do not (phases on the straights and in both blends).
    #[test]
    fn rounded_triangle_falls_as_the_mirror_of_its_rise() {
        let f = 10.0;
        let r = RoundedTriangle::new(0.5, 1.0, f, 0.4).unwrap();
        let at = |p: f64| {
            let mut o = [0.0; 4];
            r.eval((p - 0.25 + 1.0) / f, &mut o);
            o
        };
        for p in [0.05, 0.2, 0.3, 0.45] {
            let (rise, fall) = (at(p), at(1.0 - p));
            assert!((rise[0] - fall[0]).abs() < 1e-12, "p = {p}");
            assert!(rise[0] > -0.5 && rise[0] < 1.5, "p = {p}: {}", rise[0]);
            for k in 1..4 {
                let sign = if k % 2 == 1 { -1.0 } else { 1.0 };
                let tol = 1e-9 * rise[k].abs().max(1.0);
                assert!((fall[k] - sign * rise[k]).abs() < tol, "p = {p}, k = {k}");
            }
        }
        assert!(at(0.3)[1] > 0.0 && at(0.7)[1] < 0.0);
        assert_eq!(r.rounding(), 0.4);
        assert_eq!(r.period(), 0.1);
    }

    /// Any reference evaluates as the one it holds; the clock at sample `k` is the wave at
    /// `kT` and `kT + dT`.
    #[test]
    fn any_reference_and_the_clock_evaluate_the_wave_they_hold() {
        let waves = [
            AnyReference::Triangle(Triangle::new(1.0, 2.0, 50.0).unwrap()),
            AnyReference::Sine(Sine::new(-1.0, 0.5, 30.0).unwrap()),
            AnyReference::Rounded(RoundedTriangle::new(0.0, 1.0, 10.0, 0.4).unwrap()),
        ];
        for w in waves {
            let (mut any, mut inner) = ([f64::NAN; 3], [f64::NAN; 3]);
            let t = 0.0123;
            w.eval(t, &mut any);
            match w {
                AnyReference::Triangle(r) => r.eval(t, &mut inner),
                AnyReference::Sine(r) => r.eval(t, &mut inner),
                AnyReference::Rounded(r) => r.eval(t, &mut inner),
            }
            assert_eq!(any, inner, "{w:?}");
            let f = w.shape().freq_hz;
            assert_eq!(w.period(), 1.0 / f);
            let clock = ReferenceClock::new(w, 1e-4, 2).unwrap();
            assert_eq!(
                (clock.wave(), clock.sample_period_s(), clock.ahead_samples()),
                (&w, 1e-4, 2)
            );
            let (mut now, mut ahead) = ([0.0; 3], [0.0; 3]);
            clock.fill(7, &mut now, &mut ahead);
            let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
            w.eval(7e-4, &mut a);
            w.eval(9e-4, &mut b);
            for k in 0..3 {
                assert!(
                    (now[k] - a[k]).abs() <= 1e-12 * a[k].abs().max(1.0),
                    "{w:?}"
                );
                assert!(
                    (ahead[k] - b[k]).abs() <= 1e-12 * b[k].abs().max(1.0),
                    "{w:?}"
                );
            }
        }
        assert!(ReferenceClock::new(waves[1], 0.0, 1).is_err());
    }

    #[test]
    fn sine_derivatives_match_finite_differences() {
        let s = Sine::new(0.3, 1.5, 40.0).unwrap();
        for &t in &[0.0, 0.0013, 0.0111, 1.2345] {
            fd_check(&s, t, 6, 1e-6, 1e-6, |k| {
                1.5 * (2.0 * PI * 40.0f64).powi(k as i32)
            });
        }
    }

    /// After 2^24 s (about 194 days) at 50 Hz the phase is reduced to its period first: at
    /// `t = 2^24 s` (838,860,800 whole periods, exact in f64) the sine is at its zero
    /// crossing to the last bit, rising at `A ω`; an unreduced phase (`2π · 8.4e8`) would
    /// carry an error of 7e-8 rad there.
    #[test]
    fn a_sine_keeps_full_precision_after_a_long_run() {
        let s = Sine::new(1.4e-5, 2e-6, 50.0).unwrap();
        let mut o = [0.0; 2];
        s.eval(16_777_216.0, &mut o);
        assert_eq!(o[0], 1.4e-5);
        let slope = 2e-6 * 2.0 * PI * 50.0;
        assert!((o[1] - slope).abs() < 1e-15 * slope, "{}", o[1]);
    }

    #[test]
    fn rounded_triangle_is_c2_and_peaks_exactly() {
        let r = RoundedTriangle::new(0.0, 1.0, 10.0, 0.4).unwrap();
        // derivative scales: v0 kappa^(k-1) f^k (phase units -> time)
        let mag = |k: usize| r.v0 * (FRAC_PI_2 / r.delta).powi(k as i32 - 1) * 10f64.powi(k as i32);
        let mut o = [0.0; 4];
        r.eval(0.025, &mut o); // peak
        assert!((o[0] - 1.0).abs() < 1e-12 && o[1].abs() < 1e-9);
        r.eval(0.075, &mut o); // trough
        assert!((o[0] + 1.0).abs() < 1e-12);
        for &t in &[
            0.0, 0.003, 0.0201, 0.0249, 0.026, 0.049, 0.0702, 0.0799, 0.09,
        ] {
            fd_check(&r, t, 5, 1e-7, 1e-6, mag);
        }
        // continuity of position, velocity and acceleration across a blend edge
        let d = 0.25 * 0.4; // phase half-width
        let t_edge = (0.5 - d - 0.25) / 10.0; // start of the peak blend
        let mut lo = [0.0; 3];
        let mut hi = [0.0; 3];
        r.eval(t_edge - 1e-12, &mut lo);
        r.eval(t_edge + 1e-12, &mut hi);
        for k in 0..3 {
            assert!((lo[k] - hi[k]).abs() < 1e-9 * mag(k.max(1)), "k={k}");
        }
    }
}
