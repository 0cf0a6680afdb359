//! Fig. 5: the surfaces `s_1..s_9` against time and the phase plane `ds_9/dt` against `s_9`,
//! the paper's order-10 controller (ideal sensing) on a triangle.

use super::super::plot::{Figure, Legend, Line, Marker, Panel, Series, palette, sequential};
use super::decimate;
use nanoservo::control::{AnyController, ControllerKind, LoopBuilder, Params, SensingMode};
use nanoservo::error::Result;
use nanoservo::sim::RunSpec;
use nanoservo::stage::StageConfig;

/// What Fig. 5 plots.
#[derive(Clone, Debug)]
pub(crate) struct Fig5Data {
    /// Triangle frequency (Hz).
    freq_hz: f64,
    /// Sample period of the run (s).
    dt_s: f64,
    /// Start of the window (s).
    t0_s: f64,
    /// Sample times in the window (s).
    times_s: Vec<f64>,
    /// `s_0 .. s_{n-1}` (m) at those times.
    surfaces_m: Vec<Vec<f64>>,
    /// Index (into `times_s`) of the first turn-around of the reference in the window.
    corner: usize,
    /// Per surface `s_1 .. s_{n-1}`: time of its largest excursion after that turn-around
    /// (µs): the surfaces answer one after another, the last first.
    pub(crate) peak_after_turn_us: Vec<f64>,
}

/// Samples after the turn-around in the zoom (600 µs at the ideal loop's 1 MHz).
const ZOOM_SAMPLES: usize = 600;

/// Two periods after two warm-up periods at `freq_hz`, ideal sensing.
///
/// # Errors
/// The controller cannot be built or its run diverges.
pub(crate) fn compute(params: &Params, stage: &StageConfig, freq_hz: f64) -> Result<Fig5Data> {
    let lp = LoopBuilder::new(ControllerKind::Fotsmc, params, stage)
        .sensing(SensingMode::Ideal)
        .build()?;
    let sp = RunSpec {
        warmup_periods: 2,
        measure_periods: 2,
        ..RunSpec::triangle(&params.reference, freq_hz)
    };
    let t0 = sp.warmup_periods as f64 / sp.freq_hz;
    let n = lp.order.unwrap_or(10);
    let mut times = Vec::new();
    let mut surf: Vec<Vec<f64>> = vec![Vec::new(); n];
    lp.run_probed(&sp, &mut |t, c| {
        if let AnyController::Fotsmc(f) = c {
            if t >= t0 {
                times.push(t);
                for (j, v) in f.surfaces().iter().enumerate() {
                    surf[j].push(*v);
                }
            }
        }
    })?;
    let dt = lp.stage().sample_period_s();
    // the first turn-around inside the window (a quarter period after its start)
    let corner = times
        .iter()
        .position(|t| ((t - t0) * freq_hz * 4.0 - 1.0).abs() < 0.5 * dt * freq_hz * 4.0)
        .unwrap_or(0);
    let zoom_end = (corner + ZOOM_SAMPLES).min(times.len());
    let peak_after_turn_us = surf
        .iter()
        .skip(1)
        .map(|s| {
            let k = (corner..zoom_end)
                .max_by(|&a, &b| s[a].abs().total_cmp(&s[b].abs()))
                .unwrap_or(corner);
            (times[k] - times[corner]) * 1e6
        })
        .collect();
    Ok(Fig5Data {
        freq_hz,
        dt_s: dt,
        t0_s: t0,
        times_s: times,
        surfaces_m: surf,
        corner,
        peak_after_turn_us,
    })
}

/// `s_j` as the figure writes it, `s9` (subscript digits are too small at label size).
fn surface_name(j: usize) -> String {
    format!("s{j}")
}

/// The figure: (A) the surfaces over two periods, a zoom on the first turn-around, (B) the
/// phase plane of the last surface.
pub(crate) fn figure(d: &Fig5Data) -> Figure {
    let n = d.surfaces_m.len();
    let (times, surf, dt, t0) = (&d.times_s, &d.surfaces_m, d.dt_s, d.t0_s);
    let last = surface_name(n.saturating_sub(1));
    let color = |j: usize| sequential(j - 1, n - 1);
    let key: Vec<Series> = (1..n)
        .map(|j| Series::key(surface_name(j), color(j), Line::Solid, Marker::None))
        .collect();
    let mut a = Panel {
        title: "(A) surfaces, two periods".into(),
        x_label: "time (ms)".into(),
        y_label: "surfaces (nm)".into(),
        legend: Legend::None,
        ..Panel::default()
    };
    // the last surface on top, as it returns first
    for j in 1..n {
        let y: Vec<f64> = surf[j].iter().map(|v| v * 1e9).collect();
        let x: Vec<f64> = times.iter().map(|t| (t - t0) * 1e3).collect();
        let (x, y) = decimate(&x, &y, 4000);
        a.series.push(Series::line("", x, y, color(j)));
    }
    // zoom on the first turn-around inside the window: the surfaces converge one after another
    let corner = d.corner;
    let (z0, z1) = (
        corner.saturating_sub(ZOOM_SAMPLES / 12),
        (corner + ZOOM_SAMPLES).min(times.len()),
    );
    let mut z = Panel {
        title: "(A, zoom) the first turn-around".into(),
        x_label: "time after the turn-around (µs)".into(),
        y_label: "surfaces (nm)".into(),
        legend: Legend::None,
        ..Panel::default()
    };
    for j in 1..n {
        z.series.push(Series::line(
            "",
            (z0..z1).map(|i| (times[i] - times[corner]) * 1e6).collect(),
            surf[j][z0..z1].iter().map(|v| v * 1e9).collect(),
            color(j),
        ));
    }
    let s_last = &surf[n - 1];
    let ds: Vec<f64> = s_last
        .windows(2)
        .map(|w| (w[1] - w[0]) / dt * 1e3)
        .collect();
    let b = Panel {
        title: format!("(B) phase plane of {last}"),
        x_label: format!("{last} (nm)"),
        y_label: format!("d{last}/dt (mm/s)"),
        series: vec![
            Series::line(
                "",
                s_last[..ds.len()].iter().map(|v| v * 1e9).collect(),
                ds,
                palette(5),
            )
            .with_width(2),
        ],
        legend: Legend::None,
        ..Panel::default()
    };
    Figure {
        title: format!(
            "Fig. 5 — the proposed controller's surfaces, order {n}, ideal sensing, {} Hz triangle",
            d.freq_hz
        ),
        key,
        panels: vec![a, z, b],
        columns: 3,
        height: 820,
    }
}
