//! Linear time-invariant models: zeros/poles/gain, second-order sections, modal sums, and
//! well-conditioned state-space realisations with exact discretisation.
//!
//! Nothing here forms a high-order polynomial in rad/s: a 10th-order stage's denominator has
//! coefficients spanning ~43 decades, and companion forms built from it lose the lightly damped
//! poles in double precision (see `tests/lti.rs` for the demonstration). Realisations are
//! cascades of second-order sections in real modal form, or block-diagonal modal sums.

mod discretise;
mod modal;
mod riccati;
mod section;
mod state_space;
mod zpk;

pub use discretise::{Discretised, FohBlocks, foh_blocks, zoh};
pub use modal::Modal;
pub use riccati::dare_doubling;
pub(crate) use riccati::kalman_gain;
pub use section::Section;
pub use state_space::StateSpace;
pub use zpk::{CANCELLATION_THRESHOLD, Zpk};

/// Complex double.
pub type C64 = num_complex::Complex<f64>;

/// Errors building or transforming LTI models.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LtiError {
    /// Complex roots must come in conjugate pairs for a real model.
    #[error("{what}: complex root {re}{im:+}j has no conjugate partner")]
    Unpaired {
        /// which root list
        what: &'static str,
        /// real part (rad/s)
        re: f64,
        /// imaginary part (rad/s)
        im: f64,
    },
    /// More zeros than poles.
    #[error("improper model: {zeros} zeros > {poles} poles")]
    Improper {
        /// zero count
        zeros: usize,
        /// pole count
        poles: usize,
    },
    /// A value is NaN or infinite.
    #[error("{what} is not finite")]
    NonFinite {
        /// what
        what: &'static str,
    },
    /// Modal expansion needs distinct poles.
    #[error("modal expansion needs distinct poles (pole {re}{im:+}j is repeated)")]
    RepeatedPole {
        /// real part
        re: f64,
        /// imaginary part
        im: f64,
    },
    /// A matrix that must be invertible is singular.
    #[error("{what} is singular")]
    Singular {
        /// what
        what: &'static str,
    },
    /// Dimensions do not agree.
    #[error("dimension mismatch: {what}")]
    Dimension {
        /// what
        what: &'static str,
    },
}

/// Relative tolerance used to pair conjugate roots.
pub(crate) const PAIR_TOL: f64 = 1e-9;

/// Split roots into real roots and one representative (positive imaginary part) per conjugate
/// pair, checking that every complex root has its partner.
pub(crate) fn split_conjugates(
    roots: &[C64],
    what: &'static str,
) -> Result<(Vec<f64>, Vec<C64>), LtiError> {
    let mut real = Vec::new();
    let mut upper = Vec::new();
    let mut lower: Vec<C64> = Vec::new();
    for &r in roots {
        if !(r.re.is_finite() && r.im.is_finite()) {
            return Err(LtiError::NonFinite { what });
        }
        let scale = r.norm().max(1e-300);
        if r.im.abs() <= PAIR_TOL * scale {
            real.push(r.re);
        } else if r.im > 0.0 {
            upper.push(r);
        } else {
            lower.push(r);
        }
    }
    for &u in &upper {
        let scale = u.norm();
        let pos = lower
            .iter()
            .position(|l| (l.conj() - u).norm() <= 1e3 * PAIR_TOL * scale)
            .ok_or(LtiError::Unpaired {
                what,
                re: u.re,
                im: u.im,
            })?;
        lower.swap_remove(pos);
    }
    if let Some(l) = lower.first() {
        return Err(LtiError::Unpaired {
            what,
            re: l.re,
            im: l.im,
        });
    }
    Ok((real, upper))
}
