//! Learned feedforward for periodic references: iterative learning control (ILC) and
//! repetitive control (RC), added to the command of any feedback controller.
//!
//! ```text
//!            ┌──────────── learner: f_{j+1} = Q (f_j - L e_j) ◀── e = y - y_d ───┐
//!            │                                                                   │
//! y_d ─▶ controller C (unchanged) ─▶ u_C ─▶ (+ f) ─▶ clamp ─▶ plant ─▶ y ────────┘
//! ```
//!
//! - [`Fir`]: non-causal FIR filters on stored signals (look-ahead taps: phase lead; symmetric
//!   taps: zero phase), with P-type and PD-type learning filters as special cases.
//! - [`Learner`]: one sample per call; the period (at most `CAP` samples, default
//!   [`MAX_PERIOD`] = 4096, 0.2 s at 20 kHz) is fixed at construction.
//!   [`LearnForm::Ilc`] updates trial by trial, applying `Q` and `L` circularly to the previous
//!   trial's stored feedforward and error (the update of sample `k` is computed when sample
//!   `k` of the next trial is due, so no step does more than `len(Q) + len(QL)` multiply-adds)
//!   and can freeze after a number of iterations; [`LearnForm::Rc`] is the internal model of
//!   the period, sample by sample, for references that never stop.
//! - [`Learned`]: a controller with a learner, `u = clamp(C + f)`, with the fault contract of
//!   every controller.
//!
//! Monotone convergence: with `P_cl` the closed loop's process sensitivity (from the added
//! feedforward to the measured position), the error of trial `j` evolves as
//! `E_{j+1} = Q (1 - L P_cl) E_j` at each bin of the period (plus the part `Q` cuts), so
//! `|Q (1 - L P_cl)| < 1` is the condition; the designer (`nanoservo::learn`) checks it.
//!
//! ```
//! use nanoservo_core::learn::{Fir, LearnForm, Learner, LearnerParams};
//!
//! // P-type learning with one sample of look-ahead on y_k = 2 u_{k-1}, a period of 8 samples
//! let (q, l) = (Fir::identity(), Fir::<64>::p_type(0.25, 1)?);
//! let p = LearnerParams::<64>::new(8, 0, LearnForm::Ilc { iterations: 0 }, q, &l, 10.0)?;
//! let mut learner = Learner::new(p);
//! let (mut u_prev, mut worst) = (0.0f64, 0.0f64);
//! for k in 0..8 * 40 {
//!     let r = if k % 8 < 4 { 1.0 } else { -1.0 };
//!     let e = 2.0 * u_prev - r;
//!     if k >= 8 * 39 {
//!         worst = worst.max(e.abs());
//!     }
//!     u_prev = learner.step(e);
//! }
//! assert!(worst < 1e-6, "{worst}");
//! # Ok::<(), nanoservo_core::ParamError>(())
//! ```
//!
//! Memory: `4 CAP` stored samples (two banks of feedforward and error: 128 KiB at the default
//! capacity) plus the update filter (`CAP` taps) and the Q-filter ([`MAX_Q_TAPS`] taps). Cost
//! of one step: `len(Q) + len(QL)` multiply-adds, deterministic, `libm` only.

mod fir;
mod learned;
mod learner;

pub use fir::{Fir, convolve, convolve_circular};
pub use learned::Learned;
pub use learner::{LearnForm, Learner, LearnerParams, TrialStats};

pub use crate::limits::{MAX_PERIOD, MAX_Q_TAPS};

#[cfg(test)]
mod tests;
