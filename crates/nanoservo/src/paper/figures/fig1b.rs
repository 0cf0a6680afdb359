//! Fig. 1B: the stage's frequency response from the paper's chirp and the identified
//! 10th-order model, against the true plant.

use super::super::plot::{Figure, Panel, Series};
use crate::error::Result;
use crate::lti::C64;
use crate::stage::StageConfig;

/// Numbers behind Fig. 1B.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FrfSummary {
    /// Median relative error of the identified model against the true plant, 10-1500 Hz.
    pub median_rel_error_vs_truth: f64,
    /// Largest relative error against the true plant, 10-1500 Hz.
    pub max_rel_error_vs_truth: f64,
    /// First resonance of the identified model (Hz).
    pub first_mode_hz: f64,
}

/// What Fig. 1B plots.
#[derive(Clone, Debug)]
pub struct Fig1bData {
    /// Frequencies of the measured points (Hz).
    pub measured_hz: Vec<f64>,
    /// The measured FRF there.
    pub measured: Vec<C64>,
    /// Frequencies of the model and truth curves (Hz).
    pub grid_hz: Vec<f64>,
    /// The identified model's sampled response on the grid.
    pub model: Vec<C64>,
    /// The true plant's on the grid.
    pub truth: Vec<C64>,
    /// The numbers.
    pub summary: FrfSummary,
}

/// The "measured" FRF of the stage (the paper's chirp experiment on the virtual stage,
/// whole-record estimate) and the identified 10th-order model (10 poles, 4 zeros), with the
/// true plant for reference.
///
/// # Errors
/// The experiment, the estimate or the fit fails.
pub fn compute(stage: &StageConfig) -> Result<Fig1bData> {
    use crate::ident::{self, Chirp, DelaySpec, LinearSettings};
    let (record, _) = ident::run_chirp(stage, 1, &Chirp::paper())?;
    let settings = LinearSettings {
        poles: Some(10),
        zeros: Some(4),
        fmin_hz: 10.0,
        fmax_hz: 1500.0,
        delay: DelaySpec::Samples(stage.timing.computational_delay_samples),
        iterations: ident::linear_model::DEFAULT_ITERATIONS,
        estimator: ident::frf::Estimator::Auto,
    };
    let est = ident::frf::estimate(
        &record,
        settings.estimator,
        settings.fmin_hz,
        settings.fmax_hz,
        "chirp",
    )?;
    let model =
        ident::linear_model::fit_estimate(&est, record.sample_rate_hz(), &settings, "chirp")?;
    let (_, slope, _) = stage.hysteresis_slopes();
    let truth = crate::analysis::discrete_plant(stage, slope)?;
    // measured points: log-spaced picks of the estimate's bins
    let mut picks = Vec::new();
    let mut next = est.freq_hz.first().copied().unwrap_or(10.0);
    for (i, &f) in est.freq_hz.iter().enumerate() {
        if f >= next {
            picks.push(i);
            next = f * 1.004;
        }
    }
    let fm: Vec<f64> = picks.iter().map(|&i| est.freq_hz[i]).collect();
    let hm: Vec<C64> = picks.iter().map(|&i| est.h[i]).collect();
    let grid: Vec<f64> = (0..600)
        .map(|i| 10.0 * 150f64.powf(i as f64 / 599.0))
        .collect();
    let hmod: Vec<C64> = grid.iter().map(|&f| model.sampled_response_hz(f)).collect();
    let htrue: Vec<C64> = grid
        .iter()
        .map(|&f| truth.freq_response_hz(f))
        .collect::<Result<_, _>>()
        .map_err(|source| crate::error::Error::Lti {
            context: "Fig. 1B truth".into(),
            source,
        })?;
    let rel: Vec<f64> = grid
        .iter()
        .zip(&hmod)
        .zip(&htrue)
        .map(|((_, m), t)| (m - t).norm() / t.norm())
        .collect();
    let mut sorted = rel.clone();
    sorted.sort_by(f64::total_cmp);
    let first_mode_hz = model
        .zpk
        .poles()
        .iter()
        .filter(|p| {
            p.im > 0.0
                && !model
                    .zpk
                    .zeros()
                    .iter()
                    .any(|z| (z - *p).norm() < 0.15 * p.norm())
        })
        .map(|p| p.norm() / (2.0 * std::f64::consts::PI))
        .fold(f64::INFINITY, f64::min);
    let summary = FrfSummary {
        median_rel_error_vs_truth: sorted[sorted.len() / 2],
        max_rel_error_vs_truth: sorted[sorted.len() - 1],
        first_mode_hz,
    };
    Ok(Fig1bData {
        measured_hz: fm,
        measured: hm,
        grid_hz: grid,
        model: hmod,
        truth: htrue,
        summary,
    })
}

/// The figure: magnitude and phase of the measured points, the model and the truth.
pub fn figure(d: &Fig1bData) -> Figure {
    let (fm, hm, grid, hmod, htrue) = (&d.measured_hz, &d.measured, &d.grid_hz, &d.model, &d.truth);
    let db = |z: C64| 20.0 * z.norm().log10();
    let unwrap = |ph: Vec<f64>| -> Vec<f64> {
        let mut out = Vec::with_capacity(ph.len());
        let mut off = 0.0;
        for (i, &p) in ph.iter().enumerate() {
            if i > 0 {
                let d = p + off - out[i - 1];
                if d > 180.0 {
                    off -= 360.0;
                } else if d < -180.0 {
                    off += 360.0;
                }
            }
            out.push(p + off);
        }
        out
    };
    let series =
        |label: &str, x: &[f64], y: Vec<f64>, color: usize, dots: bool, width: u32| Series {
            label: label.into(),
            x: x.to_vec(),
            y,
            color,
            dots,
            marks: false,
            width,
        };
    let mag = Panel {
        title: "magnitude, amplifier input (V) to sensor (V)".into(),
        x_label: "frequency (Hz)".into(),
        y_label: "magnitude (dB)".into(),
        x_log: true,
        series: vec![
            series(
                "measured (chirp, whole-record FRF)",
                fm,
                hm.iter().map(|&z| db(z)).collect(),
                7,
                true,
                0,
            ),
            series(
                "identified model, 10 poles / 4 zeros",
                grid,
                hmod.iter().map(|&z| db(z)).collect(),
                4,
                false,
                5,
            ),
            series(
                "true plant (linearised at d - alpha1)",
                grid,
                htrue.iter().map(|&z| db(z)).collect(),
                5,
                false,
                1,
            ),
        ],
        ..Panel::default()
    };
    let phase = Panel {
        title: "phase".into(),
        x_label: "frequency (Hz)".into(),
        y_label: "phase (deg)".into(),
        x_log: true,
        series: vec![
            series(
                "measured",
                fm,
                unwrap(hm.iter().map(|z| z.arg().to_degrees()).collect()),
                7,
                true,
                0,
            ),
            series(
                "identified model",
                grid,
                unwrap(hmod.iter().map(|z| z.arg().to_degrees()).collect()),
                4,
                false,
                5,
            ),
            series(
                "true plant",
                grid,
                unwrap(htrue.iter().map(|z| z.arg().to_degrees()).collect()),
                5,
                false,
                1,
            ),
        ],
        ..Panel::default()
    };
    Figure {
        title: format!(
            "Fig. 1B - frequency response of the stage, 10-1500 Hz chirp of 0.2 V; model vs true plant: median {:.2} %, max {:.2} %",
            100.0 * d.summary.median_rel_error_vs_truth,
            100.0 * d.summary.max_rel_error_vs_truth
        ),
        panels: vec![mag, phase],
        columns: 2,
        size: (2000, 800),
    }
}
