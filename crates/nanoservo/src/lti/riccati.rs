//! Discrete algebraic Riccati equation by the structure-preserving doubling algorithm
//! (Chu, Fan, Lin, "A structure-preserving doubling algorithm for continuous-time algebraic
//! Riccati equations", and its discrete form), used for steady-state Kalman gains.
//!
//! Solves `X = A^T X (I + G X)^-1 A + H`. The filter Riccati equation
//! `P = Φ P Φ^T - Φ P C^T (C P C^T + R)^-1 C P Φ^T + Q` is the case `A = Φ^T`,
//! `G = C^T R^-1 C`, `H = Q`.

use super::LtiError;
use nalgebra::DMatrix;

/// `X` of `X = A^T X (I + G X)^-1 A + H`, iterating until the relative change of `H_k` is below
/// `1e-14` (at most 64 doublings).
pub fn dare_doubling(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    h: &DMatrix<f64>,
) -> Result<DMatrix<f64>, LtiError> {
    let n = a.nrows();
    let (mut ak, mut gk, mut hk) = (a.clone(), g.clone(), h.clone());
    let id = DMatrix::<f64>::identity(n, n);
    for _ in 0..64 {
        let w = &id + &gk * &hk;
        let lu = w.lu();
        let w_inv_a = lu.solve(&ak).ok_or(LtiError::Singular {
            what: "I + G H in the doubling",
        })?;
        let w_inv_g = lu.solve(&gk).ok_or(LtiError::Singular {
            what: "I + G H in the doubling",
        })?;
        let h_next = &hk + ak.transpose() * &hk * &w_inv_a;
        let g_next = &gk + &ak * &w_inv_g * ak.transpose();
        let a_next = &ak * &w_inv_a;
        let change = (&h_next - &hk).norm() / h_next.norm().max(f64::MIN_POSITIVE);
        ak = a_next;
        gk = (&g_next + g_next.transpose()) * 0.5;
        hk = (&h_next + h_next.transpose()) * 0.5;
        if !hk.iter().all(|v| v.is_finite()) {
            return Err(LtiError::NonFinite {
                what: "Riccati iterate",
            });
        }
        if change < 1e-14 {
            return Ok(hk);
        }
    }
    Ok(hk)
}

/// Steady-state Kalman filter for `x+ = Φ x + w`, `y = c x + v` (`cov w = Q`, `var v = r`):
/// the a-priori covariance `P` and the current-estimator gain `L = P c^T / (c P c^T + r)`.
pub(crate) fn kalman_gain(
    phi: &DMatrix<f64>,
    c: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>), LtiError> {
    let g = c.transpose() * c / r;
    let p = dare_doubling(&phi.transpose(), &g, q)?;
    let s = (c * &p * c.transpose())[(0, 0)] + r;
    let l = &p * c.transpose() / s;
    Ok((p, l))
}
