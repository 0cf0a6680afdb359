//! Fig. 6: tracking and error traces of the paper's controllers at Table 1's frequencies
//! (two periods of the metrics window): positions offset by 5 µm per controller as in the
//! paper, each beside the reference; the errors unshifted, on one axis per frequency.

use super::super::plot::{Figure, GREY, Legend, Line, Marker, Panel, Series};
use super::look;
use super::paper_runs;
use nanoservo::control::{ControllerKind, Params};
use nanoservo::error::Result;
use nanoservo::sim::RunOutcome;
use nanoservo::stage::StageConfig;

/// What Fig. 6 plots: per frequency, each controller's recorded run.
#[derive(Clone, Debug)]
pub(crate) struct Fig6Data {
    /// `(freq_hz, runs)`.
    rows: Vec<(f64, Vec<(ControllerKind, RunOutcome)>)>,
}

/// Recorded runs of the paper's controllers at each of `freqs_hz` (measured sensing).
///
/// # Errors
/// A controller cannot be built or a run diverges.
pub(crate) fn compute(params: &Params, stage: &StageConfig, freqs_hz: &[f64]) -> Result<Fig6Data> {
    let rows = freqs_hz
        .iter()
        .map(|&f| Ok((f, paper_runs(params, stage, stage, f)?)))
        .collect::<Result<_>>()?;
    Ok(Fig6Data { rows })
}

/// Offset between the controllers' position traces (µm), as in the paper's Fig. 6.
pub(crate) const OFFSET_UM: f64 = 5.0;

/// The figure: per frequency, (1) the positions beside the reference, offset by
/// [`OFFSET_UM`] per controller, and (2) the tracking errors, unshifted, the largest drawn
/// first so the smaller ones stay on top.
pub(crate) fn figure(d: &Fig6Data) -> Figure {
    let mut panels = Vec::new();
    let mut key = vec![Series::key(
        "reference (under each trace)",
        GREY,
        Line::Dashed,
        Marker::None,
    )];
    for (row, (f, runs)) in d.rows.iter().enumerate() {
        let tag = ["A", "B", "C", "D", "E", "F"][row.min(5)];
        let mut tr = Panel {
            title: format!("({tag}-1) {f} Hz triangle: positions, offset {OFFSET_UM} µm each"),
            x_label: "time (ms)".into(),
            y_label: "position (µm)".into(),
            legend: Legend::None,
            ..Panel::default()
        };
        let mut er = Panel {
            title: format!("({tag}-2) {f} Hz: tracking error e = y − y_d"),
            x_label: "time (ms)".into(),
            y_label: "error (µm)".into(),
            legend: Legend::None,
            zero_line: true,
            ..Panel::default()
        };
        let mut errors = Vec::new();
        for (i, (k, out)) in runs.iter().enumerate() {
            let Some(t) = out.trace.as_ref() else {
                continue;
            };
            let (c, _) = look(*k);
            if row == 0 {
                key.push(Series::key(k.label(), c, Line::Solid, Marker::None));
            }
            let n = t.t.len();
            let per = (1.0 / f / (t.t[1] - t.t[0])).round() as usize;
            let from = n.saturating_sub(2 * per);
            let t0 = t.t[from];
            let x: Vec<f64> = t.t[from..].iter().map(|v| (v - t0) * 1e3).collect();
            let base = t.y_ref[from..]
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min);
            let off = OFFSET_UM * i as f64;
            tr.series.push(
                Series::line(
                    "",
                    x.clone(),
                    t.y_ref[from..]
                        .iter()
                        .map(|v| (v - base) * 1e6 + off)
                        .collect(),
                    GREY,
                )
                .with_line(Line::Dashed)
                .with_width(2),
            );
            tr.series.push(Series::line(
                "",
                x.clone(),
                t.y[from..].iter().map(|v| (v - base) * 1e6 + off).collect(),
                c,
            ));
            let e: Vec<f64> = t.e[from..].iter().map(|v| v * 1e6).collect();
            let peak = e.iter().fold(0f64, |m, v| m.max(v.abs()));
            errors.push((peak, Series::line("", x, e, c)));
        }
        errors.sort_by(|a, b| b.0.total_cmp(&a.0));
        er.series = errors.into_iter().map(|(_, s)| s).collect();
        panels.push(tr);
        panels.push(er);
    }
    Figure {
        title: "Fig. 6 — closed-loop tracking, measured sensing, reference stage".into(),
        key,
        panels,
        columns: 2,
        height: 1180,
    }
}
