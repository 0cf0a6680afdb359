//! Why the printed PPF+I cannot reach the paper's Table 1 figures on a stage with the paper's
//! 716 Hz mode: the derivation behind the report's paragraph, computed.
//!
//! With `u = K_I/s (r - y) + C_PPF(s) y` and a plant of static gain `G`, the loop is type 1
//! with velocity constant `K_v = K_I G / (1 - G C_PPF(0))` (the positive feedback divides by
//! `1 - G C_PPF(0)`, which must stay positive), and a triangle of frequency `f` is tracked
//! with the ramp lag `200 f / K_v` percent of its peak-to-peak range. The paper's PPF+I RMS at
//! 25 Hz asks for a `K_v`, hence a `G`; the closed loop's poles (the stage's linearised
//! dynamics scaled to that `G`, the continuous controller, no delay at all) show what that
//! `G` costs in damping; a scan over `G` shows where the printed PPF damps best.

use super::protocol::paper_cell;
use nanoservo::control::{ControllerKind, Params};
use nanoservo::error::{Error, Result};
use nanoservo::lti::{C64, Section, StateSpace};
use nanoservo::stage::StageConfig;

/// Closed-loop poles below this frequency are the controller's concern (the stage's higher
/// modes, 4.5 kHz and up, keep their own light damping whatever the loop does).
const BAND_HZ: f64 = 2000.0;

/// The numbers of the PPF+I paragraph.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub(crate) struct PpfiLimit {
    /// Triangle frequency of the cell used (Hz).
    pub(crate) freq_hz: f64,
    /// The paper's RMS there (%).
    pub(crate) paper_rms_pct: f64,
    /// The `K_v` that ramp lag needs (1/s).
    pub(crate) kv_needed_per_s: f64,
    /// The plant static gain that gives it with the printed gains (sensor V per command V).
    pub(crate) g_needed: f64,
    /// Static limit of the positive feedback, `1 / C_PPF(0)`.
    pub(crate) g_limit: f64,
    /// Frequency (Hz) and damping of the least damped closed-loop pair below [`BAND_HZ`] at
    /// `g_needed`.
    pub(crate) pair_at_needed: (f64, f64),
    /// The static gain where that least damping is largest (the printed PPF's best).
    pub(crate) g_best: f64,
    /// `K_v` there (1/s).
    pub(crate) kv_best_per_s: f64,
    /// The damping there.
    pub(crate) damping_best: f64,
    /// The static gain the paper's PID RMS at the same frequency asks for, with the printed
    /// `k_i` (its ramp lag is `200 f / (k_i G)` percent).
    pub(crate) g_pid_needed: f64,
    /// The reference stage's static gain at the nominal hysteresis slope.
    pub(crate) g_stage: f64,
    /// `K_v` of the printed PPF+I on it (1/s).
    pub(crate) kv_stage_per_s: f64,
}

/// `K_v` of the printed PPF+I on a plant of static gain `g` (`None` beyond the static limit).
fn kv(params: &Params, g: f64) -> Option<f64> {
    let c0 = ppf_dc(params);
    let margin = 1.0 - g * c0;
    (margin > 0.0).then(|| params.ppf_i.ki * g / margin)
}

fn ppf_dc(params: &Params) -> f64 {
    let (n, d) = (params.ppf_i.num3(), params.ppf_i.den3());
    n[2] / d[2]
}

/// The least damped closed-loop pair below [`BAND_HZ`] with the plant scaled to static gain
/// `g`: `(frequency Hz, damping)`; `(NaN, 1)` if there is none.
fn least_damped(params: &Params, stage: &StageConfig, g: f64) -> Result<(f64, f64)> {
    let lti = |source| Error::Lti {
        context: "PPF+I limit".into(),
        source,
    };
    let (_, slope, _) = stage.hysteresis_slopes();
    let nominal = stage.linearised(slope);
    let g0 = nominal.eval(C64::new(0.0, 0.0)).map_err(lti)?.re;
    let plant = stage.linearised(slope * g / g0);
    let integral = Section {
        num: [0.0, 0.0, params.ppf_i.ki],
        den: [0.0, 1.0, 0.0],
    }
    .realise()
    .map_err(lti)?;
    let ppf = Section {
        num: params.ppf_i.num3(),
        den: params.ppf_i.den3(),
    }
    .realise()
    .map_err(lti)?;
    // negative feedback u = -K y with K = K_I/s - C_PPF
    let k = integral.parallel(&ppf.scaled(-1.0)).map_err(lti)?;
    let a = StateSpace::negative_feedback_matrix(&plant, &k).map_err(lti)?;
    let w_band = 2.0 * std::f64::consts::PI * BAND_HZ;
    Ok(a.complex_eigenvalues()
        .iter()
        .filter(|p| p.im > 0.0 && p.norm() < w_band)
        .map(|p| (p.norm() / (2.0 * std::f64::consts::PI), -p.re / p.norm()))
        .fold((f64::NAN, 1.0), |m, v| if v.1 < m.1 { v } else { m }))
}

/// The derivation's numbers for `params` on `stage`, from the paper's PPF+I RMS at `freq_hz`.
///
/// # Errors
/// The paper prints no PPF+I cell at `freq_hz`, the printed gains need a static gain beyond
/// the positive feedback's limit, or a closed loop cannot be formed.
pub(crate) fn compute(params: &Params, stage: &StageConfig, freq_hz: f64) -> Result<PpfiLimit> {
    let (paper_rms_pct, _) = paper_cell(ControllerKind::Ppfi, freq_hz)
        .ok_or_else(|| Error::NoSolution(format!("no PPF+I cell at {freq_hz} Hz")))?;
    let kv_needed = 200.0 * freq_hz / paper_rms_pct;
    let c0 = ppf_dc(params);
    // K_v = K_I g / (1 - g c0)  =>  g = K_v / (K_I + K_v c0)
    let g_needed = kv_needed / (params.ppf_i.ki + kv_needed * c0);
    let g_limit = 1.0 / c0;
    let pair_at_needed = least_damped(params, stage, g_needed)?;
    // the best damped static gain: a scan up to just below the limit
    let mut best = (f64::NAN, -1.0);
    for i in 1..=400 {
        let g = g_limit * 0.995 * i as f64 / 400.0;
        let (_, zeta) = least_damped(params, stage, g)?;
        if zeta > best.1 {
            best = (g, zeta);
        }
    }
    let (_, slope, _) = stage.hysteresis_slopes();
    let g_stage = stage
        .linearised(slope)
        .eval(C64::new(0.0, 0.0))
        .map_err(|source| Error::Lti {
            context: "PPF+I limit".into(),
            source,
        })?
        .re;
    let g_pid_needed = paper_cell(ControllerKind::Pid, freq_hz)
        .map_or(f64::NAN, |(rms, _)| 200.0 * freq_hz / (rms * params.pid.ki));
    let nan = f64::NAN;
    Ok(PpfiLimit {
        freq_hz,
        paper_rms_pct,
        kv_needed_per_s: kv_needed,
        g_needed,
        g_limit,
        pair_at_needed,
        g_best: best.0,
        kv_best_per_s: kv(params, best.0).unwrap_or(nan),
        damping_best: best.1,
        g_pid_needed,
        g_stage,
        kv_stage_per_s: kv(params, g_stage).unwrap_or(nan),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_velocity_constant_inverts_to_the_needed_gain() {
        let params = Params::paper();
        let stage = StageConfig::reference();
        let l = compute(&params, &stage, 25.0).unwrap();
        // K_v(g_needed) is the K_v asked for, and 200 f / K_v the paper's RMS
        let back = kv(&params, l.g_needed).unwrap();
        assert!((back / l.kv_needed_per_s - 1.0).abs() < 1e-12);
        assert!((200.0 * 25.0 / back - l.paper_rms_pct).abs() < 1e-12);
        // the printed PPF's static gain is 6.32e7 / 4.855e7
        assert!((l.g_limit - 4.855e7 / 6.32e7).abs() < 1e-12);
        assert!(l.g_needed < l.g_limit && l.g_best < l.g_needed);
        assert!(l.pair_at_needed.1 < l.damping_best);
    }
}
