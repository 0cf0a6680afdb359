//! Discrete state observer giving the sliding-mode controllers their derivative estimates when
//! only the sampled position is measured ("measured sensing").
//!
//! The matrices come from the std side (`nanoservo::smc_design`): the design model `1/A(s)`
//! driven by the virtual control, augmented with an input disturbance (the lumped `Δ` of
//! eq. 11) and the computational-delay line, discretised exactly, with a steady-state Kalman
//! gain. Here it only runs: `correct` with the new sample, read derivatives, `predict` with the
//! command. Fixed-size arrays, no allocation.

use super::MAX_ORDER;
use crate::codec::{LoadError, Reader, Writer};
use crate::error::{ParamError, finite};

pub use crate::limits::MAX_OBSERVER_DIM;

/// Observer matrices (all in scaled time, see [`crate::smc::design_model`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObserverParams {
    pub(crate) dim: usize,
    pub(crate) n: usize,
    pub(crate) phi: [[f64; MAX_OBSERVER_DIM]; MAX_OBSERVER_DIM],
    pub(crate) gamma: [f64; MAX_OBSERVER_DIM],
    pub(crate) c: [f64; MAX_OBSERVER_DIM],
    pub(crate) gain: [f64; MAX_OBSERVER_DIM],
    pub(crate) deriv: [[f64; MAX_OBSERVER_DIM]; MAX_ORDER + 1],
    pub(crate) rest_per_input: [f64; MAX_OBSERVER_DIM],
    pub(crate) rest_per_disturbance: [f64; MAX_OBSERVER_DIM],
    pub(crate) disturbance: [f64; MAX_OBSERVER_DIM],
}

/// Row-major matrix view used to pass matrices in.
pub struct Matrix<'a> {
    /// rows
    pub rows: usize,
    /// columns
    pub cols: usize,
    /// `rows * cols` entries, row-major
    pub data: &'a [f64],
}

impl ObserverParams {
    /// Design order `n` whose derivatives `ȳ^(0..=n)` the observer gives.
    pub fn order(&self) -> usize {
        self.n
    }

    /// `phi` (dim x dim), `gamma` (input: virtual control V̄), `c` (output: position), `gain`
    /// (Kalman gain, current-estimator form `z += gain (y - c z)`), `deriv` ((n+1) x dim:
    /// `ȳ^(k) = deriv[k] z`, row n including the applied input and the disturbance),
    /// `rest_per_input`, `rest_per_disturbance` (equilibria per unit input and per unit
    /// disturbance), `disturbance` (row reading the disturbance estimate in V̄ units).
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::ParamError;
    /// use nanoservo_core::smc::observer::{Matrix, ObserverParams};
    ///
    /// // order 2: states y, y' and the disturbance; y'' = -y - 0.016 y' + disturbance
    /// let phi = [0.9, 0.1, 0.0, -0.1, 0.9, 0.1, 0.0, 0.0, 1.0];
    /// let deriv = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, -0.016, 1.0];
    /// let observer = |phi: &[f64], deriv: Matrix<'_>| {
    ///     let square = Matrix { rows: 3, cols: 3, data: phi };
    ///     let (gamma, c, gain) = ([0.0, 0.1, 0.0], [1.0, 0.0, 0.0], [0.5, 0.2, 0.1]);
    ///     let (rest_u, rest_d, disturbance) = ([0.5, 0.0, 0.0], [1.0, 0.0, 1.0], [0.0, 0.0, 1.0]);
    ///     ObserverParams::new(2, square, &gamma, &c, &gain, deriv, &rest_u, &rest_d, &disturbance)
    /// };
    /// let p = observer(&phi, Matrix { rows: 3, cols: 3, data: &deriv })?;
    /// assert_eq!((p.dim(), p.order()), (3, 2));
    /// // deriv needs n + 1 rows; a NaN is refused by name
    /// let short = Matrix { rows: 2, cols: 3, data: &deriv[..6] };
    /// assert!(matches!(
    ///     observer(&phi, short),
    ///     Err(ParamError::Constraint { name: "observer", .. })
    /// ));
    /// let mut bad = phi;
    /// bad[4] = f64::NAN;
    /// assert!(matches!(
    ///     observer(&bad, Matrix { rows: 3, cols: 3, data: &deriv }),
    ///     Err(ParamError::NonFinite { name: "observer.phi", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        n: usize,
        phi: Matrix<'_>,
        gamma: &[f64],
        c: &[f64],
        gain: &[f64],
        deriv: Matrix<'_>,
        rest_per_input: &[f64],
        rest_per_disturbance: &[f64],
        disturbance: &[f64],
    ) -> Result<Self, ParamError> {
        let dim = phi.rows;
        if dim == 0 || dim > MAX_OBSERVER_DIM || phi.cols != dim || phi.data.len() != dim * dim {
            return Err(ParamError::Constraint {
                name: "observer",
                requirement: "phi must be square with at most 14 states",
            });
        }
        if n > MAX_ORDER
            || deriv.rows != n + 1
            || deriv.cols != dim
            || deriv.data.len() != (n + 1) * dim
        {
            return Err(ParamError::Constraint {
                name: "observer",
                requirement: "deriv must be (n+1) x dim",
            });
        }
        for v in [
            gamma,
            c,
            gain,
            rest_per_input,
            rest_per_disturbance,
            disturbance,
        ] {
            if v.len() != dim {
                return Err(ParamError::Constraint {
                    name: "observer",
                    requirement: "vectors must have dim entries",
                });
            }
        }
        let mut p = Self {
            dim,
            n,
            phi: [[0.0; MAX_OBSERVER_DIM]; MAX_OBSERVER_DIM],
            gamma: [0.0; MAX_OBSERVER_DIM],
            c: [0.0; MAX_OBSERVER_DIM],
            gain: [0.0; MAX_OBSERVER_DIM],
            deriv: [[0.0; MAX_OBSERVER_DIM]; MAX_ORDER + 1],
            rest_per_input: [0.0; MAX_OBSERVER_DIM],
            rest_per_disturbance: [0.0; MAX_OBSERVER_DIM],
            disturbance: [0.0; MAX_OBSERVER_DIM],
        };
        for i in 0..dim {
            for j in 0..dim {
                p.phi[i][j] = finite("observer.phi", phi.data[i * dim + j])?;
            }
            p.gamma[i] = finite("observer.gamma", gamma[i])?;
            p.c[i] = finite("observer.c", c[i])?;
            p.gain[i] = finite("observer.gain", gain[i])?;
            p.rest_per_input[i] = finite("observer.rest", rest_per_input[i])?;
            p.rest_per_disturbance[i] = finite("observer.rest", rest_per_disturbance[i])?;
            p.disturbance[i] = finite("observer.disturbance", disturbance[i])?;
        }
        for k in 0..=n {
            for j in 0..dim {
                p.deriv[k][j] = finite("observer.deriv", deriv.data[k * dim + j])?;
            }
        }
        Ok(p)
    }

    /// Number of states.
    pub fn dim(&self) -> usize {
        self.dim
    }
}

/// The observer's part of the export image's SMC core under measured sensing (layout on
/// [`Kind`](crate::any_controller::Kind)).
impl ObserverParams {
    /// Writes `dim | phi [dim^2] (row-major) | gamma | c | gain [dim each]
    /// | deriv [(n+1) dim] | rest_per_input | rest_per_disturbance | disturbance [dim each]`.
    pub(crate) fn write_image(&self, w: &mut Writer<'_>) {
        w.count(self.dim);
        for row in &self.phi[..self.dim] {
            w.f64s(&row[..self.dim]);
        }
        for v in [&self.gamma, &self.c, &self.gain] {
            w.f64s(&v[..self.dim]);
        }
        for row in &self.deriv[..=self.n] {
            w.f64s(&row[..self.dim]);
        }
        for v in [
            &self.rest_per_input,
            &self.rest_per_disturbance,
            &self.disturbance,
        ] {
            w.f64s(&v[..self.dim]);
        }
    }

    /// Reads what [`ObserverParams::write_image`] writes for a design of order `n`, through
    /// [`ObserverParams::new`].
    pub(crate) fn read_image(r: &mut Reader<'_>, n: usize) -> Result<Self, LoadError> {
        let dim = r.count("observer.dim", 1, MAX_OBSERVER_DIM)?;
        let mut phi = [0.0; MAX_OBSERVER_DIM * MAX_OBSERVER_DIM];
        r.f64s("observer.phi", &mut phi[..dim * dim])?;
        let mut vectors = [[0.0; MAX_OBSERVER_DIM]; 3];
        for v in &mut vectors {
            r.f64s("observer.gamma_c_gain", &mut v[..dim])?;
        }
        let mut deriv = [0.0; (MAX_ORDER + 1) * MAX_OBSERVER_DIM];
        r.f64s("observer.deriv", &mut deriv[..(n + 1) * dim])?;
        let mut rest = [[0.0; MAX_OBSERVER_DIM]; 3];
        for v in &mut rest {
            r.f64s("observer.rest", &mut v[..dim])?;
        }
        let [gamma, c, gain] = &vectors;
        let [rest_in, rest_d, disturbance] = &rest;
        Ok(Self::new(
            n,
            Matrix {
                rows: dim,
                cols: dim,
                data: &phi[..dim * dim],
            },
            &gamma[..dim],
            &c[..dim],
            &gain[..dim],
            Matrix {
                rows: n + 1,
                cols: dim,
                data: &deriv[..(n + 1) * dim],
            },
            &rest_in[..dim],
            &rest_d[..dim],
            &disturbance[..dim],
        )?)
    }
}

/// A state vector of the observer.
pub type ObserverVector = [f64; MAX_OBSERVER_DIM];

/// Observer state; its matrices are the [`ObserverParams`] each call borrows (they are kept
/// once, in the controller's parameters).
///
/// A step is transactional: [`Observer::correct_into`] writes the measurement update into a
/// buffer of the caller's and [`Observer::predict_pending`] the time update into a spare
/// bank, which [`Observer::commit`] makes current; until then the observer is as it was. The
/// spare bank is scratch (its `Debug` shows the current estimate only).
#[derive(Clone, Copy, PartialEq)]
pub struct Observer {
    z: [ObserverVector; 2],
    cur: usize,
}

impl core::fmt::Debug for Observer {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Observer").field("z", self.state()).finish()
    }
}

impl Default for Observer {
    fn default() -> Self {
        Self::new()
    }
}

impl Observer {
    /// At zero.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::smc::observer::{Matrix, Observer, ObserverParams};
    ///
    /// // order 2: states y, y' and the disturbance; y'' = -y - 0.016 y' + disturbance
    /// let phi = [0.9, 0.1, 0.0, -0.1, 0.9, 0.1, 0.0, 0.0, 1.0];
    /// let deriv = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, -0.016, 1.0];
    /// let observer = |phi: &[f64], deriv: Matrix<'_>| {
    ///     let square = Matrix { rows: 3, cols: 3, data: phi };
    ///     let (gamma, c, gain) = ([0.0, 0.1, 0.0], [1.0, 0.0, 0.0], [0.5, 0.2, 0.1]);
    ///     let (rest_u, rest_d, disturbance) = ([0.5, 0.0, 0.0], [1.0, 0.0, 1.0], [0.0, 0.0, 1.0]);
    ///     ObserverParams::new(2, square, &gamma, &c, &gain, deriv, &rest_u, &rest_d, &disturbance)
    /// };
    /// let p = observer(&phi, Matrix { rows: 3, cols: 3, data: &deriv })?;
    /// let mut o = Observer::new();
    /// assert!(o.state().iter().all(|&v| v == 0.0));
    /// // settled at input 2 and position 3: the disturbance state takes up the mismatch
    /// // 3 - 0.5 * 2
    /// assert!(o.settle(&p, 2.0, 3.0));
    /// assert_eq!(o.state()[..3], [3.0, 0.0, 2.0]);
    /// assert_eq!(o.disturbance(&p), 2.0);
    /// # Ok::<(), nanoservo_core::ParamError>(())
    /// ```
    pub fn new() -> Self {
        Self {
            z: [[0.0; MAX_OBSERVER_DIM]; 2],
            cur: 0,
        }
    }

    /// The current estimate.
    pub fn state(&self) -> &ObserverVector {
        &self.z[self.cur]
    }

    /// Equilibrium with input `v_bar` and measured position `y`: the disturbance state takes up
    /// any static mismatch. Returns `false` (and leaves the state) if it is not finite.
    pub fn settle(&mut self, p: &ObserverParams, v_bar: f64, y: f64) -> bool {
        let dot =
            |a: &ObserverVector, b: &ObserverVector| (0..p.dim).map(|i| a[i] * b[i]).sum::<f64>();
        let y_in = dot(&p.c, &p.rest_per_input) * v_bar;
        let per_d = dot(&p.c, &p.rest_per_disturbance);
        let d = if per_d != 0.0 {
            (y - y_in) / per_d
        } else {
            0.0
        };
        let mut z = [0.0; MAX_OBSERVER_DIM];
        for i in 0..p.dim {
            z[i] = p.rest_per_input[i] * v_bar + p.rest_per_disturbance[i] * d;
        }
        if !z.iter().all(|v| v.is_finite()) {
            return false;
        }
        self.z = [z, z];
        true
    }

    /// Measurement update of the current estimate with position `y` into `out` (entries
    /// `..dim`); the observer is not changed.
    #[inline]
    pub fn correct_into(&self, p: &ObserverParams, y: f64, out: &mut ObserverVector) {
        let z = &self.z[self.cur];
        with_dim!(p.dim, correct::<D>(p, z, y, out))
    }

    /// Time update of `z` with the virtual control `v_bar` just commanded, into the spare
    /// bank; `false` if the result is not finite. [`Observer::commit`] makes it current.
    #[inline]
    pub fn predict_pending(&mut self, p: &ObserverParams, z: &ObserverVector, v_bar: f64) -> bool {
        let next = &mut self.z[1 - self.cur];
        with_dim!(p.dim, predict::<D>(p, z, v_bar, next))
    }

    /// The pending time update becomes the current estimate.
    #[inline]
    pub fn commit(&mut self) {
        self.cur = 1 - self.cur;
    }

    /// `ȳ^(k)`, `k = 0..=n`, of the estimate `z` into `out` (as many as it holds).
    #[inline]
    pub fn derivatives(p: &ObserverParams, z: &ObserverVector, out: &mut [f64]) {
        with_dim!(p.dim, derivatives::<D>(p, z, out))
    }

    /// `ȳ^(k)` of `z` predicted `steps` samples ahead with no new input (the delay line
    /// already holds the inputs that act until then); `bank` is scratch.
    #[inline]
    pub fn predicted_derivatives(
        p: &ObserverParams,
        z: &ObserverVector,
        steps: usize,
        bank: &mut [ObserverVector; 2],
        out: &mut [f64],
    ) {
        with_dim!(p.dim, predicted_derivatives::<D>(p, z, steps, bank, out))
    }

    /// Disturbance estimate in V̄ units.
    pub fn disturbance(&self, p: &ObserverParams) -> f64 {
        let z = self.state();
        (0..p.dim).map(|i| p.disturbance[i] * z[i]).sum()
    }
}

/// Calls `$f::<D>($args)` with `D` the observer dimension as a constant (1 to 14), so that the
/// kernels' loops unroll; the arithmetic is the same, term by term, for every `D`.
macro_rules! with_dim {
    ($dim:expr, $f:ident::<D>($($arg:expr),*)) => {
        match $dim {
            1 => $f::<1>($($arg),*),
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            6 => $f::<6>($($arg),*),
            7 => $f::<7>($($arg),*),
            8 => $f::<8>($($arg),*),
            9 => $f::<9>($($arg),*),
            10 => $f::<10>($($arg),*),
            11 => $f::<11>($($arg),*),
            12 => $f::<12>($($arg),*),
            13 => $f::<13>($($arg),*),
            // ObserverParams::new admits 1..=14 states only
            _ => $f::<MAX_OBSERVER_DIM>($($arg),*),
        }
    };
}
use with_dim;

/// `sum_j a_j z_j`, `j < D`, in order.
#[inline(always)]
fn dot<const D: usize>(a: &ObserverVector, z: &ObserverVector) -> f64 {
    let mut acc = 0.0;
    for j in 0..D {
        acc += a[j] * z[j];
    }
    acc
}

#[inline(always)]
fn correct<const D: usize>(
    p: &ObserverParams,
    z: &ObserverVector,
    y: f64,
    out: &mut ObserverVector,
) {
    let r = y - dot::<D>(&p.c, z);
    for i in 0..D {
        out[i] = z[i] + p.gain[i] * r;
    }
}

#[inline(always)]
fn predict<const D: usize>(
    p: &ObserverParams,
    z: &ObserverVector,
    v_bar: f64,
    next: &mut ObserverVector,
) -> bool {
    let mut check = 0.0;
    for i in 0..D {
        let mut acc = p.gamma[i] * v_bar;
        for j in 0..D {
            acc += p.phi[i][j] * z[j];
        }
        next[i] = acc;
        check += acc;
    }
    // a non-finite entry makes the sum non-finite (an overflowing sum of finite entries of
    // ~1e308 is refused too: no estimate is that large)
    check.is_finite()
}

#[inline(always)]
fn derivatives<const D: usize>(p: &ObserverParams, z: &ObserverVector, out: &mut [f64]) {
    for (o, row) in out.iter_mut().zip(&p.deriv[..=p.n]) {
        *o = dot::<D>(row, z);
    }
}

/// `next = phi z`.
#[inline(always)]
fn free_response<const D: usize>(
    p: &ObserverParams,
    z: &ObserverVector,
    next: &mut ObserverVector,
) {
    for i in 0..D {
        next[i] = dot::<D>(&p.phi[i], z);
    }
}

#[inline(always)]
fn predicted_derivatives<const D: usize>(
    p: &ObserverParams,
    z: &ObserverVector,
    steps: usize,
    bank: &mut [ObserverVector; 2],
    out: &mut [f64],
) {
    if steps == 0 {
        return derivatives::<D>(p, z, out);
    }
    free_response::<D>(p, z, &mut bank[0]);
    for s in 1..steps {
        let [a, b] = &mut *bank;
        if s % 2 == 1 {
            free_response::<D>(p, a, b);
        } else {
            free_response::<D>(p, b, a);
        }
    }
    derivatives::<D>(p, &bank[(steps - 1) % 2], out);
}
