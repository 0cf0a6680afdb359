//! The variants of a stage a tuned loop must also hold on (its gain either way, a lag at
//! Nyquist, probe modes above a twin's band), the tuned loop's figures on them, and what
//! they say of a tuned figure.

use super::{Objective, TuneSpec};
use crate::control::{LoopBuilder, Params, Setup};
use crate::error::Result;
use crate::sim::RunSpec;
use crate::stage::StageConfig;
use crate::stage::twin::{BAND_OVER_FIRST_MODE, band_short_of_first_mode};
use rayon::prelude::*;
/// Static-gain factor of the robustness variants (`x 1.25` and `/ 1.25`: 1.9 dB).
pub const ROBUST_GAIN: f64 = 1.25;

/// Where the probe modes of [`robust_variants`] sit, as multiples of the band top
/// ([`crate::stage::Mechanics::known_to_hz`]): half-octave steps from twice the band's top,
/// those below [`PROBE_NYQUIST_FRACTION`] of Nyquist. Nearer the band a lightly damped mode
/// shows in it (its flank and phase) and is fitted: stage D's 1.8 kHz mode is identified from
/// a chirp to 1.5 kHz.
pub const PROBE_MODE_FACTORS: [f64; 4] = [2.0, 2.83, 4.0, 5.66];
/// Probe modes stop below this fraction of Nyquist (a mode closer to it aliases onto the
/// band's top and is the lag variant's business).
pub const PROBE_NYQUIST_FRACTION: f64 = 0.9;
/// The probe's anti-resonance sits this fraction below its mode: a mode of small residue
/// (`(f_z/f_p)^2 = 0.81`, a 1.8 dB step), as the modes above the first are on a nearly
/// collocated stack axis (the reference stage's), a 16 dB peak at the damping of the stage's
/// least damped mode (1.5 %).
pub const PROBE_ANTIRESONANCE_RATIO: f64 = 0.9;

/// Variants of a stage a loop tuned with [`TuneSpec::hold_on_variants`] must also hold on: its
/// static gain times and over [`ROBUST_GAIN`], and an extra first-order lag at the Nyquist
/// frequency (a model's error grows above its band: the lag is 27° at half of Nyquist, a third
/// of a sample there). For a stage whose modes are known only to a frequency (a twin:
/// [`crate::stage::Mechanics::known_to_hz`]), also one variant per probe mode above it
/// ([`PROBE_MODE_FACTORS`]): a mode the chirp did not reach, with an anti-resonance
/// [`PROBE_ANTIRESONANCE_RATIO`] below it and the damping of the stage's least damped mode.
/// This is a probe, not a proof: a mode between the probes, or of a larger residue, is only
/// seen by a chirp that covers it.
///
/// # Errors
/// A variant is not a valid stage (a value of the stage at the edge of its range): the loop
/// cannot be checked on it, which is said rather than skipped.
pub fn robust_variants(stage: &StageConfig) -> Result<Vec<StageConfig>> {
    Ok(labelled_variants(stage)?
        .into_iter()
        .map(|(_, s)| s)
        .collect())
}

/// [`robust_variants`] with what each one is (`mode at 3000 Hz`, `gain x 1.25`, `gain /
/// 1.25`, `lag at Nyquist`), in the same order.
///
/// # Errors
/// As [`robust_variants`].
pub fn labelled_variants(stage: &StageConfig) -> Result<Vec<(String, StageConfig)>> {
    let mut out: Vec<(String, StageConfig)> = probe_mode_variants(stage)?
        .into_iter()
        .map(|(f, s)| (format!("mode at {f:.0} Hz"), s))
        .collect();
    for (f, what) in [
        (ROBUST_GAIN, format!("gain x {ROBUST_GAIN}")),
        (1.0 / ROBUST_GAIN, format!("gain / {ROBUST_GAIN}")),
    ] {
        let s = stage.with(&format!("the stage's variant with its {what}"), |s| {
            s.mechanics.dc_gain *= f
        })?;
        out.push((what, s));
    }
    let nyquist = 0.5 * stage.timing.sample_rate_hz;
    let s = stage.with("the stage's variant with a lag at Nyquist", |s| {
        let bw = s.amplifier.bandwidth_hz;
        // two first-order lags as one with the sum of their time constants
        s.amplifier.bandwidth_hz = 1.0 / (1.0 / bw + 1.0 / nyquist);
    })?;
    out.push(("lag at Nyquist".to_string(), s));
    Ok(out)
}

/// The probe-mode variants of [`robust_variants`] with their probe's frequency (Hz; none for
/// a stage whose file lists every mode), at [`probe_mode_frequencies_hz`].
fn probe_mode_variants(stage: &StageConfig) -> Result<Vec<(f64, StageConfig)>> {
    let zeta = stage
        .mechanics
        .modes
        .iter()
        .map(|m| m.zeta)
        .fold(f64::INFINITY, f64::min);
    probe_mode_frequencies_hz(stage)
        .into_iter()
        .map(|f| {
            let s = stage.with(
                &format!("the stage's variant with a mode at {f:.0} Hz"),
                |s| {
                    let m = &mut s.mechanics;
                    m.modes.push(crate::stage::Mode { freq_hz: f, zeta });
                    m.antiresonances.push(crate::stage::Mode {
                        freq_hz: PROBE_ANTIRESONANCE_RATIO * f,
                        zeta,
                    });
                    m.known_to_hz = None;
                },
            )?;
            Ok((f, s))
        })
        .collect()
}

/// Frequencies of the probe modes of [`robust_variants`] (Hz): [`PROBE_MODE_FACTORS`] times
/// the band top, below [`PROBE_NYQUIST_FRACTION`] of Nyquist; empty when the stage's modes
/// are all known.
pub fn probe_mode_frequencies_hz(stage: &StageConfig) -> Vec<f64> {
    let Some(top) = stage.mechanics.known_to_hz else {
        return vec![];
    };
    let limit = PROBE_NYQUIST_FRACTION * 0.5 * stage.timing.sample_rate_hz;
    PROBE_MODE_FACTORS
        .iter()
        .map(|k| k * top)
        .filter(|&f| f < limit)
        .collect()
}

/// Frequencies as `3000, 4245` (Hz, to the hertz).
pub fn hz_list(f_hz: &[f64]) -> String {
    f_hz.iter()
        .map(|f| format!("{f:.0}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// What a tuning on `stage` cannot vouch for: a stage whose modes are known only to a band
/// that stops short of [`BAND_OVER_FIRST_MODE`] times its first mode (a twin from a chirp
/// that ended near its first mode). Its figures are the model's; modes above the band, which
/// the loop's crossover region reaches, can make them worse on the hardware (on a stage with a
/// second mode at 3 times the first, a proposed controller tuned on a twin from a chirp to 1.4
/// times the first holds, but at several times the twin's MAX). `probes`: the loop was checked
/// against the probe modes ([`robust_variants`]).
pub fn model_band_warnings(stage: &StageConfig, probes: bool) -> Vec<String> {
    let (Some(top), Some(first)) = (
        stage.mechanics.known_to_hz,
        stage
            .mechanics
            .modes
            .iter()
            .map(|m| m.freq_hz)
            .reduce(f64::min),
    ) else {
        return vec![];
    };
    if !band_short_of_first_mode(top, first) {
        return vec![];
    }
    let probes_hz = if probes {
        probe_mode_frequencies_hz(stage)
    } else {
        vec![]
    };
    let checked = if probes_hz.is_empty() {
        "the loop was not checked against any mode above the band".to_string()
    } else {
        format!(
            "the loop was checked to hold with a probe mode at {} Hz",
            hz_list(&probes_hz)
        )
    };
    vec![format!(
        "band: the stage's modes are known only to {} Hz, {:.2} times its first mode ({} Hz): \
         the tuned figures are the model's, and modes above the band can make them worse on \
         the hardware ({checked}); identify from a chirp to at least {} Hz",
        crate::error::sig(top),
        top / first,
        crate::error::sig(first),
        crate::error::sig(BAND_OVER_FIRST_MODE * first)
    )]
}

/// The tuned loop on one variant of the stage.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct VariantFigure {
    /// What the variant is ([`labelled_variants`]).
    pub variant: String,
    /// The cost (mean metric over the tuning's frequencies, %); `None`: the loop does not hold.
    pub cost: Option<f64>,
}

/// A tuned cost that rises above this factor on a variant of the stage is flagged
/// ([`sensitivity_warnings`]): a PID's MAX moves by about the variants' 25 % of gain (measured
/// 1.24 at most on stages D and E), a loop on a knife edge by several times.
pub const SENSITIVITY_FACTOR: f64 = 1.5;

/// The tuned loop's figures on each of `setup.plant`'s [`labelled_variants`].
///
/// # Errors
/// As [`labelled_variants`].
pub fn variant_figures(
    spec: &TuneSpec,
    params: &Params,
    setup: Setup<'_>,
) -> Result<Vec<VariantFigure>> {
    let metric = |rms: f64, max: f64| spec.objective.pick(rms, max);
    Ok(labelled_variants(setup.plant)?
        .into_par_iter()
        .map(|(variant, v)| {
            let cost =
                LoopBuilder::for_setup(spec.controller, params, Setup { plant: &v, ..setup })
                    .build()
                    .ok()
                    .and_then(|lp| {
                        let mut sum = 0.0;
                        for &f in &spec.freqs_hz {
                            let o = lp.run(&RunSpec::triangle(&params.reference, f)).ok()?;
                            sum += metric(o.metrics.rms_pct, o.metrics.max_pct);
                        }
                        Some(sum / spec.freqs_hz.len().max(1) as f64)
                    });
            VariantFigure { variant, cost }
        })
        .collect())
}

/// What the variants say of a tuned figure: a variant on which the loop does not hold, or
/// whose cost exceeds [`SENSITIVITY_FACTOR`] times the tuned one (`objective` names the
/// metric), is a warning that the figure rests on the model being exact.
pub fn sensitivity_warnings(
    tuned_cost: f64,
    variants: &[VariantFigure],
    objective: Objective,
) -> Vec<String> {
    let lost: Vec<&str> = variants
        .iter()
        .filter(|v| v.cost.is_none())
        .map(|v| v.variant.as_str())
        .collect();
    let mut out = Vec::new();
    if !lost.is_empty() {
        out.push(format!(
            "sensitivity: the tuned loop does not hold on the stage with {}",
            lost.join(", ")
        ));
    }
    let high: Vec<String> = variants
        .iter()
        .filter_map(|v| {
            v.cost
                .filter(|c| *c > SENSITIVITY_FACTOR * tuned_cost)
                .map(|c| (v, c))
        })
        .map(|(v, c)| format!("{:.3} % with {}", c, v.variant))
        .collect();
    if !high.is_empty() {
        out.push(format!(
            "sensitivity: the tuned {} of {:.3} % becomes {}: the figure holds only as far as \
             the model does (a robust tuning over an ensemble of stages trades some of it for \
             margin)",
            objective.label(),
            tuned_cost,
            high.join(", ")
        ));
    }
    out
}
