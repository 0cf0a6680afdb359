//! Rational fitting of frequency-response data: relaxed vector fitting (Gustavsen & Semlyen
//! 1999; Gustavsen 2006) with the numerator degree constrained, then a Levenberg-Marquardt
//! polish of the factored model.
//!
//! **Vector fitting.** The model is a sum of partial fractions in scaled frequency
//! `s̃ = s/ω_s` (`ω_s` the top of the band, so in-band poles have `|p̃| <= 1`):
//!
//! ```text
//! f(s̃) = Σ_i r_i / (s̃ - p̃_i)          (N poles, real or in conjugate pairs, real data)
//! ```
//!
//! Each iteration solves one linear least-squares problem in the partial-fraction basis (well
//! conditioned for distinct poles, unlike powers of `s`) for a weighting function
//! `σ(s̃) = d̃ + Σ c̃_i/(s̃ - p̃_i)` with `σ f ≈ p`; the zeros of `σ`, the eigenvalues of a real
//! `N x N` matrix, are the next poles (a Sanathanan-Koerner iteration whose denominator lives in
//! the partial-fraction basis). Unstable poles are reflected into the left half plane, poles
//! beyond [`MAX_POLE_RADIUS`] pulled back (far poles act in band as constants and make the
//! basis degenerate).
//!
//! **`M < N` zeros.** A strictly proper sum has a numerator of degree `N - 1`; its degree is
//! `M` exactly when the first `N - M - 1` moments vanish, `Σ r_i p̃_i^m = 0`
//! (`f(s̃) = Σ_m s̃^(-m-1) Σ_i r_i p̃_i^m`). These are linear in the residues, so they are
//! imposed exactly in the null space of the moment matrix (in the relocation and in the
//! residue fit). The zeros of the partial-fraction sum are the eigenvalues of a bounded matrix
//! after the shift-and-invert `λ = 1/(s̃ - 1)` (see `zeros_of`), polished by Newton steps.
//!
//! **Polish.** The relocation is a linearisation and need not lower the true error, so each
//! iterate is factored and the best factored model is kept; Levenberg-Marquardt on all its
//! roots (gain by least squares, poles stable by construction, none narrower than
//! `min_real_part`, a weak penalty on undetermined damping) then minimises the true weighted
//! error `Σ w² |G - H|²` on all points. Far roots enter through normalised factors
//! `1 - s̃/r`, so nothing overflows. No polynomial coefficient is ever formed.

use crate::lti::C64;
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

/// Settings of a fit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VectorFitSettings {
    /// Number of poles `N >= 1`.
    pub poles: usize,
    /// Number of zeros `M < N`.
    pub zeros: usize,
    /// Pole-relocation iterations (at most; stops when the poles no longer move).
    pub iterations: usize,
    /// Smallest `|Re|` of a pole or a complex zero (rad/s): a resonance or notch narrower than
    /// the data's frequency resolution cannot be seen in the data (typically `π Δf`).
    pub min_real_part: f64,
}

/// A fitted model in scaled frequency and in rad/s.
#[derive(Clone, Debug, PartialEq)]
pub struct VectorFit {
    /// Frequency scale `ω_s` (rad/s).
    pub omega_scale: f64,
    /// Poles (rad/s), conjugates listed.
    pub poles: Vec<C64>,
    /// Zeros (rad/s), conjugates listed.
    pub zeros: Vec<C64>,
    /// Gain `k` of `G(s) = k prod(s - z)/prod(s - p)`, `s` in rad/s.
    pub gain: f64,
    /// Relocation iterations run.
    pub iterations: usize,
    /// Weighted sum of squared errors of the factored model, `Σ w² |G - H|²`.
    pub weighted_sse: f64,
}

/// Why a fit failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FitError {
    /// Orders, data lengths or values are unusable.
    #[error("{0}")]
    Input(String),
    /// A linear algebra step failed (singular least-squares problem).
    #[error("vector fitting failed: {0}")]
    Numerical(String),
}

/// One pole of the real basis: a real pole or the upper member of a conjugate pair.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Pole {
    Real(f64),
    Pair(C64),
}

impl Pole {
    fn width(&self) -> usize {
        match self {
            Pole::Real(_) => 1,
            Pole::Pair(_) => 2,
        }
    }
}

/// Basis values at `s`: `1/(s-a)` for a real pole, `(1/(s-a) + 1/(s-ā), j/(s-a) - j/(s-ā))` for
/// a pair, so that real coefficients `(c1, c2)` stand for the residue `c1 + j c2` at `a`.
fn basis_row(poles: &[Pole], s: C64, out: &mut Vec<C64>) {
    out.clear();
    let j = C64::new(0.0, 1.0);
    for p in poles {
        match *p {
            Pole::Real(a) => out.push(1.0 / (s - a)),
            Pole::Pair(a) => {
                let (u, v) = (1.0 / (s - a), 1.0 / (s - a.conj()));
                out.push(u + v);
                out.push(j * u - j * v);
            }
        }
    }
}

/// Real block-diagonal `(A, b)` with `c^T (sI - A)^-1 b = Σ c_i φ_i(s)` for the basis above.
fn realisation(poles: &[Pole]) -> (DMatrix<f64>, DVector<f64>) {
    let n: usize = poles.iter().map(Pole::width).sum();
    let mut a = DMatrix::zeros(n, n);
    let mut b = DVector::zeros(n);
    let mut i = 0;
    for p in poles {
        match *p {
            Pole::Real(x) => {
                a[(i, i)] = x;
                b[i] = 1.0;
                i += 1;
            }
            Pole::Pair(x) => {
                a[(i, i)] = x.re;
                a[(i, i + 1)] = x.im;
                a[(i + 1, i)] = -x.im;
                a[(i + 1, i + 1)] = x.re;
                b[i] = 2.0;
                i += 2;
            }
        }
    }
    (a, b)
}

/// Largest pole modulus in scaled frequency (`MAX_POLE_RADIUS` times the top of the band).
/// A pole beyond it acts in band as a constant; letting it run off makes the fit
/// ill-conditioned, so relocated poles are pulled back onto this circle.
pub(crate) const MAX_POLE_RADIUS: f64 = 50.0;

/// Eigenvalues of a real matrix as real poles and pair representatives: unstable ones
/// reflected, those beyond [`MAX_POLE_RADIUS`] pulled back, none left on the imaginary axis.
fn poles_from_eigenvalues(m: &DMatrix<f64>, min_re: f64) -> Result<Vec<Pole>, FitError> {
    let eig = m.complex_eigenvalues();
    let mut out = Vec::new();
    for &l in eig.iter() {
        if !(l.re.is_finite() && l.im.is_finite()) {
            return Err(FitError::Numerical("non-finite pole".into()));
        }
        let l = if l.norm() > MAX_POLE_RADIUS {
            l * (MAX_POLE_RADIUS / l.norm())
        } else {
            l
        };
        let re = -l.re.abs().max(min_re).max(1e-9 * l.norm().max(1e-12));
        if l.im > 0.0 {
            out.push(Pole::Pair(C64::new(re, l.im)));
        } else if l.im == 0.0 {
            out.push(Pole::Real(re));
        }
    }
    let n: usize = out.iter().map(Pole::width).sum();
    if n != m.nrows() {
        return Err(FitError::Numerical(format!(
            "pole relocation returned {n} of {} poles (unpaired complex eigenvalues)",
            m.nrows()
        )));
    }
    Ok(out)
}

/// Orthonormal basis (columns) of the null space of the moment constraints
/// `Σ r_i p_i^m = 0`, `m = 0..count`, in the real coefficient vector.
fn moment_null_space(poles: &[Pole], count: usize) -> DMatrix<f64> {
    let n: usize = poles.iter().map(Pole::width).sum();
    if count == 0 {
        return DMatrix::identity(n, n);
    }
    // rows of V as columns of Vt (n x count), each normalised
    let mut vt = DMatrix::zeros(n, count);
    for m in 0..count {
        let mut i = 0;
        for p in poles {
            match *p {
                Pole::Real(a) => {
                    vt[(i, m)] = a.powi(m as i32);
                    i += 1;
                }
                Pole::Pair(a) => {
                    let am = a.powi(m as i32);
                    vt[(i, m)] = 2.0 * am.re;
                    vt[(i + 1, m)] = -2.0 * am.im;
                    i += 2;
                }
            }
        }
        let norm = vt.column(m).norm();
        if norm > 0.0 {
            vt.column_mut(m).scale_mut(1.0 / norm);
        }
    }
    // QR of [Vt | I]: Q is n x n, its first `count` columns span range(Vt), the rest the
    // orthogonal complement = null space of V.
    let mut aug = DMatrix::zeros(n, count + n);
    aug.view_mut((0, 0), (n, count)).copy_from(&vt);
    aug.view_mut((0, count), (n, n))
        .copy_from(&DMatrix::identity(n, n));
    let q = aug.qr().q();
    q.columns(count, n - count).into_owned()
}

/// Least squares `min ||A x - b||` with columns scaled to unit norm, by SVD.
fn least_squares(mut a: DMatrix<f64>, b: &DVector<f64>) -> Result<DVector<f64>, FitError> {
    let cols = a.ncols();
    let mut scale = vec![1.0; cols];
    for (j, s) in scale.iter_mut().enumerate() {
        let nrm = a.column(j).norm();
        if nrm > 0.0 {
            *s = 1.0 / nrm;
            a.column_mut(j).scale_mut(*s);
        }
    }
    let svd = a.svd(true, true);
    let smax = svd.singular_values.max();
    let x = svd
        .solve(b, 1e-13 * smax)
        .map_err(|e| FitError::Numerical(e.to_string()))?;
    Ok(DVector::from_iterator(
        cols,
        x.iter().zip(&scale).map(|(v, s)| v * s),
    ))
}

/// Starting pole sets of the vector-fitting runs. Vector fitting is a local method: spare
/// poles started in band tend to stay there as cancelling pairs, spare poles started above the
/// band to stay there as roll-off, and which the data want varies; each start is run and the
/// best polished model kept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum StartingPoles {
    /// Pairs log-spaced across the band.
    LogInBand,
    /// Pairs linearly spaced across the band.
    LinearInBand,
    /// Pairs log-spaced from the band's geometric centre to ten times its top.
    LogAbove,
}

impl StartingPoles {
    const ALL: [StartingPoles; 3] = [
        StartingPoles::LogInBand,
        StartingPoles::LinearInBand,
        StartingPoles::LogAbove,
    ];
}

/// Starting poles (scaled, band `[w_lo, 1]`): pairs with damping 1 %, and one real pole at the
/// band's geometric centre when `N` is odd.
fn starting_poles(how: StartingPoles, n: usize, w_lo: f64) -> Vec<Pole> {
    let pairs = n / 2;
    let mut out = Vec::new();
    for i in 0..pairs {
        let frac = if pairs > 1 {
            i as f64 / (pairs - 1) as f64
        } else {
            0.5
        };
        let w = match how {
            StartingPoles::LogInBand => w_lo * (1.0 / w_lo).powf(frac),
            StartingPoles::LinearInBand => w_lo + (1.0 - w_lo) * frac,
            StartingPoles::LogAbove => w_lo.sqrt() * (10.0 / w_lo.sqrt()).powf(frac),
        };
        out.push(Pole::Pair(C64::new(-0.01 * w, w)));
    }
    if n % 2 == 1 {
        out.push(Pole::Real(-w_lo.sqrt()));
    }
    out
}

fn all_poles(poles: &[Pole]) -> Vec<C64> {
    let mut v = Vec::new();
    for p in poles {
        match *p {
            Pole::Real(a) => v.push(C64::new(a, 0.0)),
            Pole::Pair(a) => {
                v.push(a);
                v.push(a.conj());
            }
        }
    }
    v
}

/// Frequency data in scaled form, shared by the steps of a fit.
struct Data<'a> {
    s: Vec<C64>,
    h: &'a [C64],
    weight: &'a [f64],
    constraints: usize,
    /// smallest |Re| of poles and complex zeros (scaled)
    min_re: f64,
}

impl Data<'_> {
    /// Constrained weighted least-squares residues for fixed poles: the real coefficient vector
    /// `c` (numerator degree `<= M`) and the weighted squared error `Σ w² |f - h|²`.
    fn residues(&self, poles: &[Pole]) -> Result<(DVector<f64>, f64), FitError> {
        let k = self.s.len();
        let z = moment_null_space(poles, self.constraints);
        let nz = z.ncols();
        let mut a = DMatrix::zeros(2 * k, nz);
        let mut b = DVector::zeros(2 * k);
        let mut row = Vec::with_capacity(z.nrows());
        for i in 0..k {
            basis_row(poles, self.s[i], &mut row);
            let w = self.weight[i];
            for col in 0..nz {
                let mut acc = C64::new(0.0, 0.0);
                for (j, phi) in row.iter().enumerate() {
                    acc += phi * z[(j, col)];
                }
                let v = acc * w;
                a[(2 * i, col)] = v.re;
                a[(2 * i + 1, col)] = v.im;
            }
            let hv = self.h[i] * w;
            b[2 * i] = hv.re;
            b[2 * i + 1] = hv.im;
        }
        let xi = least_squares(a.clone(), &b)?;
        let r = &a * &xi - &b;
        Ok((&z * xi, r.norm_squared()))
    }

    /// One relaxed vector-fitting step: the zeros of the fitted `σ` as the next poles.
    fn relocate(&self, poles: &[Pole], relax_scale: f64) -> Result<Vec<Pole>, FitError> {
        let k = self.s.len();
        let n: usize = poles.iter().map(Pole::width).sum();
        let z = moment_null_space(poles, self.constraints);
        let nz = z.ncols();
        let cols = nz + 1 + n;
        let mut a = DMatrix::zeros(2 * k + 1, cols);
        let mut b = DVector::zeros(2 * k + 1);
        let mut sigma_sum = vec![0.0; n];
        let mut row = Vec::with_capacity(n);
        for i in 0..k {
            basis_row(poles, self.s[i], &mut row);
            let w = self.weight[i];
            // numerator p = Φ Z ξ
            for c in 0..nz {
                let mut acc = C64::new(0.0, 0.0);
                for (j, phi) in row.iter().enumerate() {
                    acc += phi * z[(j, c)];
                }
                let v = acc * w;
                a[(2 * i, c)] = v.re;
                a[(2 * i + 1, c)] = v.im;
            }
            // - h σ = - h (d̃ + Φ c̃)
            let hv = -self.h[i] * w;
            a[(2 * i, nz)] = hv.re;
            a[(2 * i + 1, nz)] = hv.im;
            for (j, phi) in row.iter().enumerate() {
                let v = hv * phi;
                a[(2 * i, nz + 1 + j)] = v.re;
                a[(2 * i + 1, nz + 1 + j)] = v.im;
                sigma_sum[j] += phi.re;
            }
        }
        // relaxation: Re Σ_k σ(s_k) = K, which excludes the trivial solution σ = 0
        let last = 2 * k;
        a[(last, nz)] = relax_scale * k as f64;
        for j in 0..n {
            a[(last, nz + 1 + j)] = relax_scale * sigma_sum[j];
        }
        b[last] = relax_scale * k as f64;
        let x = least_squares(a, &b)?;
        let mut d_tilde = x[nz];
        if d_tilde.abs() < 1e-8 {
            d_tilde = 1e-8_f64.copysign(d_tilde);
        }
        let c_tilde = x.rows(nz + 1, n).into_owned();
        let (am, bv) = realisation(poles);
        poles_from_eigenvalues(&(&am - &bv * c_tilde.transpose() / d_tilde), self.min_re)
    }
}

/// A model in factored form in scaled frequency: `k̃ prod f(s̃, z̃) / prod f(s̃, p̃)` with the
/// normalised factor `f(s̃, r) = s̃ - r` for `|r| <= 1` and `1 - s̃/r` beyond, so that far roots
/// (which act in band as constants) keep every factor near 1.
#[derive(Clone, Debug, PartialEq)]
struct Factored {
    /// real poles and pair representatives (Im > 0)
    poles: Vec<Pole>,
    /// real zeros and pair representatives
    zeros: Vec<Pole>,
    /// gain of the normalised factored form
    gain: f64,
    /// weighted squared error
    sse: f64,
}

fn factor(s: C64, r: C64) -> C64 {
    // (norm_sqr: no hypot in the innermost loop of every fit)
    if r.norm_sqr() <= 1.0 {
        s - r
    } else {
        1.0 - s / r
    }
}

/// Normalised factored shape (gain 1) at `s`.
fn shape(poles: &[Pole], zeros: &[Pole], s: C64) -> C64 {
    let product = |roots: &[Pole]| {
        let mut g = C64::new(1.0, 0.0);
        for r in roots {
            match *r {
                Pole::Real(x) => g *= factor(s, C64::new(x, 0.0)),
                Pole::Pair(x) => g *= factor(s, x) * factor(s, x.conj()),
            }
        }
        g
    };
    // one division: the normalised factors keep both products near 1
    product(zeros) / product(poles)
}

impl Data<'_> {
    /// Weighted least-squares real gain of a shape, and the weighted squared error.
    fn gain_and_sse(&self, poles: &[Pole], zeros: &[Pole]) -> (f64, f64) {
        let shapes: Vec<C64> = self.s.iter().map(|&s| shape(poles, zeros, s)).collect();
        let (mut num, mut den) = (0.0, 0.0);
        for (i, g) in shapes.iter().enumerate() {
            let w2 = self.weight[i] * self.weight[i];
            num += w2 * (g.conj() * self.h[i]).re;
            den += w2 * g.norm_sqr();
        }
        let k = if den > 0.0 { num / den } else { 0.0 };
        let sse = shapes
            .iter()
            .enumerate()
            .map(|(i, g)| (self.weight[i] * (g * k - self.h[i])).norm_sqr())
            .sum();
        (k, sse)
    }

    /// The factored model of the best residues for `poles`, if its zeros can be found.
    fn factored(&self, poles: &[Pole], m: usize) -> Option<Factored> {
        let (c, _) = self.residues(poles).ok()?;
        let zeros = zeros_of(poles, &c, m).ok()?;
        let zeros = representatives(&zeros);
        let (gain, sse) = self.gain_and_sse(poles, &zeros);
        (sse.is_finite() && gain.is_finite()).then_some(Factored {
            poles: poles.to_vec(),
            zeros,
            gain,
            sse,
        })
    }
}

/// Real roots and pair representatives of a conjugate-closed list.
fn representatives(roots: &[C64]) -> Vec<Pole> {
    roots
        .iter()
        .filter(|r| r.im >= 0.0)
        .map(|r| {
            if r.im == 0.0 {
                Pole::Real(r.re)
            } else {
                Pole::Pair(*r)
            }
        })
        .collect()
}

/// Largest root modulus (scaled) the polish lets a root reach.
const MAX_ROOT_RADIUS: f64 = 1e3;

/// Damping below which a pole pair is penalised in the polish ([`DAMPING_PENALTY`]).
pub(crate) const DAMPING_REFERENCE: f64 = 0.05;

/// Weight of the damping penalty relative to the starting misfit, for an isolated pole pair.
/// A pole far outside the band has a damping the data do not determine: without the penalty
/// the polish drifts it onto the stability boundary (an undamped spike where no data are). At
/// `1e-4` of the misfit the penalty decides only such flat directions; it moves a pole the
/// data do determine (a resonance) by far less than the data's noise.
pub(crate) const DAMPING_PENALTY: f64 = 1e-4;

/// Weight of the damping penalty for a pole pair that a zero pair overlaps (`|p - z|` below
/// `|Re p|`, blended smoothly as `exp(-(|p - z|/|Re p|)²)`) or that lies beyond the band
/// (`|p|` above 1.5-2 times its top). A pair beside a zero fits only what its narrow residual
/// feature can reach, which is noise: spare poles in an over-parameterised fit park next to a
/// zero and chase a few bins (seen near a notch, 8 % spikes). A pair beyond the band acts in
/// band through its tail, which the other roots can mimic, and left alone it settles lightly
/// damped just above Nyquist (bad in a design model). At `1e-2` of the misfit the penalty
/// outweighs fitting the noise of a few bins; an in-band resonance without a zero beside it
/// only feels [`DAMPING_PENALTY`].
pub(crate) const OVERLAP_DAMPING_PENALTY: f64 = 1e-2;

/// One root of the polish: its kind, and how its real and imaginary parts follow its
/// parameters (`θ_re`, `θ_im`).
#[derive(Clone, Copy, Debug)]
struct RootParam {
    pair: bool,
    stable: bool,
}

impl RootParam {
    /// Root and its derivatives `(d Re r/dθ_re, d Im r/dθ_im)` from parameters.
    ///
    /// Poles: `Re r = -max(e^θ, floor)`, zeros: `Re r = θ` (with `|Re r| >= floor` for pairs);
    /// `Im r = e^θ`. Every modulus is capped at [`MAX_ROOT_RADIUS`].
    fn eval(&self, t: &[f64], floor: f64) -> (C64, f64, f64) {
        let lim = MAX_ROOT_RADIUS.ln();
        let floor = if self.pair || self.stable { floor } else { 0.0 };
        let (re, dre) = if self.stable {
            let e = t[0].min(lim).exp();
            if e > floor && t[0] < lim {
                (-e, -e)
            } else {
                (-e.max(floor), 0.0)
            }
        } else {
            let x = t[0].clamp(-MAX_ROOT_RADIUS, MAX_ROOT_RADIUS);
            if x.abs() < floor {
                (floor.copysign(x), 0.0)
            } else {
                (x, if x == t[0] { 1.0 } else { 0.0 })
            }
        };
        if self.pair {
            let e = t[1].min(lim).exp();
            (C64::new(re, e), dre, if t[1] < lim { e } else { 0.0 })
        } else {
            (C64::new(re, 0.0), dre, 0.0)
        }
    }

    fn width(&self) -> usize {
        if self.pair { 2 } else { 1 }
    }
}

/// `d ln f(s, r)/dr` for the normalised factor.
fn dlog_factor(s: C64, r: C64) -> C64 {
    if r.norm_sqr() <= 1.0 {
        -1.0 / (s - r)
    } else {
        s / (r * (r - s))
    }
}

/// The parameters of a polish: one [`RootParam`] per root (poles first, then zeros), and what
/// the damping penalty needs.
struct Polish<'d, 'a> {
    data: &'d Data<'a>,
    layout: Vec<RootParam>,
    n_poles: usize,
    /// Smallest `|Re|` of poles and complex zeros.
    floor: f64,
    /// Indices of the pole pairs (one penalty row each).
    pairs: Vec<usize>,
    /// Starting misfit per pole pair.
    per_pair: f64,
    /// First Jacobian column of each root.
    col_of: Vec<usize>,
}

impl<'d, 'a> Polish<'d, 'a> {
    /// The parameterisation of `start` and its parameters `θ`.
    fn new(data: &'d Data<'a>, start: &Factored) -> (Self, Vec<f64>) {
        let mut layout = Vec::new();
        let mut theta = Vec::new();
        for (roots, stable) in [(&start.poles, true), (&start.zeros, false)] {
            for r in roots.iter() {
                let (x, pair) = match *r {
                    Pole::Real(x) => (C64::new(x, 0.0), false),
                    Pole::Pair(x) => (x, true),
                };
                layout.push(RootParam { pair, stable });
                theta.push(if stable {
                    (-x.re).max(1e-12).ln()
                } else {
                    x.re
                });
                if pair {
                    theta.push(x.im.max(1e-12).ln());
                }
            }
        }
        let n_poles = start.poles.len();
        let pairs: Vec<usize> = (0..n_poles).filter(|&j| layout[j].pair).collect();
        let per_pair = start.sse.max(1e-300) / pairs.len().max(1) as f64;
        let mut col_of = vec![0; layout.len()];
        let mut c = 0;
        for (j, rp) in layout.iter().enumerate() {
            col_of[j] = c;
            c += rp.width();
        }
        let polish = Polish {
            data,
            layout,
            n_poles,
            floor: data.min_re,
            pairs,
            per_pair,
            col_of,
        };
        (polish, theta)
    }

    /// Poles, zeros and each root's `(d Re/dθ_re, d Im/dθ_im)` at `t`.
    fn roots_of(&self, t: &[f64]) -> (Vec<Pole>, Vec<Pole>, Vec<(f64, f64)>) {
        let (mut poles, mut zeros, mut derivs) = (vec![], vec![], vec![]);
        let mut i = 0;
        for (j, rp) in self.layout.iter().enumerate() {
            let (r, dre, dim) = rp.eval(&t[i..i + rp.width()], self.floor);
            let root = if rp.pair {
                Pole::Pair(r)
            } else {
                Pole::Real(r.re)
            };
            if j < self.n_poles {
                poles.push(root);
            } else {
                zeros.push(root);
            }
            derivs.push((dre, dim));
            i += rp.width();
        }
        (poles, zeros, derivs)
    }

    /// Rows of the residual vector (and of the Jacobian, if asked for).
    fn rows(&self) -> usize {
        2 * self.data.s.len() + self.pairs.len()
    }

    /// Residuals at `t` (and the Jacobian into `jac`): the weighted misfit, then the damping
    /// penalty.
    fn evaluate(&self, t: &[f64], mut jac: Option<&mut DMatrix<f64>>) -> DVector<f64> {
        let (poles, zeros, derivs) = self.roots_of(t);
        let (gain, _) = self.data.gain_and_sse(&poles, &zeros);
        let mut r = DVector::zeros(self.rows());
        self.misfit_rows(&poles, &zeros, &derivs, gain, &mut r, jac.as_deref_mut());
        self.penalty_rows(&poles, &zeros, &derivs, &mut r, jac);
        r
    }

    /// The weighted misfit `w (G - H)` at each point (real and imaginary rows), and its
    /// Jacobian (Kaufman's: the gain held).
    fn misfit_rows(
        &self,
        poles: &[Pole],
        zeros: &[Pole],
        derivs: &[(f64, f64)],
        gain: f64,
        r: &mut DVector<f64>,
        mut jac: Option<&mut DMatrix<f64>>,
    ) {
        let (data, n_poles) = (self.data, self.n_poles);
        for i in 0..data.s.len() {
            let s = data.s[i];
            let g = shape(poles, zeros, s) * gain;
            let e = (g - data.h[i]) * data.weight[i];
            r[2 * i] = e.re;
            r[2 * i + 1] = e.im;
            if let Some(jm) = jac.as_deref_mut() {
                let wg = g * data.weight[i];
                let mut col = 0;
                for (j, rp) in self.layout.iter().enumerate() {
                    let root = if j < n_poles {
                        &poles[j]
                    } else {
                        &zeros[j - n_poles]
                    };
                    let sign = if j < n_poles { -1.0 } else { 1.0 };
                    let x = match *root {
                        Pole::Real(v) => C64::new(v, 0.0),
                        Pole::Pair(v) => v,
                    };
                    let (dre, dim) = derivs[j];
                    let (d_a, d_b) = if rp.pair {
                        let (g1, g2) = (dlog_factor(s, x), dlog_factor(s, x.conj()));
                        (g1 + g2, C64::new(0.0, 1.0) * (g1 - g2))
                    } else {
                        (dlog_factor(s, x), C64::new(0.0, 0.0))
                    };
                    let v = wg * d_a * (sign * dre);
                    jm[(2 * i, col)] = v.re;
                    jm[(2 * i + 1, col)] = v.im;
                    col += 1;
                    if rp.pair {
                        let v = wg * d_b * (sign * dim);
                        jm[(2 * i, col)] = v.re;
                        jm[(2 * i + 1, col)] = v.im;
                        col += 1;
                    }
                }
            }
        }
    }

    /// The damping penalty on pole pairs below [`DAMPING_REFERENCE`] (heavier beside a zero
    /// pair or beyond the band), and its Jacobian.
    fn penalty_rows(
        &self,
        poles: &[Pole],
        zeros: &[Pole],
        derivs: &[(f64, f64)],
        r: &mut DVector<f64>,
        mut jac: Option<&mut DMatrix<f64>>,
    ) {
        let (k, col_of) = (self.data.s.len(), &self.col_of);
        for (q, &j) in self.pairs.iter().enumerate() {
            let Pole::Pair(x) = poles[j] else { continue };
            let zeta = -x.re / x.norm();
            let row = 2 * k + q;
            // overlap with the nearest zero pair (the weight's own slope is left out of the
            // Jacobian: it only steers the iteration)
            let overlap = zeros
                .iter()
                .filter_map(|z| match *z {
                    Pole::Pair(y) => Some((y - x).norm() / x.re.abs()),
                    Pole::Real(_) => None,
                })
                .fold(f64::INFINITY, f64::min);
            // beyond the band (scaled |p| from 1.5 to 2 and up) the damping is as weakly
            // determined as beside a zero
            let beyond = ((x.norm() - 1.5) / 0.5).clamp(0.0, 1.0);
            let eps = (self.per_pair
                * (DAMPING_PENALTY
                    + OVERLAP_DAMPING_PENALTY * ((-overlap * overlap).exp() + beyond).min(1.0)))
            .sqrt();
            if zeta < DAMPING_REFERENCE {
                r[row] = eps * (DAMPING_REFERENCE / zeta).ln();
                if let Some(jm) = jac.as_deref_mut() {
                    let (dre, dim) = derivs[j];
                    let f = 1.0 - zeta * zeta;
                    // d ln ζ/dθ_re = (1 - ζ²) (if Re follows θ), d ln ζ/dθ_im = -(1 - ζ²)
                    let on_re = if dre != 0.0 { 1.0 } else { 0.0 };
                    let on_im = if dim != 0.0 { 1.0 } else { 0.0 };
                    jm[(row, col_of[j])] = -eps * f * on_re;
                    jm[(row, col_of[j] + 1)] = eps * f * on_im;
                }
            } else if let Some(jm) = jac.as_deref_mut() {
                jm[(row, col_of[j])] = 0.0;
                jm[(row, col_of[j] + 1)] = 0.0;
            }
        }
    }
}

/// Levenberg-Marquardt on all roots of the factored model (the gain eliminated by least
/// squares, Kaufman's Jacobian), with the damping penalty: minimises the true weighted error
/// `Σ w² |G - H|²` locally, poles stable by construction.
fn polish(data: &Data, start: &Factored, iterations: usize) -> Factored {
    let (pol, mut theta) = Polish::new(data, start);
    let p = theta.len();
    let mut jac = DMatrix::zeros(pol.rows(), p);
    let mut r = pol.evaluate(&theta, Some(&mut jac));
    let mut cost = r.norm_squared();
    let mut mu = 1e-3;
    for _ in 0..iterations {
        let jtj = jac.transpose() * &jac;
        let jtr = jac.transpose() * &r;
        let mut improved = false;
        for _ in 0..12 {
            let mut lhs = jtj.clone();
            for d in 0..p {
                lhs[(d, d)] += mu * jtj[(d, d)].max(1e-300) + 1e-300;
            }
            let Some(step) = lhs.lu().solve(&(-&jtr)) else {
                mu *= 10.0;
                continue;
            };
            let cand: Vec<f64> = theta.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
            let rc = pol.evaluate(&cand, None);
            let cc = rc.norm_squared();
            if cc.is_finite() && cc < cost {
                improved = (cost - cc) > 1e-10 * cost;
                theta = cand;
                cost = cc;
                mu = (mu / 3.0).max(1e-15);
                r = pol.evaluate(&theta, Some(&mut jac));
                break;
            }
            mu *= 10.0;
        }
        if !improved {
            break;
        }
    }
    let (poles, zeros, _) = pol.roots_of(&theta);
    let (gain, sse) = data.gain_and_sse(&poles, &zeros);
    Factored {
        poles,
        zeros,
        gain,
        sse,
    }
}

/// Fit `N` poles and `M` zeros to `h` at angular frequencies `omega` (rad/s, > 0) with weights
/// `weight` (>= 0, the least-squares weights of `|G - H|`).
///
/// Vector-fitting iterations relocate the poles; each iterate's constrained residue fit is
/// factored, and the factored model with the smallest weighted error is kept (the relocation
/// is a linearisation and need not decrease the true error). It is then polished by
/// Levenberg-Marquardt on all its roots, which minimises the true weighted error
/// `Σ w² |G - H|²` locally, with the poles kept stable.
pub fn fit(
    omega: &[f64],
    h: &[C64],
    weight: &[f64],
    settings: VectorFitSettings,
) -> Result<VectorFit, FitError> {
    let (n, m) = (settings.poles, settings.zeros);
    if n == 0 || m >= n {
        return Err(FitError::Input(format!(
            "need 0 <= zeros < poles, got {m} zeros and {n} poles"
        )));
    }
    let (data, ws) = scaled_data(omega, h, weight, settings)?;
    let w_lo = omega.iter().cloned().fold(f64::INFINITY, f64::min) / ws;
    let k = omega.len();
    // the pole relocation runs on every q-th point (at most VF_POINTS), the polish on all
    let q = k.div_ceil(VF_POINTS);
    let (sub_h, sub_w): (Vec<C64>, Vec<f64>) = (0..k).step_by(q).map(|i| (h[i], weight[i])).unzip();
    let sub = Data {
        s: (0..k).step_by(q).map(|i| data.s[i]).collect(),
        h: &sub_h,
        weight: &sub_w,
        ..data
    };
    // ||w h|| / K: scale of the relaxation row (as in vectfit3)
    let relax_scale = sub_h
        .iter()
        .zip(&sub_w)
        .map(|(v, w)| (v * w).norm_sqr())
        .sum::<f64>()
        .sqrt()
        / sub_h.len() as f64;

    // one vector-fitting run and polish (on the decimated points) per starting pole set; the
    // best is polished again on all points
    let runs: Vec<Result<(Factored, usize), FitError>> = StartingPoles::ALL
        .par_iter()
        .map(|&how| {
            let start = starting_poles(how, n, w_lo);
            relocate_and_polish(&sub, start, settings, relax_scale)
        })
        .collect();
    let (start, iterations) = best_run(runs)?;
    let fin = polished(&data, start);
    Ok(unscaled(&fin, ws, n, m, iterations))
}

/// One vector-fitting run from `start` on `sub`: the pole relocations (until they settle or
/// for the iterations of `settings`), the factored iterate of least error, polished; and the
/// iterations run.
fn relocate_and_polish(
    sub: &Data,
    start: Vec<Pole>,
    settings: VectorFitSettings,
    relax_scale: f64,
) -> Result<(Factored, usize), FitError> {
    let m = settings.zeros;
    let mut poles = start;
    let mut best: Option<Factored> = None;
    let mut iterations = 0;
    for _ in 0..settings.iterations {
        iterations += 1;
        let next = sub.relocate(&poles, relax_scale)?;
        let change = pole_change(&poles, &next);
        poles = next;
        if let Some(c) = sub.factored(&poles, m) {
            if best.as_ref().is_none_or(|b| c.sse < b.sse) {
                best = Some(c);
            }
        }
        if change < 1e-10 {
            break;
        }
    }
    let start = best.ok_or_else(|| {
        FitError::Numerical("no iterate gave a model with the requested zeros".into())
    })?;
    Ok((polished(sub, start), iterations))
}

/// The run of least error (the first of equals), or the last failure if every run failed.
fn best_run(runs: Vec<Result<(Factored, usize), FitError>>) -> Result<(Factored, usize), FitError> {
    let mut winner: Option<(Factored, usize)> = None;
    let mut failure = None;
    for r in runs {
        match r {
            Ok(c) => {
                if winner.as_ref().is_none_or(|b| c.0.sse < b.0.sse) {
                    winner = Some(c);
                }
            }
            Err(e) => failure = Some(e),
        }
    }
    match (winner, failure) {
        (Some(f), _) => Ok(f),
        (None, Some(e)) => Err(e),
        (None, None) => unreachable!("at least one start"),
    }
}

/// Check the data of a fit and put it in scaled frequency (`s/ω_s`, `ω_s` the top of the band).
fn scaled_data<'a>(
    omega: &[f64],
    h: &'a [C64],
    weight: &'a [f64],
    settings: VectorFitSettings,
) -> Result<(Data<'a>, f64), FitError> {
    let (n, m) = (settings.poles, settings.zeros);
    if n == 0 || m >= n {
        return Err(FitError::Input(format!(
            "need 0 <= zeros < poles, got {m} zeros and {n} poles"
        )));
    }
    let k = omega.len();
    if h.len() != k || weight.len() != k {
        return Err(FitError::Input("data lengths differ".into()));
    }
    if k < 2 * n + 2 {
        return Err(FitError::Input(format!(
            "{k} frequency points cannot determine {n} poles (need at least {})",
            2 * n + 2
        )));
    }
    if omega.iter().any(|w| !(w.is_finite() && *w > 0.0))
        || h.iter().any(|v| !(v.re.is_finite() && v.im.is_finite()))
        || weight.iter().any(|w| !(w.is_finite() && *w >= 0.0))
    {
        return Err(FitError::Input("non-finite or non-positive data".into()));
    }
    let ws = omega.iter().cloned().fold(0.0, f64::max);
    let data = Data {
        s: omega.iter().map(|w| C64::new(0.0, w / ws)).collect(),
        h,
        weight,
        constraints: n - m - 1,
        // at least 1e-9 of the band's top: never on the imaginary axis
        min_re: (settings.min_real_part / ws).max(1e-9),
    };
    Ok((data, ws))
}

/// Polish a model (`poles`, `zeros` in rad/s, conjugates listed; e.g. a fit on fewer points)
/// on this data by Levenberg-Marquardt on all its roots, as the last step of [`fit`] does.
///
/// # Errors
/// The data are unusable (see [`fit`]) or the roots do not match the orders of `settings`.
pub(crate) fn refine(
    omega: &[f64],
    h: &[C64],
    weight: &[f64],
    settings: VectorFitSettings,
    poles: &[C64],
    zeros: &[C64],
) -> Result<VectorFit, FitError> {
    let (n, m) = (settings.poles, settings.zeros);
    if poles.len() != n || zeros.len() != m {
        return Err(FitError::Input(format!(
            "a start of {} poles and {} zeros for a fit of {n} and {m}",
            poles.len(),
            zeros.len()
        )));
    }
    let (data, ws) = scaled_data(omega, h, weight, settings)?;
    let scale = |v: &[C64]| -> Vec<C64> { v.iter().map(|r| r / ws).collect() };
    let start = Factored {
        poles: representatives(&scale(poles)),
        zeros: representatives(&scale(zeros)),
        gain: 0.0,
        sse: f64::INFINITY,
    };
    let fin = polished(&data, start);
    Ok(unscaled(&fin, ws, n, m, 0))
}

/// A factored model in scaled frequency back to `G(s) = k prod(s - z)/prod(s - p)` in rad/s.
fn unscaled(fin: &Factored, ws: f64, n: usize, m: usize, iterations: usize) -> VectorFit {
    // back to G(s) = k prod(s - z)/prod(s - p), s in rad/s: a far real root's factor is
    // 1 - s/r = (s - r)(-1/r), a far pair's (s - r)(s - r̄)/|r|²
    let expand = |roots: &[Pole]| -> (Vec<C64>, f64) {
        let (mut out, mut mult) = (Vec::new(), 1.0);
        for r in roots {
            match *r {
                Pole::Real(x) => {
                    if x.abs() > 1.0 {
                        mult *= -1.0 / x;
                    }
                    out.push(C64::new(x * ws, 0.0));
                }
                Pole::Pair(x) => {
                    if x.norm() > 1.0 {
                        mult /= x.norm_sqr();
                    }
                    // a pair the polish has pressed onto the real axis is a double real root
                    let x = if x.im <= 1e-9 * x.norm() {
                        C64::new(x.re, 0.0)
                    } else {
                        x
                    };
                    out.push(x * ws);
                    out.push(x.conj() * ws);
                }
            }
        }
        (out, mult)
    };
    let (zeros, mz) = expand(&fin.zeros);
    let (poles_out, mp) = expand(&fin.poles);
    VectorFit {
        omega_scale: ws,
        poles: poles_out,
        zeros,
        gain: fin.gain * mz / mp * ws.powi((n - m) as i32),
        iterations,
        weighted_sse: fin.sse,
    }
}

/// The polish of `start` on `data`, or `start` itself (its gain and error on `data`) if the
/// polish did not help: the polish also carries the damping penalty, so its misfit may exceed
/// the start's by a fraction of [`DAMPING_PENALTY`].
fn polished(data: &Data, start: Factored) -> Factored {
    let (gain, sse) = data.gain_and_sse(&start.poles, &start.zeros);
    let start = Factored { gain, sse, ..start };
    let fin = polish(data, &start, POLISH_ITERATIONS);
    if fin.sse <= start.sse * 1.01 {
        fin
    } else {
        start
    }
}

/// Most frequency points the relocations and the first polish use (evenly decimated); the
/// final polish uses all.
pub(crate) const VF_POINTS: usize = 3000;

/// Levenberg-Marquardt iterations of the final polish (at most).
pub(crate) const POLISH_ITERATIONS: usize = 60;

/// Largest relative move of a pole between iterations (poles matched by nearest distance).
fn pole_change(old: &[Pole], new: &[Pole]) -> f64 {
    let (a, b) = (all_poles(old), all_poles(new));
    let mut worst: f64 = 0.0;
    for p in &b {
        let d = a
            .iter()
            .map(|q| (p - q).norm())
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(d / p.norm().max(1e-12));
    }
    worst
}

/// Zeros of `f(s) = Σ r_i/(s - p_i)` (numerator degree `m` by construction), scaled frequency.
///
/// With `λ = 1/(s - σ0)`, `σ0 = 1` (right of every pole, left-half-plane poles are at least 1
/// away), `f = f(σ0) + Σ ρ_i/(λ - b_i)` with `b_i = 1/(p_i - σ0)` (`|b_i| <= 1`) and
/// `ρ_i = -r_i b_i²`: a proper sum whose zeros are the eigenvalues of the bounded matrix
/// `diag(b) - ρ 1ᵀ / f(σ0)` (real block form). The `N - m` zeros at `s = ∞` map to `λ = 0`; the
/// `m` eigenvalues of largest modulus are the finite zeros `s = σ0 + 1/λ`, then polished by
/// Newton steps on the partial-fraction form.
fn zeros_of(poles: &[Pole], c: &DVector<f64>, m: usize) -> Result<Vec<C64>, FitError> {
    if m == 0 {
        return Ok(vec![]);
    }
    let sigma0 = 1.0;
    let f = PartialFractions::new(poles, c);
    let d = f.eval(C64::new(sigma0, 0.0)).0.re;
    if !(d.is_finite() && d != 0.0) {
        return Err(FitError::Numerical(
            "zero of the model on the real axis at the shift".into(),
        ));
    }
    let (tp, tc) = shifted_inverse(poles, c, sigma0);
    let (a, bv) = realisation(&tp);
    let cv = DVector::from_vec(tc);
    let zmat = &a - &bv * cv.transpose() / d;
    let eig = zmat.complex_eigenvalues();
    let picked = largest_units(eig.iter().copied(), m)?;
    let mut out = Vec::with_capacity(m);
    for l in picked {
        if l.norm() == 0.0 {
            return Err(FitError::Numerical(
                "a requested zero is at infinity".into(),
            ));
        }
        let real = l.im == 0.0;
        let z0 = C64::new(sigma0, 0.0) + 1.0 / l;
        let z = f.newton(if real { C64::new(z0.re, 0.0) } else { z0 }, real);
        if real {
            out.push(z);
        } else {
            let zz = C64::new(z.re, z.im.abs());
            out.push(zz);
            out.push(zz.conj());
        }
    }
    Ok(out)
}

/// `f(s) = Σ r_i/(s - p_i)` over all poles (conjugates listed).
struct PartialFractions {
    poles: Vec<C64>,
    residues: Vec<C64>,
}

impl PartialFractions {
    /// The sum of the real basis of `poles` with coefficients `c`.
    fn new(poles: &[Pole], c: &DVector<f64>) -> Self {
        let pf_poles = all_poles(poles);
        let mut residues = Vec::with_capacity(pf_poles.len());
        let mut i = 0;
        for p in poles {
            match *p {
                Pole::Real(_) => {
                    residues.push(C64::new(c[i], 0.0));
                    i += 1;
                }
                Pole::Pair(_) => {
                    let rr = C64::new(c[i], c[i + 1]);
                    residues.push(rr);
                    residues.push(rr.conj());
                    i += 2;
                }
            }
        }
        PartialFractions {
            poles: pf_poles,
            residues,
        }
    }

    /// `f(x)` and `f'(x)`.
    fn eval(&self, x: C64) -> (C64, C64) {
        let (mut v, mut dv) = (C64::new(0.0, 0.0), C64::new(0.0, 0.0));
        for (p, rr) in self.poles.iter().zip(&self.residues) {
            let inv = 1.0 / (x - p);
            v += rr * inv;
            dv -= rr * inv * inv;
        }
        (v, dv)
    }

    /// Up to 8 Newton steps from `z` that decrease `|f|` (on the real axis if `real`).
    fn newton(&self, mut z: C64, real: bool) -> C64 {
        let mut fz = self.eval(z).0.norm();
        for _ in 0..8 {
            let (v, dv) = self.eval(z);
            if dv.norm() == 0.0 {
                break;
            }
            let mut cand = z - v / dv;
            if real {
                cand.im = 0.0;
            }
            let fc = self.eval(cand).0.norm();
            if !(fc < fz && cand.re.is_finite() && cand.im.is_finite()) {
                break;
            }
            z = cand;
            fz = fc;
        }
        z
    }
}

/// The real block form of `diag(b)` and of the residues `ρ` in the variable
/// `λ = 1/(s - σ0)`: `b_i = 1/(p_i - σ0)`, `ρ_i = -r_i b_i²`, pairs by their `Im > 0`
/// representative.
fn shifted_inverse(poles: &[Pole], c: &DVector<f64>, sigma0: f64) -> (Vec<Pole>, Vec<f64>) {
    let mut tp = Vec::with_capacity(poles.len());
    let mut tc = Vec::with_capacity(c.len());
    let mut i = 0;
    for p in poles {
        match *p {
            Pole::Real(a) => {
                let b = 1.0 / (a - sigma0);
                tp.push(Pole::Real(b));
                tc.push(-c[i] * b * b);
                i += 1;
            }
            Pole::Pair(a) => {
                let b = 1.0 / (a - sigma0);
                let rho = -C64::new(c[i], c[i + 1]) * b * b;
                // keep the representative with Im > 0 (b = 1/(a - σ0) has Im < 0 for Im a > 0)
                if b.im > 0.0 {
                    tp.push(Pole::Pair(b));
                    tc.push(rho.re);
                    tc.push(rho.im);
                } else {
                    tp.push(Pole::Pair(b.conj()));
                    tc.push(rho.re);
                    tc.push(-rho.im);
                }
                i += 2;
            }
        }
    }
    (tp, tc)
}

/// Of eigenvalues (conjugate-closed), real ones and pair representatives of largest modulus
/// first, as many as make `m` roots.
fn largest_units(eig: impl Iterator<Item = C64>, m: usize) -> Result<Vec<C64>, FitError> {
    let mut units: Vec<C64> = eig.filter(|l| l.im >= 0.0).collect();
    units.sort_by(|x, y| y.norm().total_cmp(&x.norm()));
    let mut picked = Vec::with_capacity(m);
    let mut count = 0;
    for l in units {
        let w = if l.im > 0.0 { 2 } else { 1 };
        if count + w <= m {
            picked.push(l);
            count += w;
        }
        if count == m {
            break;
        }
    }
    if count != m {
        return Err(FitError::Numerical(format!("found {count} of {m} zeros")));
    }
    Ok(picked)
}
