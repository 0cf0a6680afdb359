//! The linear design model of eq. (1) as the control law uses it, in scaled time.
//!
//! ```text
//! y^(n) + sum_{k<n} a_k y^(k) = B(s) v,   B(s) = b_0 prod (1 - s/z_i)            (1), (29)
//! ```
//!
//! With `τ = ω_s t` (`ω_s` near the first resonance) every coefficient is O(1)-ish:
//! `ā_k = a_k/ω_s^(n-k)`, `b̄_0 = b_0/ω_s^n`, zeros `z̄_i = z_i/ω_s`; derivatives are
//! `ȳ^(k) = y^(k)/ω_s^k`. Nothing here is ever formed in rad/s (a 10th-order `a_0` is ~1e43).
//!
//! The virtual control `V̄_c` becomes the command through `1/B(s)` (eq. 33), realised as a
//! cascade of first- and second-order sections with unit DC gain, each discretised by Tustin
//! prewarped at its natural frequency. `B(s)` must be minimum phase: a zero in the closed right
//! half-plane is a typed error here, not a divergence later.

use super::MAX_ORDER;
use crate::codec::{LoadError, Reader, Writer};
use crate::error::{ParamError, finite, positive};
use crate::filter::biquad::{Biquad, BiquadState};

pub use crate::limits::{MAX_B_SECTIONS, MAX_B_ZEROS};

/// Validated design model (with the zeros it was built from, for export).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DesignModel {
    n: usize,
    time_scale: f64,
    a: [f64; MAX_ORDER],
    b0: f64,
    zeros: [(f64, f64); MAX_B_ZEROS],
    zeros_len: usize,
    inv_b: [Biquad; MAX_B_SECTIONS],
    inv_b_len: usize,
    sample_period_s: f64,
}

impl DesignModel {
    /// `n` (design order, `2..=10`); `time_scale` `ω_s` (rad/s); `a_bar[k]`, `k < n`, the scaled
    /// denominator coefficients; `b0_bar = b_0/ω_s^n` the scaled input gain (position unit per
    /// unit command; since `B(0) = b_0`, the static gain is `G(0) = b̄_0/ā_0`); `zeros_bar` the
    /// scaled zeros of `B`, given as `(re, im)` with one entry per real zero and one per
    /// conjugate pair (`im > 0`); `sample_period_s` for the `1/B` sections.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::ParamError;
    /// use nanoservo_core::smc::design_model::DesignModel;
    ///
    /// // order 2 in scaled time (w_s = 4500 rad/s), static gain G(0) = b0/a0 = 2.8e-6 m/V
    /// let m = DesignModel::new(2, 4500.0, &[1.0, 0.016], 2.8e-6, &[], 5e-5)?;
    /// assert_eq!((m.order(), m.b0_bar() / m.a_bar()[0]), (2, 2.8e-6));
    /// assert!(m.inverse_b_sections().is_empty());
    /// // a conjugate pair of zeros: one 1/B section, of unit DC gain
    /// let z = DesignModel::new(4, 4500.0, &[1.0; 4], 1.0, &[(-0.3, 0.8)], 5e-5)?;
    /// assert_eq!(z.inverse_b_sections().len(), 1);
    /// assert!((z.inverse_b_sections()[0].dc_gain() - 1.0).abs() < 1e-12);
    /// // a zero in the right half-plane (not minimum phase), an order beyond MAX_ORDER: refused
    /// assert!(matches!(
    ///     DesignModel::new(2, 4500.0, &[1.0, 0.016], 2.8e-6, &[(0.5, 0.0)], 5e-5),
    ///     Err(ParamError::Constraint { name: "b_zeros", .. })
    /// ));
    /// assert!(matches!(
    ///     DesignModel::new(11, 4500.0, &[1.0; 11], 2.8e-6, &[], 5e-5),
    ///     Err(ParamError::OutOfRange { name: "n", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(
        n: usize,
        time_scale: f64,
        a_bar: &[f64],
        b0_bar: f64,
        zeros_bar: &[(f64, f64)],
        sample_period_s: f64,
    ) -> Result<Self, ParamError> {
        check_order(n)?;
        let ws = positive("time_scale", time_scale)?;
        let t = positive("sample_period_s", sample_period_s)?;
        let a = denominator(n, a_bar)?;
        check_input_gain(b0_bar)?;
        let zeros = zero_entries(n, zeros_bar)?;
        let (inv_b, len) = inverse_b(zeros_bar, ws, t)?;
        Ok(Self {
            n,
            time_scale: ws,
            a,
            b0: b0_bar,
            zeros,
            zeros_len: zeros_bar.len(),
            inv_b,
            inv_b_len: len,
            sample_period_s: t,
        })
    }

    /// Design order `n`.
    pub fn order(&self) -> usize {
        self.n
    }
    /// `ω_s` (rad/s).
    pub fn time_scale(&self) -> f64 {
        self.time_scale
    }
    /// `ā_k`, `k < n`.
    pub fn a_bar(&self) -> &[f64] {
        &self.a[..self.n]
    }
    /// `b̄_0`.
    pub fn b0_bar(&self) -> f64 {
        self.b0
    }
    /// The scaled zeros of `B` as given (`(re, im)`, one entry per real zero or pair).
    pub fn zeros_bar(&self) -> &[(f64, f64)] {
        &self.zeros[..self.zeros_len]
    }
    /// The sample period of the `1/B` sections, i.e. of the loop (s).
    pub fn sample_period_s(&self) -> f64 {
        self.sample_period_s
    }
    /// The discrete `1/B` sections (unit DC gain).
    pub fn inverse_b_sections(&self) -> &[Biquad] {
        &self.inv_b[..self.inv_b_len]
    }
    /// `sum_k ā_k ȳ^(k)`, `k < n` (missing entries count as zero).
    #[inline]
    pub fn sum_a(&self, y_bar: &[f64]) -> f64 {
        self.a[..self.n].iter().zip(y_bar).map(|(a, y)| a * y).sum()
    }
}

/// The design model's part of the export image's SMC core (layout on
/// [`Kind`](crate::any_controller::Kind)).
impl DesignModel {
    /// Writes `n | time_scale | a_bar [n] | b0_bar | zeros | zeros x (re, im)`.
    pub(crate) fn write_image(&self, w: &mut Writer<'_>) {
        w.count(self.order());
        w.f64(self.time_scale());
        w.f64s(self.a_bar());
        w.f64(self.b0_bar());
        w.count(self.zeros_bar().len());
        for &(re, im) in self.zeros_bar() {
            w.f64s(&[re, im]);
        }
    }

    /// Reads what [`DesignModel::write_image`] writes, through [`DesignModel::new`] at the
    /// loop's period `t` (s).
    pub(crate) fn read_image(r: &mut Reader<'_>, t: f64) -> Result<Self, LoadError> {
        let n = r.count("design.n", 2, MAX_ORDER)?;
        let ws = r.f64("design.time_scale")?;
        let mut a = [0.0; MAX_ORDER];
        r.f64s("design.a_bar", &mut a[..n])?;
        let b0 = r.f64("design.b0_bar")?;
        let m = r.count("design.zeros", 0, MAX_B_ZEROS)?;
        let mut zeros = [(0.0, 0.0); MAX_B_ZEROS];
        for z in zeros.iter_mut().take(m) {
            *z = (r.f64("design.zeros")?, r.f64("design.zeros")?);
        }
        Ok(Self::new(n, ws, &a[..n], b0, &zeros[..m], t)?)
    }
}

/// `n` in `2..=MAX_ORDER`.
fn check_order(n: usize) -> Result<(), ParamError> {
    if !(2..=MAX_ORDER).contains(&n) {
        return Err(ParamError::OutOfRange {
            name: "n",
            value: n as f64,
            min: 2.0,
            max: MAX_ORDER as f64,
        });
    }
    Ok(())
}

/// `ā_0 .. ā_{n-1}`, exactly `n` finite coefficients, in an array of the capacity.
fn denominator(n: usize, a_bar: &[f64]) -> Result<[f64; MAX_ORDER], ParamError> {
    if a_bar.len() != n {
        return Err(ParamError::Constraint {
            name: "a_bar",
            requirement: "needs exactly n coefficients a_0..a_{n-1}",
        });
    }
    let mut a = [0.0; MAX_ORDER];
    for (k, &v) in a_bar.iter().enumerate() {
        a[k] = finite("a_bar", v)?;
    }
    Ok(a)
}

/// `b̄_0` finite and not zero.
fn check_input_gain(b0_bar: f64) -> Result<(), ParamError> {
    finite("b0_bar", b0_bar)?;
    if b0_bar == 0.0 {
        return Err(ParamError::Constraint {
            name: "b0_bar",
            requirement: "the static input gain must not be zero",
        });
    }
    Ok(())
}

/// The zero entries as given, fewer zeros than the order (`m < n`, a pair counting two) and
/// at most [`MAX_B_ZEROS`] entries, in an array of the capacity.
fn zero_entries(
    n: usize,
    zeros_bar: &[(f64, f64)],
) -> Result<[(f64, f64); MAX_B_ZEROS], ParamError> {
    // m zeros, m < n
    let m: usize = zeros_bar
        .iter()
        .map(|&(_, im)| if im != 0.0 { 2 } else { 1 })
        .sum();
    if m >= n {
        return Err(ParamError::Constraint {
            name: "b_zeros",
            requirement: "B(s) needs fewer zeros than the design order (m < n)",
        });
    }
    if zeros_bar.len() > MAX_B_ZEROS {
        return Err(ParamError::Constraint {
            name: "b_zeros",
            requirement: "at most 8 zeros (4 sections) in B(s)",
        });
    }
    let mut zeros = [(0.0, 0.0); MAX_B_ZEROS];
    zeros[..zeros_bar.len()].copy_from_slice(zeros_bar);
    Ok(zeros)
}

/// The `1/B` cascade (eq. 33) of the scaled zeros `zeros_bar` in physical rad/s (`ws`), each
/// section with unit DC gain, discretised at `t` by Tustin prewarped at its natural
/// frequency: real zeros grouped in pairs, conjugate pairs alone, a last odd real zero in a
/// first-order section. The sections and how many.
fn inverse_b(
    zeros_bar: &[(f64, f64)],
    ws: f64,
    t: f64,
) -> Result<([Biquad; MAX_B_SECTIONS], usize), ParamError> {
    let mut inv_b = [Biquad::IDENTITY; MAX_B_SECTIONS];
    let mut len = 0;
    let mut pending_real: Option<f64> = None;
    let mut push = |sec: Biquad, len: &mut usize| -> Result<(), ParamError> {
        if *len == MAX_B_SECTIONS {
            return Err(ParamError::Constraint {
                name: "b_zeros",
                requirement: "at most 8 zeros (4 sections) in B(s)",
            });
        }
        inv_b[*len] = sec;
        *len += 1;
        Ok(())
    };
    for &(re, im) in zeros_bar {
        check_zero(re, im)?;
        if im > 0.0 {
            // 1/B section: w² / (s² - 2 re s + |z|²) in physical rad/s (unit DC gain)
            let w2 = (re * re + im * im) * ws * ws;
            let sec = Biquad::tustin(
                [0.0, 0.0, w2],
                [1.0, -2.0 * re * ws, w2],
                t,
                prewarp(libm::sqrt(w2), t),
            )?;
            push(sec, &mut len)?;
        } else if let Some(r0) = pending_real.take() {
            let (p1, p2) = (-r0 * ws, -re * ws);
            let sec = Biquad::tustin(
                [0.0, 0.0, p1 * p2],
                [1.0, p1 + p2, p1 * p2],
                t,
                prewarp(libm::sqrt(p1 * p2), t),
            )?;
            push(sec, &mut len)?;
        } else {
            pending_real = Some(re);
        }
    }
    if let Some(r0) = pending_real {
        let p = -r0 * ws;
        let sec = Biquad::tustin([0.0, 0.0, p], [0.0, 1.0, p], t, prewarp(p, t))?;
        push(sec, &mut len)?;
    }
    Ok((inv_b, len))
}

/// A zero entry `(re, im)`: finite, in the open left half-plane, a pair given once (`im > 0`).
fn check_zero(re: f64, im: f64) -> Result<(), ParamError> {
    finite("b_zeros", re)?;
    finite("b_zeros", im)?;
    if re >= 0.0 {
        return Err(ParamError::Constraint {
            name: "b_zeros",
            requirement: "B(s) must be minimum phase (every zero in the open left half-plane)",
        });
    }
    if im < 0.0 {
        return Err(ParamError::Constraint {
            name: "b_zeros",
            requirement: "give each conjugate pair once, with im > 0",
        });
    }
    Ok(())
}

/// Prewarp at `w` if it is safely below Nyquist.
fn prewarp(w: f64, t: f64) -> Option<f64> {
    if w * t < 0.9 * core::f64::consts::PI {
        Some(w)
    } else {
        None
    }
}

/// State of the `1/B` filter.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InverseBState {
    st: [BiquadState; MAX_B_SECTIONS],
}

impl InverseBState {
    /// Command `v = (1/b̄_0) (1/B_n) V̄_c`.
    #[inline]
    pub fn step(&mut self, m: &DesignModel, v_bar: f64) -> f64 {
        let mut x = v_bar / m.b0;
        for i in 0..m.inv_b_len {
            x = m.inv_b[i].step(&mut self.st[i], x);
        }
        x
    }
    /// [`InverseBState::step`] computed into `next` (whose used sections it overwrites), this
    /// state untouched; `None` if the command or a section state is not finite.
    #[inline]
    pub fn step_into(&self, m: &DesignModel, v_bar: f64, next: &mut Self) -> Option<f64> {
        let mut x = v_bar / m.b0;
        for i in 0..m.inv_b_len {
            x = m.inv_b[i].step_from(&self.st[i], &mut next.st[i], x);
        }
        let states_ok = next.st[..m.inv_b_len].iter().all(BiquadState::is_finite);
        (x.is_finite() && states_ok).then_some(x)
    }
    /// Take the used sections of `next` (see [`InverseBState::step_into`]).
    #[inline]
    pub fn commit(&mut self, m: &DesignModel, next: &Self) {
        if m.inv_b_len > 0 {
            self.st[..m.inv_b_len].copy_from_slice(&next.st[..m.inv_b_len]);
        }
    }
    /// At rest with input `V̄_c = v_bar`.
    pub fn settle(&mut self, m: &DesignModel, v_bar: f64) {
        let x = v_bar / m.b0;
        for i in 0..m.inv_b_len {
            self.st[i] = m.inv_b[i].steady_state(x, x); // unit DC gain
        }
    }
    /// Every used section state finite.
    pub fn is_finite(&self, m: &DesignModel) -> bool {
        self.st[..m.inv_b_len].iter().all(BiquadState::is_finite)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `(re, im)` of a biquad at `z = e^{jθ}`.
    fn response(b: &Biquad, th: f64) -> (f64, f64) {
        let (c1, s1, c2, s2) = (th.cos(), -th.sin(), (2.0 * th).cos(), -(2.0 * th).sin());
        let n = (
            b.b[0] + b.b[1] * c1 + b.b[2] * c2,
            b.b[1] * s1 + b.b[2] * s2,
        );
        let d = (1.0 + b.a[0] * c1 + b.a[1] * c2, b.a[0] * s1 + b.a[1] * s2);
        let m = d.0 * d.0 + d.1 * d.1;
        ((n.0 * d.0 + n.1 * d.1) / m, (n.1 * d.0 - n.0 * d.1) / m)
    }

    /// The `1/B` sections (a complex pair, a pair of real zeros, a lone real zero, in that
    /// order) are exact at their prewarp frequencies: there each equals its analog section
    /// `w²/(w² - ω² + j 2ζwω)` or `p/(p + jω)`, written out.
    #[test]
    fn inverse_b_sections_are_exact_at_their_prewarp_frequencies() {
        let (ws, t) = (4500.0, 5e-5);
        let zeros = [(-0.3, 0.8), (-0.5, 0.0), (-2.0, 0.0), (-1.2, 0.0)];
        let m = DesignModel::new(6, ws, &[1.0; 6], 1.0, &zeros, t).unwrap();
        let secs = m.inverse_b_sections();
        assert_eq!(secs.len(), 3);
        let close = |got: (f64, f64), want: (f64, f64)| {
            let e = ((got.0 - want.0).powi(2) + (got.1 - want.1).powi(2)).sqrt();
            e < 1e-9 * (want.0 * want.0 + want.1 * want.1).sqrt()
        };
        // complex pair: w² = |z|² ws², 2ζw = -2 re ws; at ω = w the response is w²/(j 2ζw w)
        let w = (0.73f64).sqrt() * ws;
        let want = (0.0, -w * w / (0.6 * ws * w));
        assert!(
            close(response(&secs[0], w * t), want),
            "{:?}",
            response(&secs[0], w * t)
        );
        // real pair p1 = 0.5 ws, p2 = 2 ws at ω = sqrt(p1 p2): p1 p2/((p1 + jω)(p2 + jω))
        let (p1, p2) = (0.5 * ws, 2.0 * ws);
        let w = (p1 * p2).sqrt();
        let den = (p1 * p2 - w * w, (p1 + p2) * w);
        let mag = den.0 * den.0 + den.1 * den.1;
        let want = (p1 * p2 * den.0 / mag, -p1 * p2 * den.1 / mag);
        assert!(close(response(&secs[1], w * t), want));
        // lone real zero p = 1.2 ws at ω = p: p/(p + jp) = (1 - j)/2
        let p = 1.2 * ws;
        assert!(close(response(&secs[2], p * t), (0.5, -0.5)));
    }

    /// A section is prewarped up to `w T = 0.9 π` and plain Tustin above: a lone real zero
    /// `p` with `p T = 1.0` is exact at `p` (`p/(p + jp) = (1 - j)/2`); one with `p T = 3.0`
    /// (above `0.9 π`) and one with `p T = 4.0` (above Nyquist) map by `s = (2/T)(z-1)/(z+1)`,
    /// so at `ω T = 1` each is the analog `p/(p + j ω_a)` at `ω_a = (2/T) tan(1/2)`.
    #[test]
    fn sections_are_prewarped_below_nine_tenths_of_nyquist_only() {
        let (ws, t) = (4500.0, 5e-5);
        let section = |p_t: f64| {
            let re = -p_t / t / ws;
            let m = DesignModel::new(2, ws, &[1.0, 1.0], 1.0, &[(re, 0.0)], t).unwrap();
            m.inverse_b_sections()[0]
        };
        let close = |got: (f64, f64), want: (f64, f64)| {
            let e = ((got.0 - want.0).powi(2) + (got.1 - want.1).powi(2)).sqrt();
            e < 1e-12 * (want.0 * want.0 + want.1 * want.1).sqrt()
        };
        let got = response(&section(1.0), 1.0);
        assert!(close(got, (0.5, -0.5)), "{got:?}");
        let wa = (2.0 / t) * 0.5f64.tan();
        for p_t in [3.0, 4.0] {
            let p = p_t / t;
            let want = (p * p / (p * p + wa * wa), -p * wa / (p * p + wa * wa));
            let got = response(&section(p_t), 1.0);
            assert!(close(got, want), "p T = {p_t}: {got:?} against {want:?}");
        }
    }

    /// Stepping `1/B` in place and stepping it into a spare state then committing are the
    /// same recursion (a real zero and a complex pair, so both kinds of section hold state).
    #[test]
    fn a_committed_step_is_the_step_in_place() {
        let m =
            DesignModel::new(4, 4500.0, &[1.0; 4], 1.0, &[(-0.3, 0.8), (-1.2, 0.0)], 5e-5).unwrap();
        assert_eq!(m.inverse_b_sections().len(), 2);
        let (mut in_place, mut committed) = (InverseBState::default(), InverseBState::default());
        let mut next = InverseBState::default();
        let mut moved = false;
        for k in 0..30 {
            let v = libm::sin(0.4 * k as f64);
            let a = in_place.step(&m, v);
            let b = committed.step_into(&m, v, &mut next).unwrap();
            committed.commit(&m, &next);
            assert_eq!(a.to_bits(), b.to_bits(), "k {k}");
            assert_eq!(in_place, committed, "k {k}");
            moved |= (a - v).abs() > 1e-3;
        }
        assert!(moved, "the sections hold state");
    }

    /// The most zeros `B` may have, eight real ones, are accepted and fill the four sections
    /// (paired in order); a ninth is refused.
    #[test]
    fn eight_real_zeros_fill_the_four_sections() {
        let zeros: std::vec::Vec<(f64, f64)> = (1..=9).map(|k| (-0.5 * k as f64, 0.0)).collect();
        let m = DesignModel::new(10, 4500.0, &[1.0; 10], 1.0, &zeros[..8], 5e-5).unwrap();
        assert_eq!(m.inverse_b_sections().len(), MAX_B_SECTIONS);
        assert!(DesignModel::new(10, 4500.0, &[1.0; 10], 1.0, &zeros, 5e-5).is_err());
    }

    #[test]
    fn non_minimum_phase_b_is_rejected() {
        let r = DesignModel::new(4, 4500.0, &[1.0, 2.0, 3.0, 1.0], 1.0, &[(0.5, 2.0)], 5e-5);
        assert!(matches!(
            r,
            Err(ParamError::Constraint {
                name: "b_zeros",
                ..
            })
        ));
        let r = DesignModel::new(4, 4500.0, &[1.0, 2.0, 3.0, 1.0], 1.0, &[(0.0, 2.0)], 5e-5);
        assert!(
            r.is_err(),
            "a zero on the imaginary axis is not minimum phase"
        );
        let r = DesignModel::new(
            3,
            4500.0,
            &[1.0, 2.0, 3.0],
            1.0,
            &[(-1.0, 0.0), (-2.0, 0.0), (-3.0, 0.0)],
            5e-5,
        );
        assert!(
            matches!(
                r,
                Err(ParamError::Constraint {
                    name: "b_zeros",
                    ..
                })
            ),
            "m >= n"
        );
    }

    #[test]
    fn inverse_b_has_unit_dc_gain_and_stable_sections() {
        let m = DesignModel::new(
            6,
            4500.0,
            &[1.0; 6],
            2.0,
            &[(-0.1, 6.0), (-0.5, 0.0), (-0.7, 0.0), (-1.5, 0.0)],
            5e-5,
        )
        .unwrap();
        assert_eq!(m.inverse_b_sections().len(), 3);
        for s in m.inverse_b_sections() {
            assert!(s.is_stable());
            assert!((s.dc_gain() - 1.0).abs() < 1e-12);
        }
        let mut st = InverseBState::default();
        st.settle(&m, 3.0);
        assert!((st.step(&m, 3.0) - 1.5).abs() < 1e-12);
    }
}
