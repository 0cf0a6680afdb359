//! Beyond the paper: a learned feedforward (iterative learning control designed from the
//! model, `nanoservo::learn`) on top of every controller at Table 1's frequencies, measured
//! sensing; the error against the iteration, and after the last one.

use super::super::plot::{Figure, Legend, Line, Panel, Series};
use super::super::table1::Cell;
use super::look;
use nanoservo::control::{ControllerKind, DesignSource, Params, SensingMode};
use nanoservo::error::Result;
use nanoservo::learn::{self, LearnKind, LearnSpec};
use nanoservo::sim::RunSpec;
use nanoservo::stage::StageConfig;
use rayon::prelude::*;
use std::fmt::Write as _;

/// One controller at one frequency.
#[derive(Clone, Debug, serde::Serialize)]
pub(crate) struct LearningCell {
    /// Controller.
    controller: ControllerKind,
    /// Triangle frequency (Hz).
    freq_hz: f64,
    /// eq. (58) per iteration (%, one period each; 0: before learning).
    max_pct_per_iteration: Vec<f64>,
    /// eq. (58) over the metrics window after the last iteration (%).
    max_pct: Option<f64>,
    /// eq. (57) over that window (%).
    rms_pct: Option<f64>,
    /// Q-bandwidth the design chose (Hz).
    q_bandwidth_hz: Option<f64>,
    /// Worst `|Q (1 - L P_cl)|` over the design's models.
    rho_worst: Option<f64>,
    /// Largest feedforward over the window (V).
    feedforward_peak_v: Option<f64>,
    /// Why the design or the run failed, if it did.
    #[serde(skip_serializing_if = "Option::is_none")]
    failure: Option<String>,
}

/// What the learning figure and table show.
#[derive(Clone, Debug)]
pub(crate) struct LearningData {
    /// Iterations of each run.
    pub(crate) iterations: u32,
    /// Cells, controllers in registry order, then frequency.
    cells: Vec<LearningCell>,
}

/// Every controller at each of `freqs_hz` with `iterations` iterations of learning (the
/// defaults of [`LearnSpec`] otherwise). A design that is refused is a result here.
///
/// # Errors
/// A controller that cannot be built.
pub(crate) fn compute(
    params: &Params,
    stage: &StageConfig,
    freqs_hz: &[f64],
    iterations: u32,
) -> Result<LearningData> {
    let jobs: Vec<(ControllerKind, f64)> = ControllerKind::ALL
        .iter()
        .flat_map(|&k| freqs_hz.iter().map(move |&f| (k, f)))
        .collect();
    let spec = LearnSpec {
        iterations,
        ..LearnSpec::new(LearnKind::Ilc)
    };
    let cells = jobs
        .par_iter()
        .map(|&(k, f)| {
            let r = learn::run(
                k,
                params,
                stage,
                stage,
                &DesignSource::default(),
                SensingMode::Measured,
                &RunSpec::triangle(&params.reference, f),
                &spec,
            );
            match r {
                Ok(o) => LearningCell {
                    controller: k,
                    freq_hz: f,
                    max_pct_per_iteration: o.iterations.iter().map(|s| s.max_pct).collect(),
                    max_pct: Some(o.run.metrics.max_pct),
                    rms_pct: Some(o.run.metrics.rms_pct),
                    q_bandwidth_hz: Some(o.design.q_bandwidth_hz),
                    rho_worst: Some(o.design.convergence.max_worst),
                    feedforward_peak_v: Some(o.peak_feedforward_v),
                    failure: None,
                },
                Err(e) => LearningCell {
                    controller: k,
                    freq_hz: f,
                    max_pct_per_iteration: Vec::new(),
                    max_pct: None,
                    rms_pct: None,
                    q_bandwidth_hz: None,
                    rho_worst: None,
                    feedforward_peak_v: None,
                    failure: Some(e.to_string()),
                },
            }
        })
        .collect();
    Ok(LearningData { iterations, cells })
}

/// The figure: one panel per frequency, MAX against the iteration for every controller.
pub(crate) fn figure(d: &LearningData) -> Figure {
    let mut freqs: Vec<f64> = d.cells.iter().map(|c| c.freq_hz).collect();
    freqs.sort_by(f64::total_cmp);
    freqs.dedup();
    let mut key = Vec::new();
    for k in ControllerKind::ALL {
        if let Some(c) = d.cells.iter().find(|c| c.controller == k) {
            let (color, marker) = look(k);
            let label = match &c.failure {
                None => k.label().to_string(),
                Some(_) => format!("{} (design refused)", k.label()),
            };
            key.push(Series::key(label, color, Line::Solid, marker));
        }
    }
    let panels = freqs
        .iter()
        .enumerate()
        .map(|(i, &f)| Panel {
            title: format!("({}) {f} Hz triangle", ["A", "B", "C", "D", "E"][i.min(4)]),
            x_label: "iteration (0: no learning)".into(),
            y_label: "MAX over the period (%)".into(),
            y_log: true,
            legend: Legend::None,
            series: d
                .cells
                .iter()
                .filter(|c| c.freq_hz == f)
                .map(|c| {
                    let (color, marker) = look(c.controller);
                    Series::line(
                        "",
                        (0..c.max_pct_per_iteration.len())
                            .map(|v| v as f64)
                            .collect(),
                        c.max_pct_per_iteration.clone(),
                        color,
                    )
                    .with_marker(marker, 5)
                })
                .collect(),
            ..Panel::default()
        })
        .collect();
    Figure {
        title: format!(
            "Learned feedforward (beyond the paper): MAX against iteration, {} iterations",
            d.iterations
        ),
        key,
        panels,
        columns: 3,
        height: 700,
    }
}

/// `learning.csv`: one row per controller and frequency, beside Table 1's figure without
/// learning (`table`: the measured-sensing cells).
pub(crate) fn csv(d: &LearningData, table: &[Cell]) -> String {
    let mut s = String::from(
        "controller,freq_hz,iterations,max_pct,rms_pct,max_pct_without,rms_pct_without,q_bandwidth_hz,rho_worst,feedforward_peak_v,failure\n",
    );
    let f = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.4}"));
    for c in &d.cells {
        let t = without(table, c);
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{}",
            c.controller.name(),
            c.freq_hz,
            d.iterations,
            f(c.max_pct),
            f(c.rms_pct),
            f(t.and_then(|t| t.max_pct)),
            f(t.and_then(|t| t.rms_pct)),
            c.q_bandwidth_hz
                .map_or(String::new(), |v| format!("{v:.0}")),
            f(c.rho_worst),
            f(c.feedforward_peak_v),
            c.failure.as_deref().unwrap_or("").replace(',', ";")
        );
    }
    s
}

fn without<'a>(table: &'a [Cell], c: &LearningCell) -> Option<&'a Cell> {
    table
        .iter()
        .find(|t| t.controller == c.controller && t.freq_hz == c.freq_hz)
}

/// The table as Markdown: MAX and RMS without learning (Table 1) and after the iterations.
pub(crate) fn markdown(d: &LearningData, table: &[Cell]) -> String {
    let mut s = format!(
        "| controller | Hz | MAX % without | MAX % after {n} | RMS % without | RMS % after {n} | Q-bandwidth (Hz) | worst contraction | feedforward peak (V) |\n\
         |---|---|---|---|---|---|---|---|---|\n",
        n = d.iterations
    );
    let f = |v: Option<f64>, p: usize| v.map_or("-".to_string(), |v| format!("{v:.p$}"));
    for c in &d.cells {
        let t = without(table, c);
        if let Some(why) = &c.failure {
            let _ = writeln!(
                s,
                "| {} | {} | {} | refused | {} | | | {why} | |",
                c.controller.label(),
                c.freq_hz,
                f(t.and_then(|t| t.max_pct), 2),
                f(t.and_then(|t| t.rms_pct), 2)
            );
            continue;
        }
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            c.controller.label(),
            c.freq_hz,
            f(t.and_then(|t| t.max_pct), 2),
            f(c.max_pct, 3),
            f(t.and_then(|t| t.rms_pct), 2),
            f(c.rms_pct, 3),
            f(c.q_bandwidth_hz, 0),
            f(c.rho_worst, 3),
            f(c.feedforward_peak_v, 3)
        );
    }
    s
}
