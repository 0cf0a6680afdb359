//! The loop's Bode plot and sensitivity for every controller with a linear feedback `K(z)`
//! (the registry's [`ControllerSpec::feedback`](nanoservo::control::ControllerSpec::feedback)):
//! `L = K P` on the stage linearised at the nominal hysteresis slope, sampled with its delay
//! (the loop the margins are computed on), `S = 1/(1 + L)` and `T = L/(1 + L)`. Not in the
//! paper; where a control engineer looks first.

use super::super::plot::{Figure, GREY, Legend, Line, Panel, Series};
use super::{look, unwrapped_deg};
use nanoservo::analysis::{self, LoopReport};
use nanoservo::control::{ControllerKind, Params};
use nanoservo::error::{Error, Result};
use nanoservo::lti::C64;
use nanoservo::stage::StageConfig;

/// One controller's loop.
#[derive(Clone, Debug)]
pub(crate) struct LoopCurve {
    /// Controller.
    controller: ControllerKind,
    /// `L(e^{jωT})` on the grid.
    loop_gain: Vec<C64>,
    /// Margins and poles at the nominal slope.
    report: LoopReport,
    /// Peak of `|S|` on the grid (dB) and its frequency (Hz): the inverse of the shortest
    /// distance from `L` to `-1`.
    sensitivity_peak: (f64, f64),
}

/// What the loop figure plots.
#[derive(Clone, Debug)]
pub(crate) struct LoopData {
    /// Frequencies (Hz), log-spaced from 1 Hz to just below Nyquist.
    freq_hz: Vec<f64>,
    /// One curve per linear controller, in registry order.
    curves: Vec<LoopCurve>,
    /// The loop's sample rate (Hz).
    sample_rate_hz: f64,
}

/// The numbers of one loop, for the report.
#[derive(Clone, Debug, serde::Serialize)]
pub(crate) struct LoopSummary {
    /// Controller.
    pub(crate) controller: ControllerKind,
    /// Margins and poles at the nominal slope.
    pub(crate) report: LoopReport,
    /// Peak of `|S|` (dB).
    pub(crate) sensitivity_peak_db: f64,
    /// Its frequency (Hz).
    pub(crate) sensitivity_peak_hz: f64,
}

impl LoopData {
    /// The numbers behind the curves.
    pub(crate) fn summary(&self) -> Vec<LoopSummary> {
        self.curves
            .iter()
            .map(|c| LoopSummary {
                controller: c.controller,
                report: c.report,
                sensitivity_peak_db: c.sensitivity_peak.0,
                sensitivity_peak_hz: c.sensitivity_peak.1,
            })
            .collect()
    }
}

/// Points of the frequency grid: dense enough (0.3 % apart) that the phase is unwrapped
/// across a resonance of 0.8 % damping.
const POINTS: usize = 3000;

/// The loops of every registry controller with a linear feedback.
///
/// # Errors
/// A controller cannot be built for the stage or its loop cannot be evaluated.
pub(crate) fn compute(params: &Params, stage: &StageConfig) -> Result<LoopData> {
    let (_, slope, _) = stage.hysteresis_slopes();
    let plant = analysis::discrete_plant(stage, slope)?;
    let nyquist = 0.5 / plant.sample_period_s;
    let freq_hz: Vec<f64> = (0..POINTS)
        .map(|i| (0.999 * nyquist).powf(i as f64 / (POINTS - 1) as f64))
        .collect();
    let lti = |source| Error::Lti {
        context: "loop figure".into(),
        source,
    };
    let mut curves = Vec::new();
    for kind in ControllerKind::ALL {
        let Some(k) = kind.spec().feedback(params, stage)? else {
            continue;
        };
        let loop_gain = freq_hz
            .iter()
            .map(|&f| {
                let w = 2.0 * std::f64::consts::PI * f * plant.sample_period_s;
                let z = C64::new(w.cos(), w.sin());
                Ok(k.eval(z).map_err(lti)? * plant.ss.eval(z).map_err(lti)?)
            })
            .collect::<Result<Vec<C64>>>()?;
        let sensitivity_peak = loop_gain
            .iter()
            .zip(&freq_hz)
            .map(|(&l, &f)| (db(1.0 / (1.0 + l)), f))
            .fold(
                (f64::NEG_INFINITY, 0.0),
                |m, v| if v.0 > m.0 { v } else { m },
            );
        curves.push(LoopCurve {
            controller: kind,
            loop_gain,
            sensitivity_peak,
            report: analysis::analyse_plant(&plant, &k, slope)?,
        });
    }
    Ok(LoopData {
        freq_hz,
        curves,
        sample_rate_hz: 1.0 / plant.sample_period_s,
    })
}

fn db(z: C64) -> f64 {
    20.0 * z.norm().log10()
}

/// The margins as a key entry: "PID: GM 3.7 dB at 1.65 kHz, PM 10° at 1.26 kHz".
fn margins_label(c: &LoopCurve) -> String {
    let r = &c.report;
    let hz = |f: f64| {
        if f >= 1000.0 {
            format!("{:.2} kHz", f / 1000.0)
        } else {
            format!("{f:.0} Hz")
        }
    };
    let gm = match (r.gain_margin_db, r.gain_margin_hz) {
        (Some(m), Some(f)) => format!("GM {m:.1} dB at {}", hz(f)),
        _ => "no GM".into(),
    };
    let pm = match (r.phase_margin_deg, r.phase_margin_hz) {
        (Some(m), Some(f)) => format!("PM {m:.0}° at {}", hz(f)),
        _ => "no PM".into(),
    };
    format!("{}: {gm}, {pm}", c.controller.label())
}

/// The phase of `l` in degrees, unwrapped along the grid and shifted so the lowest frequency
/// lies in (−360°, 0°].
fn phase_deg(l: &[C64]) -> Vec<f64> {
    let out = unwrapped_deg(l);
    let shift = out.first().map_or(0.0, |p0| -360.0 * (p0 / 360.0).ceil());
    out.iter().map(|p| p + shift).collect()
}

/// The figure: (A) `|L|`, (B) the phase of `L` with −180° marked, (C) `|S|`, (D) `|T|`.
pub(crate) fn figure(d: &LoopData) -> Figure {
    let f = &d.freq_hz;
    let panel = |title: &str, y: &str| Panel {
        title: title.into(),
        x_label: "frequency (Hz)".into(),
        y_label: y.into(),
        x_log: true,
        zero_line: true,
        legend: Legend::None,
        ..Panel::default()
    };
    let mut mag = panel("(A) loop gain |L| = |K P|", "|L| (dB)");
    let mut ph = panel("(B) phase of L (−180° dotted)", "phase (°)");
    let mut s = panel("(C) sensitivity |S| = |1/(1 + L)|", "|S| (dB)");
    let mut t = panel(
        "(D) complementary sensitivity |T| = |L/(1 + L)|",
        "|T| (dB)",
    );
    ph.zero_line = false;
    let mut key = Vec::new();
    let n = d.curves.len();
    for (i, c) in d.curves.iter().enumerate() {
        let (color, marker) = look(c.controller);
        // markers on a few points tell coinciding curves apart
        let every = POINTS / 16;
        let line = if i % 2 == 0 {
            Line::Solid
        } else {
            Line::Dashed
        };
        let width = (3 + 2 * (n - 1 - i)) as u32;
        key.push(Series::key(margins_label(c), color, line, marker));
        let series = |y: Vec<f64>| {
            Series::line("", f.clone(), y, color)
                .with_line(line)
                .with_width(width)
                .with_marker(marker, every)
        };
        let l = &c.loop_gain;
        mag.series.push(series(l.iter().map(|&z| db(z)).collect()));
        ph.series.push(series(phase_deg(l)));
        s.series
            .push(series(l.iter().map(|&z| db(1.0 / (1.0 + z))).collect()));
        t.series
            .push(series(l.iter().map(|&z| db(z / (1.0 + z))).collect()));
    }
    if let (Some(lo), Some(hi)) = (f.first(), f.last()) {
        ph.series.insert(
            0,
            Series::line("", vec![*lo, *hi], vec![-180.0, -180.0], GREY)
                .with_line(Line::Dotted)
                .with_width(2),
        );
    }
    // keep the sensitivity plots readable where |L| is huge or tiny
    for p in [&mut s, &mut t] {
        p.y_range = Some((-40.0, 30.0));
    }
    Figure {
        title: format!(
            "Loop of the linear controllers: L = K P at {} kHz with the delay, nominal slope",
            d.sample_rate_hz / 1000.0
        ),
        key,
        panels: vec![mag, ph, s, t],
        columns: 2,
        height: 1150,
    }
}
