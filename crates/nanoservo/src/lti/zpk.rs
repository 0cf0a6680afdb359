//! Zeros, poles and gain: `G(s) = k prod(s - z_i) / prod(s - p_i)`, `s` in rad/s.

use super::section::monic;
use super::{C64, LtiError, Section, StateSpace, split_conjugates};

/// A pole and a zero closer than this times the pole's `|Re|` nearly cancel
/// ([`Zpk::near_cancellations`]): the data that gave them support two (or one) fewer poles and
/// zeros, and a design or a twin may drop them.
pub const CANCELLATION_THRESHOLD: f64 = 0.05;

/// A real SISO transfer function by its roots. Conjugate partners are stored explicitly.
#[derive(Clone, Debug, PartialEq)]
pub struct Zpk {
    zeros: Vec<C64>,
    poles: Vec<C64>,
    gain: f64,
}

impl Zpk {
    /// Checks that complex roots pair up and the model is proper.
    pub fn new(zeros: Vec<C64>, poles: Vec<C64>, gain: f64) -> Result<Self, LtiError> {
        if !gain.is_finite() {
            return Err(LtiError::NonFinite { what: "gain" });
        }
        if zeros.len() > poles.len() {
            return Err(LtiError::Improper {
                zeros: zeros.len(),
                poles: poles.len(),
            });
        }
        split_conjugates(&zeros, "zeros")?;
        split_conjugates(&poles, "poles")?;
        Ok(Self { zeros, poles, gain })
    }

    /// Same roots, gain chosen so that `G(0) = dc_gain` (no pole or zero at the origin).
    pub fn with_dc_gain(zeros: Vec<C64>, poles: Vec<C64>, dc_gain: f64) -> Result<Self, LtiError> {
        let unit = Self::new(zeros, poles, 1.0)?;
        let g0 = unit.eval(C64::new(0.0, 0.0));
        if !(g0.re.is_finite() && g0.re != 0.0) {
            return Err(LtiError::Singular {
                what: "DC gain (root at the origin)",
            });
        }
        Ok(Self {
            gain: dc_gain / g0.re,
            ..unit
        })
    }

    /// Pole-zero pairs closer than `threshold` times the pole's `|Re|` (pairs with pairs, real
    /// with real; each zero used once, for the poles in order): `(pole, zero, |p - z|/|Re p|)`
    /// for the upper members. Together such a pair changes `|G(jω)|` by at most about
    /// `|p - z|/|Re p|` anywhere.
    pub fn near_cancellations(&self, threshold: f64) -> Vec<(C64, C64, f64)> {
        let mut used = vec![false; self.zeros.len()];
        let mut out = Vec::new();
        for p in self.poles.iter().filter(|p| p.im >= 0.0) {
            let best = self
                .zeros
                .iter()
                .enumerate()
                .filter(|(i, z)| !used[*i] && z.im >= 0.0 && (z.im == 0.0) == (p.im == 0.0))
                .map(|(i, z)| (i, (z - p).norm() / p.re.abs().max(1e-300)))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((i, effect)) = best {
                if effect < threshold {
                    used[i] = true;
                    out.push((*p, self.zeros[i], effect));
                }
            }
        }
        out
    }

    /// The model without its [`Zpk::near_cancellations`] (conjugates too), with the same DC
    /// gain.
    ///
    /// # Errors
    /// A root at the origin (no DC gain to keep).
    pub fn without_cancellations(&self, threshold: f64) -> Result<Zpk, LtiError> {
        let pairs = self.near_cancellations(threshold);
        let drop = |roots: &[C64], gone: &[C64]| -> Vec<C64> {
            let mut out = roots.to_vec();
            for g in gone {
                for r in [*g, g.conj()] {
                    if let Some(i) = out.iter().position(|x| *x == r) {
                        out.remove(i);
                        if r.im == 0.0 {
                            break;
                        }
                    }
                }
            }
            out
        };
        let poles: Vec<C64> = pairs.iter().map(|p| p.0).collect();
        let zeros: Vec<C64> = pairs.iter().map(|p| p.1).collect();
        let g0 = self.eval(C64::new(0.0, 0.0)).re;
        Zpk::with_dc_gain(drop(&self.zeros, &zeros), drop(&self.poles, &poles), g0)
    }

    /// Lightly damped pole or zero pair `-ζω ± jω sqrt(1-ζ²)` (`0 < ζ < 1`), ω in rad/s.
    pub fn pair(omega: f64, zeta: f64) -> [C64; 2] {
        let re = -zeta * omega;
        let im = omega * (1.0 - zeta * zeta).sqrt();
        [C64::new(re, im), C64::new(re, -im)]
    }

    /// Zeros (rad/s).
    pub fn zeros(&self) -> &[C64] {
        &self.zeros
    }
    /// Poles (rad/s).
    pub fn poles(&self) -> &[C64] {
        &self.poles
    }
    /// Gain `k`.
    pub fn gain(&self) -> f64 {
        self.gain
    }

    /// `G(s)`, evaluated as a product of root factors (no polynomial coefficients).
    pub fn eval(&self, s: C64) -> C64 {
        // Interleave zero and pole factors so intermediate magnitudes stay moderate.
        let mut g = C64::new(self.gain, 0.0);
        let n = self.poles.len();
        for i in 0..n {
            if let Some(z) = self.zeros.get(i) {
                g *= s - z;
            }
            g /= s - self.poles[i];
        }
        g
    }

    /// `G(j 2 pi f)` for `f` in Hz.
    pub fn freq_response_hz(&self, f_hz: f64) -> C64 {
        self.eval(C64::new(0.0, 2.0 * std::f64::consts::PI * f_hz))
    }

    /// Factor into first- and second-order sections. Each complex pole pair (then each pair of
    /// real poles) takes the nearest remaining zeros; each section is normalised to unit gain at
    /// DC (or at its natural frequency when DC is degenerate) and the overall gain goes into the
    /// last section.
    pub fn to_sections(&self) -> Result<Vec<Section>, LtiError> {
        let (p_real, p_pairs) = split_conjugates(&self.poles, "poles")?;
        let (mut z_real, mut z_pairs) = split_conjugates(&self.zeros, "zeros")?;
        // pole groups, lowest natural frequency first
        let mut groups: Vec<(Vec<f64>, Option<C64>)> =
            p_pairs.iter().map(|&p| (vec![], Some(p))).collect();
        let mut pr = p_real.clone();
        pr.sort_by(|a, b| a.abs().total_cmp(&b.abs()));
        for ch in pr.chunks(2) {
            groups.push((ch.to_vec(), None));
        }
        let wn = |g: &(Vec<f64>, Option<C64>)| match g {
            (_, Some(p)) => p.norm(),
            (r, None) => r.iter().map(|x| x.abs()).fold(0.0, f64::max),
        };
        groups.sort_by(|a, b| wn(a).total_cmp(&wn(b)));

        let mut sections = Vec::with_capacity(groups.len() + 1);
        let mut total = 1.0;
        for g in &groups {
            let n_poles = g.0.len() + if g.1.is_some() { 2 } else { 0 };
            let centre = match g {
                (_, Some(p)) => *p,
                (r, None) => C64::new(r[0], 0.0),
            };
            // take up to n_poles zeros: prefer a conjugate pair for a 2-pole group
            let mut zr = Vec::new();
            let mut zp = None;
            if n_poles == 2 && !z_pairs.is_empty() {
                let k = nearest(&z_pairs, centre);
                zp = Some(z_pairs.swap_remove(k));
            } else {
                while zr.len() < n_poles && !z_real.is_empty() {
                    let reals: Vec<C64> = z_real.iter().map(|&x| C64::new(x, 0.0)).collect();
                    let k = nearest(&reals, centre);
                    zr.push(z_real.swap_remove(k));
                }
            }
            let sec = Section {
                num: monic(&zr, zp),
                den: monic(&g.0, g.1),
            };
            let norm = section_norm(&sec, wn(g));
            total *= norm;
            sections.push(sec.scaled(1.0 / norm));
        }
        // leftover zeros (possible only when they are not pairable with poles): own sections
        // are improper, so this is an error of the model.
        if !z_real.is_empty() || !z_pairs.is_empty() {
            return Err(LtiError::Improper {
                zeros: self.zeros.len(),
                poles: self.poles.len(),
            });
        }
        let k = self.gain * total;
        match sections.last_mut() {
            Some(last) => *last = last.scaled(k),
            None => sections.push(Section {
                num: [0.0, 0.0, k],
                den: [0.0, 0.0, 1.0],
            }),
        }
        Ok(sections)
    }

    /// Cascade of sections in real modal form (see [`Section::realise`]).
    pub fn realise(&self) -> Result<StateSpace, LtiError> {
        StateSpace::from_sections(&self.to_sections()?)
    }
}

fn nearest(roots: &[C64], target: C64) -> usize {
    let mut best = 0;
    for (i, r) in roots.iter().enumerate() {
        if (r - target).norm() < (roots[best] - target).norm() {
            best = i;
        }
    }
    best
}

/// |section| at DC, or at `j wn` if DC is zero or infinite.
fn section_norm(sec: &Section, wn: f64) -> f64 {
    let g0 = sec.eval(C64::new(0.0, 0.0)).norm();
    if g0.is_finite() && g0 > 0.0 {
        return g0;
    }
    let g = sec.eval(C64::new(0.0, wn.max(1.0))).norm();
    if g.is_finite() && g > 0.0 { g } else { 1.0 }
}
