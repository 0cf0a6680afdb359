//! Design models of the sliding-mode controllers (eq. 1), from the linearised command `v` (V,
//! after inverse-hysteresis compensation) to the position (m): the design stage's mechanics
//! (the stage itself, another stage, or a twin built from identified models), scaled by the
//! compensated gain.
//!
//! - For the paper's order 10 (ideal sensing) it is the mechanics' ten poles; for lower orders
//!   the dominant poles: pole-zero pairs that nearly cancel are dropped first, then the
//!   lowest-frequency poles are kept. The zeros among the kept poles go into `B(s)`.
//! - Time scale `ω_s`: the first mode's natural frequency.
//! - Ideal sensing simulates the design model itself as the plant ([`ideal_linear_part`]).

use super::super::param_err;
use crate::error::{Error, Result, Setting};
use crate::lti::{C64, StateSpace, Zpk};
use crate::stage::{LinearPart, StageConfig};
use nalgebra::DMatrix;
use nanoservo_core::smc::design_model::DesignModel;
use std::f64::consts::PI;

pub(super) fn lti_err(context: &str) -> impl Fn(crate::lti::LtiError) -> Error + '_ {
    move |source| Error::Lti {
        context: context.to_string(),
        source,
    }
}

/// A continuous design model `v -> y` with its order and time scale.
#[derive(Clone, Debug, PartialEq)]
pub struct DesignSpec {
    /// Design order `n` (number of poles).
    pub order: usize,
    /// The model (rad/s; v in V, y in m).
    pub model: Zpk,
    /// `ω_s` (rad/s).
    pub time_scale: f64,
}

/// The stage's compensated design model of order `n` (eq. 1): the mechanics' dominant poles
/// ([`dominant_poles`]), the zeros that belong to them ([`design_zeros`], through the `1/B(s)`
/// filter of eq. 33), from the linearised command (V) to the position (m), with the static
/// gain `g d κ` of the compensated plant (amplifier gain, the element's `d` that the inverse
/// hysteresis linearises to, the mechanics' static gain). The loop's delay is the stage's
/// (`timing.computational_delay_samples`).
pub fn stage_design(stage: &StageConfig, n: usize) -> Result<DesignSpec> {
    let d = stage
        .bouc_wen_params()
        .map_err(param_err("stage hysteresis"))?
        .d();
    // the mechanics only: the amplifier and sensor lags (40 and 50 kHz) are lumped into the
    // disturbance; poles that fast could not be cancelled by a sampled law anyway
    let chain = stage.mechanics_zpk();
    let poles = dominant_poles(&chain, n).ok_or_else(|| Error::Argument {
        setting: Setting::DesignOrder,
        value: n.to_string(),
        reason: format!("must be between 2 and {}", chain.poles().len()),
    })?;
    let zeros = design_zeros(&chain, &poles, n);
    let g0 = stage.amplifier.gain_v_per_v * d * stage.mechanics.dc_gain;
    let model = Zpk::with_dc_gain(zeros, poles, g0).map_err(lti_err("design model"))?;
    let i = stage.first_mode_index();
    Ok(DesignSpec {
        order: n,
        model,
        time_scale: 2.0 * PI * stage.mechanics.modes[i].freq_hz,
    })
}

/// The zeros of `g` that belong to the dominant poles `kept`: minimum phase (`B(s)` must be),
/// no higher than the highest kept pole (out-of-band zeros act with the out-of-band poles that
/// the disturbance lumps), not beside a pole that [`dominant_poles`] set aside as cancelled
/// (within 15 %), lowest first, fewer than `n` in all. On the reference stage at order 2 (the
/// 716 Hz mode) there are none: its zeros sit at 4.3 and 7.3 kHz, beside the modes they
/// cancel.
pub fn design_zeros(g: &Zpk, kept: &[C64], n: usize) -> Vec<C64> {
    let top = kept.iter().map(|p| p.norm()).fold(0.0, f64::max);
    let set_aside: Vec<C64> = g
        .poles()
        .iter()
        .copied()
        .filter(|p| {
            !kept
                .iter()
                .any(|k| (k - p).norm() < 1e-9 * p.norm().max(1.0))
        })
        .collect();
    let mut cand: Vec<C64> = g
        .zeros()
        .iter()
        .copied()
        .filter(|z| z.im >= 0.0 && z.re < 0.0 && z.norm() <= top)
        .filter(|z| !set_aside.iter().any(|p| (z - p).norm() < 0.15 * p.norm()))
        .collect();
    cand.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    let mut out = Vec::new();
    for z in cand {
        let width = if z.im != 0.0 { 2 } else { 1 };
        if out.len() + width >= n {
            continue;
        }
        out.push(z);
        if z.im != 0.0 {
            out.push(z.conj());
        }
    }
    out
}

/// `n` poles for an all-pole approximation of `g`: pole pairs within 15 % of a zero pair
/// nearly cancel and are set aside; the others are kept lowest frequency first (a real pole
/// counts one, a pair two). If fewer than `n` remain, each set-aside pair comes back as a
/// well-damped pair (`ζ = 0.7`) at its frequency, the all-pole stand-in for a pole-zero pair;
/// a last odd slot takes a real pole at the next such frequency.
pub fn dominant_poles(g: &Zpk, n: usize) -> Option<Vec<C64>> {
    if n < 2 || n > g.poles().len() {
        return None;
    }
    let cancelled =
        |p: &C64| p.im != 0.0 && g.zeros().iter().any(|z| (z - p).norm() < 0.15 * p.norm());
    let mut keep: Vec<C64> = g
        .poles()
        .iter()
        .copied()
        .filter(|p| p.im >= 0.0 && !cancelled(p))
        .collect();
    let mut spare: Vec<C64> = g
        .poles()
        .iter()
        .copied()
        .filter(|p| p.im > 0.0 && cancelled(p))
        .collect();
    keep.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    spare.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    let mut out = Vec::with_capacity(n);
    for p in keep {
        let width = if p.im != 0.0 { 2 } else { 1 };
        if out.len() + width > n {
            continue;
        }
        out.push(p);
        if p.im != 0.0 {
            out.push(p.conj());
        }
    }
    for p in spare {
        let w = p.norm();
        if out.len() + 2 <= n {
            out.extend(Zpk::pair(w, 0.7));
        } else if out.len() < n {
            out.push(C64::new(-w, 0.0));
        }
    }
    (out.len() == n).then_some(out)
}

/// Real coefficients `c_0..c_{n-1}` of the monic `prod (s - r_i)` (roots already scaled).
fn monic_coefficients(roots: &[C64]) -> Vec<f64> {
    let mut c = vec![C64::new(1.0, 0.0)];
    for &r in roots {
        let mut next = vec![C64::new(0.0, 0.0); c.len() + 1];
        for (i, &v) in c.iter().enumerate() {
            next[i + 1] += v;
            next[i] -= v * r;
        }
        c = next;
    }
    c.iter().take(roots.len()).map(|v| v.re).collect()
}

/// The core's design model for a spec.
pub fn core_design_model(spec: &DesignSpec, sample_period_s: f64) -> Result<DesignModel> {
    let ws = spec.time_scale;
    let poles: Vec<C64> = spec.model.poles().iter().map(|p| p / ws).collect();
    let a = monic_coefficients(&poles);
    let g0 = spec.model.eval(C64::new(0.0, 0.0)).re;
    let zeros: Vec<(f64, f64)> = spec
        .model
        .zeros()
        .iter()
        .filter(|z| z.im >= 0.0)
        .map(|z| (z.re / ws, z.im / ws))
        .collect();
    // G(0) = b0/a0 with B normalised to unit DC gain
    DesignModel::new(spec.order, ws, &a, a[0] * g0, &zeros, sample_period_s)
        .map_err(param_err("design model"))
}

/// The linear part of the ideal-sensing plant: the design model's dynamics from free stroke to
/// position (the compensated gain `g d` is the stage's own), an ideal sensor, an instantaneous
/// amplifier.
///
/// # Errors
/// The design model cannot be realised.
pub fn ideal_linear_part(stage: &StageConfig, spec: &DesignSpec) -> Result<LinearPart> {
    let mech = Zpk::with_dc_gain(
        spec.model.zeros().to_vec(),
        spec.model.poles().to_vec(),
        stage.mechanics.dc_gain,
    )
    .map_err(lti_err("ideal plant"))?;
    let ss = mech.realise().map_err(lti_err("ideal plant"))?;
    let n = ss.order();
    let mut c = DMatrix::zeros(2, n);
    c.view_mut((0, 0), (1, n)).copy_from(&ss.c);
    c.view_mut((1, 0), (1, n))
        .copy_from(&(&ss.c * stage.sensor_v_per_m()));
    Ok(LinearPart {
        mechanics: StateSpace {
            c,
            d: DMatrix::zeros(2, 1),
            ..ss
        },
        amplifier_bandwidth_hz: None,
    })
}
