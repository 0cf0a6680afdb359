//! Fig. 7 over an ensemble: the paper's "disturbance increment" of one parameter becomes the
//! spread of the distributions every parameter of the stage is drawn from, and every
//! controller's MAX becomes its median and 95th percentile over the stages, with the fraction
//! of stages on which its loop holds; for the paper's parameters and for the robust-tuned ones.
//! The numbers come from the shipped ensembles ([`crate::precomputed`]); spread 0 is the
//! nominal stage (Table 1 and the tuned sets' own cells).

use super::super::plot::{Figure, Legend, Line, Panel, Series};
use super::super::precomputed::{Precomputed, SetKind};
use super::look;
use nanoservo::control::ControllerKind;

/// One point: a controller, a set and a spread.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub(crate) struct EnsemblePoint {
    /// Controller.
    controller: ControllerKind,
    /// Parameter set.
    set: SetKind,
    /// Spread (%), 0 for the nominal stage.
    spread_pct: f64,
    /// Fraction of stages on which the loop holds.
    fraction_stable: f64,
    /// Median MAX (%).
    max_pct_median: Option<f64>,
    /// 95th percentile of MAX (%).
    max_pct_p95: Option<f64>,
}

/// The points of the figure: for each set in `sets`, each controller, the nominal MAX
/// (`nominal(set, kind)`, at spread 0) and the shipped ensembles' figures.
pub(crate) fn compute(
    pre: &Precomputed,
    sets: &[SetKind],
    nominal: &dyn Fn(SetKind, ControllerKind) -> Option<f64>,
) -> Vec<EnsemblePoint> {
    let mut out = Vec::new();
    for &set in sets {
        for k in ControllerKind::ALL {
            if let Some(m) = nominal(set, k) {
                out.push(EnsemblePoint {
                    controller: k,
                    set,
                    spread_pct: 0.0,
                    fraction_stable: 1.0,
                    max_pct_median: Some(m),
                    max_pct_p95: Some(m),
                });
            }
            for &spread in &pre.ensemble.spreads_pct {
                if let Some(r) = pre.summary(set, k, spread) {
                    out.push(EnsemblePoint {
                        controller: k,
                        set,
                        spread_pct: spread,
                        fraction_stable: r.fraction_stable,
                        max_pct_median: r.max_pct_median,
                        max_pct_p95: r.max_pct_p95,
                    });
                }
            }
        }
    }
    out
}

/// The figure: per set, the 95th-percentile MAX and the fraction that holds against the spread.
pub(crate) fn figure(points: &[EnsemblePoint], freq_hz: f64, samples: usize) -> Figure {
    let mut panels = Vec::new();
    let mut key = Vec::new();
    let sets: Vec<SetKind> = SetKind::ALL
        .into_iter()
        .filter(|s| points.iter().any(|p| p.set == *s))
        .collect();
    for (row, set) in sets.iter().enumerate() {
        let tag = ["A", "B", "C"][row.min(2)];
        let mut p95 = Panel {
            title: format!(
                "({tag}-1) {}: 95th-percentile MAX over the stages that hold",
                set.label()
            ),
            x_label: "spread of the stage's parameters (%)".into(),
            y_label: "MAX, 95th percentile (%)".into(),
            y_log: true,
            legend: Legend::None,
            ..Panel::default()
        };
        let mut holds = Panel {
            title: format!("({tag}-2) {}: stages on which the loop holds", set.label()),
            x_label: "spread of the stage's parameters (%)".into(),
            y_label: "holds (%)".into(),
            legend: Legend::None,
            ..Panel::default()
        };
        for k in ControllerKind::ALL.iter() {
            let (c, marker) = look(*k);
            let mine: Vec<&EnsemblePoint> = points
                .iter()
                .filter(|p| p.set == *set && p.controller == *k)
                .collect();
            if mine.is_empty() {
                continue;
            }
            if row == 0 {
                key.push(Series::key(k.label(), c, Line::Solid, marker));
            }
            let with_p95: Vec<&&EnsemblePoint> =
                mine.iter().filter(|p| p.max_pct_p95.is_some()).collect();
            p95.series.push(
                Series::line(
                    "",
                    with_p95.iter().map(|p| p.spread_pct).collect(),
                    with_p95.iter().filter_map(|p| p.max_pct_p95).collect(),
                    c,
                )
                .with_marker(marker, 1),
            );
            holds.series.push(
                Series::line(
                    "",
                    mine.iter().map(|p| p.spread_pct).collect(),
                    mine.iter().map(|p| 100.0 * p.fraction_stable).collect(),
                    c,
                )
                .with_marker(marker, 1),
            );
        }
        panels.push(p95);
        panels.push(holds);
    }
    Figure {
        title: format!(
            "Fig. 7 over ensembles — every controller designed for the nominal stage, {samples} stages per spread, {freq_hz} Hz"
        ),
        key,
        panels,
        columns: 2,
        height: 560 * sets.len() as u32 + 140,
    }
}
