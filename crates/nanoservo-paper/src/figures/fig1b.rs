//! Fig. 1B: the stage's frequency response from the paper's chirp and the identified
//! 10th-order model, against the true plant.

use super::super::plot::{Figure, Legend, Line, Marker, PALETTE, Panel, Rgb, Series};
use super::unwrapped_deg;
use nanoservo::error::Result;

use nanoservo::ident::{self, Chirp, DelaySpec, FrfEstimate, IdentifiedModel, LinearSettings};
use nanoservo::lti::{C64, Discretised};
use nanoservo::stage::StageConfig;

/// Numbers behind Fig. 1B.
#[derive(Clone, Debug, serde::Serialize)]
pub(crate) struct FrfSummary {
    /// Median relative error of the identified model against the true plant, 10-1500 Hz.
    pub(crate) median_rel_error_vs_truth: f64,
    /// Largest relative error against the true plant, 10-1500 Hz.
    pub(crate) max_rel_error_vs_truth: f64,
    /// First resonance of the identified model (Hz).
    pub(crate) first_mode_hz: f64,
    /// Measured points shown.
    pub(crate) points_shown: usize,
    /// Poles and zeros of the model.
    pub(crate) poles_zeros: (usize, usize),
    /// Median of `| |model| / |measured| - 1 |` over the points shown (%).
    pub(crate) median_model_residual_pct: f64,
    /// The same for the true plant: the measurement's own scatter (%).
    pub(crate) median_truth_residual_pct: f64,
    /// Largest phase residual of the model against the points shown (deg).
    pub(crate) max_model_phase_residual_deg: f64,
}

/// What Fig. 1B plots.
#[derive(Clone, Debug)]
pub(crate) struct Fig1bData {
    /// Frequencies of the measured points shown (Hz): bins of the estimate picked evenly
    /// along the magnitude curve as drawn, so the resonance keeps its points.
    measured_hz: Vec<f64>,
    /// The measured FRF there.
    measured: Vec<C64>,
    /// The identified model's sampled response at the measured points.
    model_at_measured: Vec<C64>,
    /// The true plant's at the measured points.
    truth_at_measured: Vec<C64>,
    /// Frequencies of the model and truth curves (Hz).
    grid_hz: Vec<f64>,
    /// The identified model's sampled response on the grid.
    model: Vec<C64>,
    /// The true plant's on the grid.
    truth: Vec<C64>,
    /// The numbers.
    pub(crate) summary: FrfSummary,
}

/// The "measured" FRF of the stage (the paper's chirp experiment on the virtual stage,
/// whole-record estimate) and the identified 10th-order model (10 poles, 4 zeros), with the
/// true plant for reference.
///
/// # Errors
/// The experiment, the estimate or the fit fails.
pub(crate) fn compute(stage: &StageConfig) -> Result<Fig1bData> {
    let (est, model) = identify(stage)?;
    let (_, slope, _) = stage.hysteresis_slopes();
    let truth = nanoservo::analysis::discrete_plant(stage, slope)?;
    let picks = even_picks(&est.freq_hz, &est.h, MEASURED_POINTS);
    let fm: Vec<f64> = picks.iter().map(|&i| est.freq_hz[i]).collect();
    let hm: Vec<C64> = picks.iter().map(|&i| est.h[i]).collect();
    let model_at: Vec<C64> = fm.iter().map(|&f| model.sampled_response_hz(f)).collect();
    let truth_at = truth_response(&truth, &fm)?;
    let grid: Vec<f64> = (0..600)
        .map(|i| 10.0 * 150f64.powf(i as f64 / 599.0))
        .collect();
    let hmod: Vec<C64> = grid.iter().map(|&f| model.sampled_response_hz(f)).collect();
    let htrue = truth_response(&truth, &grid)?;
    let summary = summarise(&model, &hm, (&model_at, &truth_at), (&hmod, &htrue));
    Ok(Fig1bData {
        measured_hz: fm,
        measured: hm,
        model_at_measured: model_at,
        truth_at_measured: truth_at,
        grid_hz: grid,
        model: hmod,
        truth: htrue,
        summary,
    })
}

/// The paper's chirp run on `stage`, its whole-record FRF estimate over 10-1500 Hz, and the
/// 10-pole, 4-zero model fitted to it.
fn identify(stage: &StageConfig) -> Result<(FrfEstimate, IdentifiedModel)> {
    let (record, _) = ident::run_chirp(stage, 1, &Chirp::paper())?;
    let settings = LinearSettings {
        poles: Some(10),
        zeros: Some(4),
        fmin_hz: 10.0,
        fmax_hz: 1500.0,
        delay: DelaySpec::Samples(stage.timing.computational_delay_samples),
        iterations: ident::DEFAULT_ITERATIONS,
        estimator: ident::Estimator::Auto,
    };
    let est = ident::estimate(
        &record,
        settings.estimator,
        settings.fmin_hz,
        settings.fmax_hz,
        "chirp",
    )?;
    let model = ident::fit_estimate(&est, record.sample_rate_hz(), &settings, "chirp")?;
    Ok((est, model))
}

/// The true plant's response at `freqs_hz` (Hz).
fn truth_response(truth: &Discretised, freqs_hz: &[f64]) -> Result<Vec<C64>> {
    freqs_hz
        .iter()
        .map(|&f| truth.freq_response_hz(f))
        .collect::<Result<_, _>>()
        .map_err(|source| nanoservo::error::Error::Lti {
            context: "Fig. 1B truth".into(),
            source,
        })
}

/// Fig. 1B's numbers: the identified `model`'s errors against the true plant on the grid
/// (`on_grid`: the model's and the true plant's responses there), its first mode, and the
/// residuals against the `measured` points of the model and the true plant (`at_measured`:
/// their responses there).
fn summarise(
    model: &IdentifiedModel,
    measured: &[C64],
    at_measured: (&[C64], &[C64]),
    on_grid: (&[C64], &[C64]),
) -> FrfSummary {
    let mut rel: Vec<f64> = on_grid
        .0
        .iter()
        .zip(on_grid.1)
        .map(|(m, t)| (m - t).norm() / t.norm())
        .collect();
    rel.sort_by(f64::total_cmp);
    let median_abs = |v: Vec<f64>| {
        let mut a: Vec<f64> = v.iter().map(|x| x.abs()).collect();
        a.sort_by(f64::total_cmp);
        a.get(a.len() / 2).copied().unwrap_or(f64::NAN)
    };
    let (model_mag, model_phase) = residuals(at_measured.0, measured);
    let (truth_mag, _) = residuals(at_measured.1, measured);
    FrfSummary {
        median_rel_error_vs_truth: rel[rel.len() / 2],
        max_rel_error_vs_truth: rel[rel.len() - 1],
        first_mode_hz: first_mode_hz(model),
        points_shown: measured.len(),
        poles_zeros: (model.zpk.poles().len(), model.zpk.zeros().len()),
        median_model_residual_pct: median_abs(model_mag),
        median_truth_residual_pct: median_abs(truth_mag),
        max_model_phase_residual_deg: model_phase.iter().fold(0f64, |m, v| m.max(v.abs())),
    }
}

/// The model's lowest resonance (Hz): its slowest complex pole not nearly cancelled by a
/// zero.
fn first_mode_hz(model: &IdentifiedModel) -> f64 {
    model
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
        .fold(f64::INFINITY, f64::min)
}

/// About how many measured points the figure shows.
const MEASURED_POINTS: usize = 160;

/// Indices of about `n` bins spread evenly along the magnitude curve as drawn (log frequency
/// against dB, each normalised by its span): dense on the resonance, sparse where flat.
fn even_picks(freq_hz: &[f64], h: &[C64], n: usize) -> Vec<usize> {
    if freq_hz.is_empty() {
        return vec![];
    }
    let lf: Vec<f64> = freq_hz.iter().map(|f| f.log10()).collect();
    let db: Vec<f64> = h.iter().map(|z| 20.0 * z.norm().log10()).collect();
    let span = |v: &[f64]| {
        let (lo, hi) = v
            .iter()
            .filter(|x| x.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        (hi - lo).max(1e-12)
    };
    let (sx, sy) = (span(&lf), span(&db));
    // aspect of a panel: x spans about twice the height
    let dist = |i: usize, j: usize| (2.0 * (lf[i] - lf[j]) / sx).hypot((db[i] - db[j]) / sy);
    let total: f64 = (1..lf.len()).map(|i| dist(i - 1, i)).sum();
    let step = total / n.max(1) as f64;
    let mut picks = vec![0];
    for i in 1..lf.len() {
        let last = *picks.last().unwrap_or(&0);
        if dist(last, i) >= step && db[i].is_finite() {
            picks.push(i);
        }
    }
    picks
}

/// `100 (|a|/|b| - 1)` (%) and the phase of `a/b` (deg) per point.
fn residuals(a: &[C64], b: &[C64]) -> (Vec<f64>, Vec<f64>) {
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            (
                100.0 * (x.norm() / y.norm() - 1.0),
                (x / y).arg().to_degrees(),
            )
        })
        .unzip()
}

/// Colour of the measured points.
const MEASURED: Rgb = PALETTE[0];
/// Colour of the identified model.
const MODEL: Rgb = PALETTE[4];
/// Colour of the true plant.
const TRUTH: Rgb = PALETTE[5];

/// The figure: magnitude and phase (measured points over the model and the true plant), and
/// the residuals model minus measured (and true plant minus measured, the noise floor).
pub(crate) fn figure(d: &Fig1bData) -> Figure {
    let db = |h: &[C64]| -> Vec<f64> { h.iter().map(|z| 20.0 * z.norm().log10()).collect() };
    let curves = |y_model: Vec<f64>, y_truth: Vec<f64>, y_meas: Vec<f64>| {
        vec![
            Series::line("", d.grid_hz.clone(), y_model, MODEL).with_width(4),
            Series::line("", d.grid_hz.clone(), y_truth, TRUTH).with_line(Line::Dashed),
            Series::points(
                "",
                d.measured_hz.clone(),
                y_meas,
                MEASURED,
                Marker::OpenCircle,
            ),
        ]
    };
    let mag = Panel {
        title: "(A) magnitude, amplifier input (V) to sensor (V)".into(),
        x_label: "frequency (Hz)".into(),
        y_label: "|H| (dB)".into(),
        x_log: true,
        series: curves(db(&d.model), db(&d.truth), db(&d.measured)),
        legend: Legend::None,
        ..Panel::default()
    };
    let phase = Panel {
        title: "(B) phase".into(),
        x_label: "frequency (Hz)".into(),
        y_label: "phase (°)".into(),
        x_log: true,
        series: curves(
            unwrapped_deg(&d.model),
            unwrapped_deg(&d.truth),
            unwrapped_deg(&d.measured),
        ),
        legend: Legend::None,
        ..Panel::default()
    };
    let (mm, mp) = residuals(&d.model_at_measured, &d.measured);
    let (tm, tp) = residuals(&d.truth_at_measured, &d.measured);
    Figure {
        title: "Fig. 1B — frequency response of the stage and its identified model".into(),
        key: key(),
        panels: vec![
            mag,
            phase,
            residual_panel(
                d,
                "(C) magnitude residual vs measured",
                "|H| error (%)",
                (mm, tm),
            ),
            residual_panel(
                d,
                "(D) phase residual vs measured",
                "phase error (°)",
                (mp, tp),
            ),
        ],
        columns: 2,
        height: 1150,
    }
}

/// The figure's key: the measured points, the identified model, the true plant.
fn key() -> Vec<Series> {
    vec![
        Series::key(
            "measured (chirp, whole-record FRF)",
            MEASURED,
            Line::None,
            Marker::OpenCircle,
        ),
        Series::key(
            "identified model, 10 poles / 4 zeros",
            MODEL,
            Line::Solid,
            Marker::None,
        ),
        Series::key(
            "true plant (linearised at d − α₁)",
            TRUTH,
            Line::Dashed,
            Marker::None,
        ),
    ]
}

/// A residual panel at the measured points: `(model, true plant)` minus measured, in `unit`.
fn residual_panel(
    d: &Fig1bData,
    title: &str,
    unit: &str,
    (y_model, y_truth): (Vec<f64>, Vec<f64>),
) -> Panel {
    Panel {
        title: title.into(),
        x_label: "frequency (Hz)".into(),
        y_label: unit.into(),
        x_log: true,
        zero_line: true,
        series: vec![
            Series::line("", d.measured_hz.clone(), y_truth, TRUTH).with_line(Line::Dashed),
            Series::line("", d.measured_hz.clone(), y_model, MODEL)
                .with_width(2)
                .with_marker(Marker::Circle, 1),
        ],
        legend: Legend::None,
        ..Panel::default()
    }
}
