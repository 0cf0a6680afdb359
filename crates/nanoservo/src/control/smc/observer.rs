//! The observer of measured sensing: the all-pole model `1/A(s)` in scaled time driven by
//! the virtual control, plus an input disturbance (random walk: the lumped `Δ`) and the
//! computational-delay line; exact ZOH; steady-state Kalman gain for the sensor noise plus ADC
//! quantisation.

use super::super::param_err;
use super::design_model::{DesignSpec, lti_err};
use crate::error::{Error, Result};
use crate::lti::{C64, StateSpace, Zpk, kalman_gain, zoh};
use nalgebra::DMatrix;
use nanoservo_core::smc::observer::{Matrix, ObserverParams};

/// Observer tuning.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObserverTuning {
    /// Measurement noise standard deviation (nm): sensor noise and ADC quantisation.
    pub noise_nm: f64,
    /// Random-walk standard deviation of the disturbance per sample (nm of position-equivalent
    /// virtual control).
    pub disturbance_step_nm: f64,
    /// Process noise on each model state per sample (nm), for robustness to model error.
    pub state_step_nm: f64,
}

/// The observer's matrices (scaled time), as [`observer`] hands them to the core; the
/// sampled-loop analysis reads them too.
#[derive(Clone, Debug, PartialEq)]
pub struct ObserverMatrices {
    /// Design order `n`.
    pub order: usize,
    /// State transition (dim x dim): model states, disturbance, delay line.
    pub phi: DMatrix<f64>,
    /// Input column (virtual control `V̄`).
    pub gamma: DMatrix<f64>,
    /// Output row (position).
    pub c: DMatrix<f64>,
    /// Kalman gain (current-estimator form `z += L (y - c z)`).
    pub gain: DMatrix<f64>,
    /// `ȳ^(k) = deriv[k] z`, `k = 0..=n`.
    pub deriv: DMatrix<f64>,
    /// Equilibrium per unit input.
    pub rest_per_input: DMatrix<f64>,
    /// Equilibrium per unit disturbance.
    pub rest_per_disturbance: DMatrix<f64>,
    /// Row reading the disturbance estimate.
    pub disturbance: DMatrix<f64>,
}

/// Observer for the all-pole part of `spec` with `delay` samples of input delay.
///
/// # Errors
/// As [`observer_matrices`], or the core refuses the matrices.
pub fn observer(
    spec: &DesignSpec,
    sample_period_s: f64,
    delay: usize,
    tuning: &ObserverTuning,
) -> Result<ObserverParams> {
    let m = observer_matrices(spec, sample_period_s, delay, tuning)?;
    let flat = |m: &DMatrix<f64>| -> Vec<f64> {
        (0..m.nrows() * m.ncols())
            .map(|k| m[(k / m.ncols(), k % m.ncols())])
            .collect()
    };
    let dim = m.phi.nrows();
    let phi_f = flat(&m.phi);
    let deriv_f = flat(&m.deriv);
    ObserverParams::new(
        m.order,
        Matrix {
            rows: dim,
            cols: dim,
            data: &phi_f,
        },
        m.gamma.as_slice(),
        m.c.as_slice(),
        m.gain.as_slice(),
        Matrix {
            rows: m.order + 1,
            cols: dim,
            data: &deriv_f,
        },
        m.rest_per_input.as_slice(),
        m.rest_per_disturbance.as_slice(),
        m.disturbance.as_slice(),
    )
    .map_err(param_err("observer"))
}

/// The transition and input matrices of the observer's state `[x; δ; input line]`: the model
/// `(phi_x, gam_x)` driven by the input `delay` samples back less the disturbance `δ`.
fn augmented_transition(
    phi_x: &DMatrix<f64>,
    gam_x: &DMatrix<f64>,
    n: usize,
    delay: usize,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let line = delay.max(1);
    let dim = n + 1 + line;
    let id = n; // disturbance index
    let mut phi = DMatrix::zeros(dim, dim);
    let mut gamma = DMatrix::zeros(dim, 1);
    phi.view_mut((0, 0), (n, n)).copy_from(phi_x);
    for i in 0..n {
        phi[(i, id)] = -gam_x[(i, 0)];
        if delay > 0 {
            phi[(i, id + delay)] = gam_x[(i, 0)];
        } else {
            gamma[(i, 0)] = gam_x[(i, 0)];
        }
    }
    phi[(id, id)] = 1.0;
    gamma[(id + 1, 0)] = 1.0;
    for j in 1..line {
        phi[(id + 1 + j, id + j)] = 1.0;
    }
    (phi, gamma)
}

/// The rows `ȳ^(k) = deriv[k] z`, `k = 0..=n`, of the observer's state (input line of
/// `line` samples) for the realisation `ss` of `1/A` (order `n`).
fn derivative_rows(ss: &StateSpace, n: usize, line: usize) -> DMatrix<f64> {
    let dim = n + 1 + line;
    let id = n; // disturbance index
    // derivative rows ȳ^(k) = C Ā^k x (k < n); ȳ^(n) adds C Ā^(n-1) B̄ (V̄ - δ)
    let mut deriv = DMatrix::zeros(n + 1, dim);
    let mut row = ss.c.clone();
    for k in 0..=n {
        deriv.view_mut((k, 0), (1, n)).copy_from(&row);
        if k == n - 1 {
            let h = (&row * &ss.b)[(0, 0)];
            deriv[(n, id)] = -h;
            deriv[(n, id + line)] = h;
        }
        row = &row * &ss.a;
    }
    deriv
}

/// The observer state's equilibria per unit input and per unit disturbance.
fn equilibria(
    phi_x: &DMatrix<f64>,
    gam_x: &DMatrix<f64>,
    n: usize,
    line: usize,
) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    let dim = n + 1 + line;
    let id = n; // disturbance index
    let lhs = DMatrix::<f64>::identity(n, n) - phi_x;
    let x_in = lhs.lu().solve(gam_x).ok_or(Error::Lti {
        context: "observer equilibrium".into(),
        source: crate::lti::LtiError::Singular { what: "I - Phi" },
    })?;
    let mut rest_in = DMatrix::zeros(dim, 1);
    let mut rest_d = DMatrix::zeros(dim, 1);
    for i in 0..n {
        rest_in[(i, 0)] = x_in[(i, 0)];
        rest_d[(i, 0)] = -x_in[(i, 0)];
    }
    for j in 0..line {
        rest_in[(id + 1 + j, 0)] = 1.0;
    }
    rest_d[(id, 0)] = 1.0;
    Ok((rest_in, rest_d))
}

/// The observer's matrices for the all-pole part of `spec` with `delay` samples of input
/// delay.
///
/// # Errors
/// The model cannot be realised or discretised, or the Riccati iteration fails.
pub fn observer_matrices(
    spec: &DesignSpec,
    sample_period_s: f64,
    delay: usize,
    tuning: &ObserverTuning,
) -> Result<ObserverMatrices> {
    let ws = spec.time_scale;
    let n = spec.order;
    let poles: Vec<C64> = spec.model.poles().iter().map(|p| p / ws).collect();
    // 1/A(s̄): all-pole, unit leading Markov parameter
    let model = Zpk::new(vec![], poles, 1.0).map_err(lti_err("observer model"))?;
    let ss = model.realise().map_err(lti_err("observer model"))?;
    let d = zoh(&ss, ws * sample_period_s).map_err(lti_err("observer discretisation"))?;
    let (phi_x, gam_x) = (&d.ss.a, &d.ss.b);
    // the input line keeps at least one past input: with no delay it is not part of the
    // dynamics but gives y^(n) just before the instant, which the TDE pairs with it
    let line = delay.max(1);
    let dim = n + 1 + line;
    let id = n; // disturbance index
    let (phi, gamma) = augmented_transition(phi_x, gam_x, n, delay);
    let mut c = DMatrix::zeros(1, dim);
    c.view_mut((0, 0), (1, n)).copy_from(&ss.c);
    let deriv = derivative_rows(&ss, n, line);
    let (rest_in, rest_d) = equilibria(phi_x, gam_x, n, line)?;
    let mut dist = DMatrix::zeros(1, dim);
    dist[(0, id)] = 1.0;
    // Kalman gain, in nanometres (the gain does not depend on the unit)
    let mut q = DMatrix::zeros(dim, dim);
    for i in 0..n {
        q[(i, i)] = tuning.state_step_nm.powi(2);
    }
    q[(id, id)] = tuning.disturbance_step_nm.powi(2);
    let (_, l) =
        kalman_gain(&phi, &c, &q, tuning.noise_nm.powi(2)).map_err(lti_err("observer gain"))?;
    Ok(ObserverMatrices {
        order: n,
        phi,
        gamma,
        c,
        gain: l,
        deriv,
        rest_per_input: rest_in,
        rest_per_disturbance: rest_d,
        disturbance: dist,
    })
}
