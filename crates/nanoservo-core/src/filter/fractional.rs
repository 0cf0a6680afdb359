//! Fractional operators `D^r` (here mostly integrals, `r = -μ`), in seconds.
//!
//! [`Oustaloup`]: the recursive approximation of Oustaloup et al. (IEEE TCAS-I 47(1), 2000) in
//! the FOMCON convention, `2N + 1` zero/pole pairs over the band `[ω_b, ω_h]`:
//!
//! ```text
//! s^r ≈ K prod_{k=-N..N} (s + ω'_k)/(s + ω_k),   K = ω_h^r,
//! ω'_k = ω_b (ω_h/ω_b)^((k + N + (1 - r)/2)/(2N + 1)),
//! ω_k  = ω_b (ω_h/ω_b)^((k + N + (1 + r)/2)/(2N + 1))
//! ```
//!
//! Each first-order section is discretised on its own by Tustin prewarped at the geometric mean
//! of its corner frequencies (where its phase peaks), never through one high-order polynomial.
//! The refined (Xue-Zhao-Chen) variant is not offered: for negative orders it has a
//! right-half-plane pole.
//!
//! [`GrunwaldLetnikov`]: the short-memory Grünwald-Letnikov sum, the independent cross-check.

use super::biquad::{Biquad, BiquadState};
use crate::error::{ParamError, finite, positive};
use core::f64::consts::PI;

pub use crate::limits::MAX_OUSTALOUP_N;
use crate::limits::MAX_OUSTALOUP_SECTIONS;

/// Validated Oustaloup approximation of `s^r` and its discretisation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OustaloupParams {
    order: f64,
    band_hz: [f64; 2],
    wb: f64,
    wh: f64,
    n: usize,
    sample_period_s: f64,
    sections: [Biquad; MAX_OUSTALOUP_SECTIONS],
}

impl OustaloupParams {
    /// `s^order` with `-1 < order < 1`, over `[band_lo_hz, band_hi_hz]`, `2N + 1` sections
    /// (`1 <= N <= 10`), discretised at `sample_period_s`. The band's top must stay below
    /// Nyquist.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::ParamError;
    /// use nanoservo_core::filter::OustaloupParams;
    ///
    /// // s^-0.5 over 1 Hz - 2 kHz with N = 4: 9 sections; at the band's geometric centre the
    /// // magnitude w^-0.5 and the phase -pi/4 within the approximation's ripple (1.3 degrees)
    /// let p = OustaloupParams::new(-0.5, 1.0, 2000.0, 4, 5e-5)?;
    /// assert_eq!(p.section_count(), 9);
    /// let w = 2.0 * core::f64::consts::PI * 2000.0f64.sqrt();
    /// let (mag, phase) = p.continuous_response(w);
    /// assert!((mag * w.sqrt() - 1.0).abs() < 1e-12, "{mag}");
    /// assert!((phase + core::f64::consts::FRAC_PI_4).abs() < 0.03, "{phase}");
    /// // the band must end below Nyquist (10 kHz here)
    /// assert!(matches!(
    ///     OustaloupParams::new(-0.5, 1.0, 10_000.0, 4, 5e-5),
    ///     Err(ParamError::Constraint { name: "band_hi_hz", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(
        order: f64,
        band_lo_hz: f64,
        band_hi_hz: f64,
        n: usize,
        sample_period_s: f64,
    ) -> Result<Self, ParamError> {
        finite("order", order)?;
        if !(order > -1.0 && order < 1.0) {
            return Err(ParamError::OutOfRange {
                name: "order",
                value: order,
                min: -1.0,
                max: 1.0,
            });
        }
        positive("band_lo_hz", band_lo_hz)?;
        positive("band_hi_hz", band_hi_hz)?;
        let t = positive("sample_period_s", sample_period_s)?;
        if band_lo_hz >= band_hi_hz {
            return Err(ParamError::Constraint {
                name: "band_lo_hz",
                requirement: "band_lo_hz < band_hi_hz",
            });
        }
        if band_hi_hz >= 0.5 / t {
            return Err(ParamError::Constraint {
                name: "band_hi_hz",
                requirement: "the Oustaloup band must end below Nyquist",
            });
        }
        if !(1..=MAX_OUSTALOUP_N).contains(&n) {
            return Err(ParamError::OutOfRange {
                name: "oustaloup_n",
                value: n as f64,
                min: 1.0,
                max: MAX_OUSTALOUP_N as f64,
            });
        }
        let wb = 2.0 * PI * band_lo_hz;
        let wh = 2.0 * PI * band_hi_hz;
        let mut sections = [Biquad::IDENTITY; MAX_OUSTALOUP_SECTIONS];
        let m = 2 * n + 1;
        for (i, sec) in sections.iter_mut().enumerate().take(m) {
            let (wz, wp) = Self::corners(wb, wh, n, order, i);
            let g = if i == 0 { libm::pow(wh, order) } else { 1.0 };
            let pre = libm::sqrt(wz * wp);
            *sec = Biquad::tustin([0.0, g, g * wz], [0.0, 1.0, wp], t, Some(pre))?;
        }
        Ok(Self {
            order,
            band_hz: [band_lo_hz, band_hi_hz],
            wb,
            wh,
            n,
            sample_period_s: t,
            sections,
        })
    }

    /// Zero and pole frequency (rad/s) of section `i` (`k = i - N`).
    fn corners(wb: f64, wh: f64, n: usize, r: f64, i: usize) -> (f64, f64) {
        let m = (2 * n + 1) as f64;
        let ratio = wh / wb;
        let wz = wb * libm::pow(ratio, (i as f64 + (1.0 - r) / 2.0) / m);
        let wp = wb * libm::pow(ratio, (i as f64 + (1.0 + r) / 2.0) / m);
        (wz, wp)
    }

    /// The order `r`.
    pub fn order(&self) -> f64 {
        self.order
    }

    /// The band `[low, high]` (Hz) as given.
    pub fn band_hz(&self) -> [f64; 2] {
        self.band_hz
    }

    /// `N` (`2N + 1` sections).
    pub fn n(&self) -> usize {
        self.n
    }

    /// The sample period it was discretised at (s).
    pub fn sample_period_s(&self) -> f64 {
        self.sample_period_s
    }

    /// Number of first-order sections, `2N + 1`.
    pub fn section_count(&self) -> usize {
        2 * self.n + 1
    }

    /// The discrete sections (for analysis).
    pub fn sections(&self) -> &[Biquad] {
        &self.sections[..self.section_count()]
    }

    /// Continuous-time response at `w` rad/s as `(magnitude, phase in rad)`.
    pub fn continuous_response(&self, w: f64) -> (f64, f64) {
        let mut mag = libm::pow(self.wh, self.order);
        let mut ph = 0.0;
        for i in 0..self.section_count() {
            let (wz, wp) = Self::corners(self.wb, self.wh, self.n, self.order, i);
            mag *= libm::hypot(w, wz) / libm::hypot(w, wp);
            ph += libm::atan2(w, wz) - libm::atan2(w, wp);
        }
        (mag, ph)
    }
}

/// An Oustaloup operator: parameters and section states.
///
/// The states are kept in two banks: [`Oustaloup::step_pending`] computes a sample from the
/// current bank into the spare one and [`Oustaloup::commit`] makes it current, so a step that
/// turns out to be unusable is dropped without copying or restoring anything. The spare bank
/// is scratch (its `Debug` shows the current states only).
#[derive(Clone, Copy)]
pub struct Oustaloup {
    p: OustaloupParams,
    st: [[BiquadState; MAX_OUSTALOUP_SECTIONS]; 2],
    cur: usize,
}

impl core::fmt::Debug for Oustaloup {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Oustaloup")
            .field("p", &self.p)
            .field("states", &self.states())
            .finish()
    }
}

impl Oustaloup {
    /// At rest.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::filter::{Oustaloup, OustaloupParams};
    ///
    /// // D^-0.5 of a unit step is 2 sqrt(t/pi); inside the band the operator follows it
    /// let t = 5e-5;
    /// let mut op = Oustaloup::new(OustaloupParams::new(-0.5, 0.1, 5000.0, 6, t)?);
    /// assert_eq!(op.step(0.0), 0.0); // at rest
    /// let mut y = 0.0;
    /// for _ in 0..200 {
    ///     y = op.step(1.0);
    /// }
    /// let want = 2.0 * (200.0 * t / core::f64::consts::PI).sqrt();
    /// assert!((y / want - 1.0).abs() < 0.05, "{y} vs {want}");
    /// # Ok::<(), nanoservo_core::ParamError>(())
    /// ```
    pub fn new(p: OustaloupParams) -> Self {
        Self {
            p,
            st: [[BiquadState::default(); MAX_OUSTALOUP_SECTIONS]; 2],
            cur: 0,
        }
    }
    /// Back to rest.
    pub fn reset(&mut self) {
        self.st = [[BiquadState::default(); MAX_OUSTALOUP_SECTIONS]; 2];
        self.cur = 0;
    }
    /// Parameters.
    pub fn params(&self) -> &OustaloupParams {
        &self.p
    }
    /// The current section states.
    pub fn states(&self) -> &[BiquadState] {
        &self.st[self.cur][..self.p.section_count()]
    }
    /// One sample.
    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        let y = self.step_pending(x);
        self.commit();
        y
    }
    /// One sample computed into the spare bank; the current states are untouched until
    /// [`Oustaloup::commit`]. Returns NaN if a new state is not finite (a finite output then
    /// still means every state is usable).
    #[inline]
    pub fn step_pending(&mut self, x: f64) -> f64 {
        let [a, b] = &mut self.st;
        let (from, to) = if self.cur == 0 { (&*a, b) } else { (&*b, a) };
        let mut y = x;
        let mut check = 0.0;
        for i in 0..self.p.section_count() {
            y = self.p.sections[i].step_from(&from[i], &mut to[i], y);
            check += to[i].sum();
        }
        // non-finite states make the sum non-finite (as does an overflowing sum of states of
        // ~1e308, which no usable operator has)
        if check.is_finite() { y } else { f64::NAN }
    }
    /// The pending sample's states become current.
    #[inline]
    pub fn commit(&mut self) {
        self.cur = 1 - self.cur;
    }
}

/// Grünwald-Letnikov `D^r` with a memory of `L` samples:
/// `D^r f(t_k) ≈ T^(-r) sum_{j=0}^{min(k, L-1)} w_j f(t_{k-j})`, `w_0 = 1`,
/// `w_j = w_{j-1} (1 - (r + 1)/j)`.
#[derive(Clone, Debug)]
pub struct GrunwaldLetnikov<const L: usize> {
    w: [f64; L],
    hist: [f64; L],
    head: usize,
    filled: usize,
    scale: f64,
}

impl<const L: usize> GrunwaldLetnikov<L> {
    /// Operator of order `r` (finite) at sample period `sample_period_s`.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::ParamError;
    /// use nanoservo_core::filter::GrunwaldLetnikov;
    ///
    /// // order -1 is the rectangle-rule integral: a unit step integrates to k T
    /// let mut integral = GrunwaldLetnikov::<8>::new(-1.0, 0.25)?;
    /// let y: Vec<f64> = (0..4).map(|_| integral.step(1.0)).collect();
    /// assert_eq!(y, [0.25, 0.5, 0.75, 1.0]);
    /// // order 1 is the backward difference: a ramp of slope 3 differentiates to 3
    /// let mut derivative = GrunwaldLetnikov::<8>::new(1.0, 0.5)?;
    /// let d: Vec<f64> = (1..5).map(|k| derivative.step(3.0 * 0.5 * k as f64)).collect();
    /// assert_eq!(d[1..], [3.0, 3.0, 3.0]);
    /// assert!(matches!(
    ///     GrunwaldLetnikov::<8>::new(f64::NAN, 0.5),
    ///     Err(ParamError::NonFinite { name: "order", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(order: f64, sample_period_s: f64) -> Result<Self, ParamError> {
        finite("order", order)?;
        let t = positive("sample_period_s", sample_period_s)?;
        if L == 0 {
            return Err(ParamError::Constraint {
                name: "L",
                requirement: "memory must hold at least one sample",
            });
        }
        let mut w = [0.0; L];
        w[0] = 1.0;
        for j in 1..L {
            w[j] = w[j - 1] * (1.0 - (order + 1.0) / j as f64);
        }
        Ok(Self {
            w,
            hist: [0.0; L],
            head: 0,
            filled: 0,
            scale: libm::pow(t, -order),
        })
    }

    /// One sample.
    pub fn step(&mut self, x: f64) -> f64 {
        self.head = (self.head + L - 1) % L;
        self.hist[self.head] = x;
        self.filled = (self.filled + 1).min(L);
        let mut acc = 0.0;
        for j in 0..self.filled {
            acc += self.w[j] * self.hist[(self.head + j) % L];
        }
        self.scale * acc
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_keep_the_values_they_were_built_from() {
        let p = OustaloupParams::new(-0.3, 1.0, 2000.0, 4, 5e-5).unwrap();
        assert_eq!((p.order(), p.band_hz(), p.n()), (-0.3, [1.0, 2000.0], 4));
        assert_eq!(p.sample_period_s(), 5e-5);
    }

    /// `Debug` shows the parameters and the committed states only (the pending bank is
    /// scratch): after a step it shows the step's states, the same as its `states()`.
    #[test]
    fn debug_shows_the_parameters_and_the_committed_states() {
        let p = OustaloupParams::new(-0.3, 1.0, 2000.0, 4, 5e-5).unwrap();
        let mut d = Oustaloup::new(p);
        d.step(1.0);
        let shown = std::format!("{d:?}");
        let want = std::format!("Oustaloup {{ p: {p:?}, states: {:?} }}", d.states());
        assert_eq!(shown, want);
        assert!(
            d.states().iter().any(|s| *s != BiquadState::default()),
            "the step moved no state"
        );
    }

    #[test]
    fn validation() {
        assert!(OustaloupParams::new(-0.05, 1.0, 5000.0, 4, 5e-5).is_ok());
        assert!(matches!(
            OustaloupParams::new(-1.0, 1.0, 5000.0, 4, 5e-5),
            Err(ParamError::OutOfRange { name: "order", .. })
        ));
        assert!(matches!(
            OustaloupParams::new(-0.05, 1.0, 12000.0, 4, 5e-5),
            Err(ParamError::Constraint {
                name: "band_hi_hz",
                ..
            })
        ));
        assert!(matches!(
            OustaloupParams::new(-0.05, 100.0, 10.0, 4, 5e-5),
            Err(ParamError::Constraint { .. })
        ));
        assert!(matches!(
            OustaloupParams::new(-0.05, 1.0, 5000.0, 0, 5e-5),
            Err(ParamError::OutOfRange { .. })
        ));
    }

    #[test]
    fn oustaloup_matches_the_ideal_operator_in_band() {
        // |(jw)^r| = w^r and arg = r pi/2 inside [30 wb, wh/30] (the approximation rolls off
        // over the outer decade-and-a-half of the band); the default band and order with the
        // paper's mu1, and a strong order r = -0.5.
        for &(r, n, mag_tol, ph_tol_deg) in &[
            (-6.0 / 115.0, 4, 1e-3, 0.2),
            (-0.5, 4, 1e-3, 1.5),
            (-0.5, 8, 1e-3, 1.5),
        ] {
            let p = OustaloupParams::new(r, 1.0, 5000.0, n, 5e-5).unwrap();
            let (wb, wh) = (2.0 * PI * 1.0, 2.0 * PI * 5000.0);
            let mut w = 30.0 * wb;
            while w < wh / 30.0 {
                let (mag, ph) = p.continuous_response(w);
                let want = libm::pow(w, r);
                assert!(
                    (mag / want - 1.0).abs() < mag_tol,
                    "r={r} N={n} w={w}: {mag} vs {want}"
                );
                assert!(
                    (ph - r * PI / 2.0).abs().to_degrees() < ph_tol_deg,
                    "r={r} N={n} w={w}: phase {ph}"
                );
                w *= 1.37;
            }
        }
    }

    #[test]
    fn discrete_sections_follow_the_continuous_filter_below_a_tenth_of_nyquist() {
        let t = 5e-5;
        let p = OustaloupParams::new(-0.3, 1.0, 5000.0, 4, t).unwrap();
        // Tustin per section, prewarped at its corners: below a tenth of Nyquist the frequency
        // warping stays under 0.5 % in magnitude and 0.6 degrees in phase
        for &f in &[5.0, 50.0, 300.0, 800.0] {
            let w = 2.0 * PI * f;
            let (c, s) = (libm::cos(w * t), libm::sin(w * t));
            // evaluate the cascade at z = e^{jwT}
            let (mut re, mut im) = (1.0, 0.0);
            for bq in p.sections() {
                let (nr, ni) = (bq.b[0] + bq.b[1] * c, -bq.b[1] * s);
                let (dr, di) = (1.0 + bq.a[0] * c, -bq.a[0] * s);
                let d2 = dr * dr + di * di;
                let (qr, qi) = ((nr * dr + ni * di) / d2, (ni * dr - nr * di) / d2);
                let (r2, i2) = (re * qr - im * qi, re * qi + im * qr);
                re = r2;
                im = i2;
            }
            let (mag, ph) = p.continuous_response(w);
            assert!((libm::hypot(re, im) / mag - 1.0).abs() < 5e-3, "{f} Hz");
            assert!((libm::atan2(im, re) - ph).abs() < 1e-2, "{f} Hz");
        }
    }

    /// Lemma 2: `D^-μ t^ν = Γ(ν+1)/Γ(ν+μ+1) t^(ν+μ)`.
    fn lemma2(mu: f64, nu: f64, t: f64) -> f64 {
        libm::tgamma(nu + 1.0) / libm::tgamma(nu + mu + 1.0) * libm::pow(t, nu + mu)
    }

    #[test]
    fn grunwald_letnikov_reproduces_lemma_2() {
        let (mu, nu, t) = (0.3, 1.0, 1e-4);
        let mut gl = GrunwaldLetnikov::<4000>::new(-mu, t).unwrap();
        let mut worst: f64 = 0.0;
        for k in 0..4000 {
            let tk = k as f64 * t;
            let y = gl.step(libm::pow(tk, nu));
            if k >= 400 {
                worst = worst.max((y / lemma2(mu, nu, tk) - 1.0).abs());
            }
        }
        // first-order method: error O(T/t) <= 1e-4 / 0.04 ~ 2.5e-3
        assert!(worst < 5e-3, "{worst}");
    }

    #[test]
    fn oustaloup_reproduces_lemma_2_in_its_band() {
        // ramp input, the paper's mu1, band [0.01 Hz, 5 kHz]: inside 1/wh << t << 1/wb the
        // band-limited operator follows the exact fractional integral.
        let (mu, nu, t) = (6.0 / 115.0, 1.0, 5e-5);
        let p = OustaloupParams::new(-mu, 0.01, 5000.0, 6, t).unwrap();
        let mut d = Oustaloup::new(p);
        let mut gl = GrunwaldLetnikov::<6000>::new(-mu, t).unwrap();
        let mut worst: f64 = 0.0;
        let mut worst_gl: f64 = 0.0;
        for k in 0..6000 {
            let tk = k as f64 * t;
            let x = libm::pow(tk, nu);
            let y = d.step(x);
            let z = gl.step(x);
            if tk >= 0.01 {
                worst = worst.max((y / lemma2(mu, nu, tk) - 1.0).abs());
                worst_gl = worst_gl.max((y / z - 1.0).abs());
            }
        }
        assert!(worst < 0.01, "Oustaloup vs Lemma 2: {worst}");
        assert!(
            worst_gl < 0.01,
            "Oustaloup vs Grünwald-Letnikov: {worst_gl}"
        );
    }

    #[test]
    fn every_section_is_stable() {
        let p = OustaloupParams::new(-0.5, 0.1, 6000.0, 10, 5e-5).unwrap();
        assert!(p.sections().iter().all(|s| s.is_stable()));
    }
}
