//! Starting parameters for a stage other than the reference: the paper's gains belong to the
//! reference stage (716 Hz first mode, small-signal gain 0.54 V/V). For another design stage
//! they are scaled by its first mode (`r_f = f1 / 716 Hz`) and its small-signal gain
//! (`r_g = G(0) / 0.54`), so that every loop keeps its shape relative to the plant:
//!
//! - PID and notch-PID (`C(s) = kp + ki/s + kd s`, the loop gain `C G` scaled in frequency by
//!   `r_f` and in gain by `1/r_g`): `kp/r_g`, `ki r_f/r_g`, `kd/(r_f r_g)`, the derivative
//!   corner times `r_f` (below 40 % of Nyquist);
//! - PPF+I: the PPF's natural frequency times `r_f`, its static gain over `r_g`, `ki r_f/r_g`;
//! - IRC: the damping gain `k r_f/r_g`, the feedthrough `D r_g`, `ki r_f` (`kp` is V/V of the
//!   damped loop, unchanged);
//! - sliding-mode controllers: `β/r_f` (the surface's bandwidth follows the first mode) and the
//!   reaching rates `φ1`, `φ2` and the LSMC's `k_linear` times `r_f`; the design model carries
//!   the plant's gain itself.
//!
//! The loop's delay does not scale, so a scaled loop need not hold: [`crate::tune`] checks it
//! and backs the gains off until it does.

use super::Params;
use super::smc::dominant_poles;
use crate::lti::C64;
use crate::stage::StageConfig;
use std::f64::consts::PI;

/// How a design stage differs from the reference stage.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct StageScale {
    /// First dominant mode over the reference's (716 Hz).
    pub first_mode_ratio: f64,
    /// Small-signal static gain (amplifier input to sensor, centred minor loop) over the
    /// reference's.
    pub gain_ratio: f64,
}

/// The first dominant mode (Hz) of a stage's mechanics: the lowest pole pair that no zero
/// cancels.
pub fn first_mode_hz(stage: &StageConfig) -> f64 {
    let g = stage.mechanics_zpk();
    dominant_poles(&g, 2)
        .and_then(|p| p.first().copied())
        .map_or_else(
            || stage.mechanics.modes[stage.first_mode_index()].freq_hz,
            |p| p.norm() / (2.0 * PI),
        )
}

/// Small-signal static gain (amplifier input V to sensor V) on the centred minor loop.
pub fn small_signal_gain(stage: &StageConfig) -> f64 {
    stage
        .chain_zpk(stage.hysteresis_slopes().1)
        .eval(C64::new(0.0, 0.0))
        .re
}

impl StageScale {
    /// `stage` against the reference stage.
    pub fn of(stage: &StageConfig) -> Self {
        let reference = StageConfig::reference();
        Self {
            first_mode_ratio: first_mode_hz(stage) / first_mode_hz(&reference),
            gain_ratio: small_signal_gain(stage) / small_signal_gain(&reference),
        }
    }
}

/// Factor on a linear controller's gains per back-off step.
pub const GAIN_BACK_OFF: f64 = 0.7;

/// The back-off rule of a linear controller's gains, for the notes.
pub(super) fn gain_back_off_rule() -> String {
    format!("gains x {GAIN_BACK_OFF}")
}

/// A PID-form section (`kp + ki/s + kd s` with a derivative corner) scaled: `kp/r_g`,
/// `ki r_f/r_g`, `kd/(r_f r_g)`, the corner times `r_f` below 40 % of Nyquist.
pub(super) fn scale_pid_form(
    [kp, ki, kd, corner]: [&mut f64; 4],
    sc: &StageScale,
    stage: &StageConfig,
) {
    let (rf, rg) = (sc.first_mode_ratio, sc.gain_ratio);
    let corner_cap = 0.4 * 0.5 * stage.timing.sample_rate_hz;
    *kp /= rg;
    *ki *= rf / rg;
    *kd /= rf * rg;
    *corner = (*corner * rf).min(corner_cap);
}

impl Params {
    /// These parameters (the paper's, for the reference stage) scaled for `stage` (see the
    /// module docs): every controller's section by its own rule
    /// ([`ControllerSpec::scale`](super::ControllerSpec::scale)), the shared `[smc]` section
    /// once ([`super::smc::scale`]); unchanged for the reference stage itself.
    pub fn scaled_for(&self, stage: &StageConfig) -> (Params, StageScale) {
        let sc = StageScale::of(stage);
        if *stage == StageConfig::reference() {
            return (self.clone(), sc);
        }
        let mut p = self.clone();
        for kind in super::ControllerKind::ALL {
            kind.spec().scale(&mut p, &sc, stage);
        }
        super::smc::scale(&mut p.smc, sc.first_mode_ratio);
        (p, sc)
    }
}
