//! Fig. 7: MAX and RMS error and the steady-state control action at one frequency for the
//! first-mode increments, every controller designed for the nominal stage.

use super::super::plot::{Figure, Legend, Line, Panel, Series, sequential};
use super::look;
use nanoservo::control::{ControllerKind, LoopBuilder, Params};
use nanoservo::error::Result;
use nanoservo::sim::{RunOutcome, RunSpec};
use nanoservo::stage::StageConfig;
use rayon::prelude::*;

/// One robustness point.
#[derive(Clone, Debug, serde::Serialize)]
pub(crate) struct RobustnessPoint {
    /// Controller.
    pub(crate) controller: ControllerKind,
    /// First-mode frequency and damping increment (%).
    pub(crate) increment_pct: f64,
    /// eq. (58) (%), `None` if the loop diverged.
    pub(crate) max_pct: Option<f64>,
    /// eq. (57) (%).
    pub(crate) rms_pct: Option<f64>,
    /// Peak-to-peak command over the window (V).
    pub(crate) u_pp_v: Option<f64>,
    /// Largest difference from the nominal stage's command over the last period (mV); `None`
    /// for the nominal run itself or a failed one.
    pub(crate) du_max_mv: Option<f64>,
    /// Why the run failed, if it did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) failure: Option<String>,
}

/// What Fig. 7 plots.
#[derive(Clone, Debug)]
pub(crate) struct Fig7Data {
    /// Triangle frequency (Hz).
    freq_hz: f64,
    /// `(controller, increment, run or why it failed)`, controllers in registry order.
    runs: Vec<(ControllerKind, f64, std::result::Result<RunOutcome, String>)>,
    /// The same as numbers.
    pub(crate) points: Vec<RobustnessPoint>,
}

/// The paper's controllers, designed for `stage`, on the stage shifted by each increment.
/// A diverging loop is a result here (the benchmarks may not survive a shift), not an error.
///
/// # Errors
/// An increment out of range, or a controller that cannot be built.
pub(crate) fn compute(
    params: &Params,
    stage: &StageConfig,
    freq_hz: f64,
    increments_pct: &[f64],
) -> Result<Fig7Data> {
    let jobs: Vec<(ControllerKind, f64)> = ControllerKind::ALL
        .iter()
        .filter(|k| k.in_paper())
        .flat_map(|&k| increments_pct.iter().map(move |&d| (k, d)))
        .collect();
    let spec = RunSpec {
        record: true,
        ..RunSpec::triangle(&params.reference, freq_hz)
    };
    let runs: Vec<(ControllerKind, f64, std::result::Result<RunOutcome, String>)> = jobs
        .par_iter()
        .map(|&(k, d)| {
            let plant = stage.with_mode1_shift(d)?;
            let lp = LoopBuilder::new(k, params, &plant)
                .design_stage(stage)
                .build()?;
            Ok((k, d, lp.run(&spec).map_err(|e| e.to_string())))
        })
        .collect::<Result<_>>()?;
    let last_period = |o: &RunOutcome| -> Option<Vec<f64>> {
        let t = o.trace.as_ref()?;
        let per = (1.0 / freq_hz / (t.t.get(1)? - t.t[0])).round() as usize;
        Some(t.u[t.u.len().saturating_sub(per)..].to_vec())
    };
    let points = runs
        .iter()
        .map(|(k, d, r)| {
            let ok = r.as_ref().ok();
            let nominal = runs
                .iter()
                .find(|(k0, d0, _)| k0 == k && *d0 == 0.0)
                .and_then(|(_, _, r0)| r0.as_ref().ok())
                .and_then(last_period);
            let du_max_mv = match (ok.and_then(last_period), nominal) {
                (Some(u), Some(u0)) if *d != 0.0 && u.len() == u0.len() => Some(
                    u.iter()
                        .zip(&u0)
                        .fold(0f64, |m, (a, b)| m.max((a - b).abs()))
                        * 1e3,
                ),
                _ => None,
            };
            RobustnessPoint {
                controller: *k,
                increment_pct: *d,
                max_pct: ok.map(|o| o.metrics.max_pct),
                rms_pct: ok.map(|o| o.metrics.rms_pct),
                u_pp_v: ok.map(|o| o.u_pp_v),
                du_max_mv,
                failure: r.as_ref().err().cloned(),
            }
        })
        .collect();
    Ok(Fig7Data {
        freq_hz,
        runs,
        points,
    })
}

/// An increment as a signed percentage, `+5 %`.
fn increment(d: f64) -> String {
    if d < 0.0 {
        format!("\u{2212}{} %", -d)
    } else {
        format!("+{d} %")
    }
}

/// The figure: (A) MAX and RMS against the increment, every controller; (B) the proposed
/// controller's command over one period at each increment, and (B, difference) each minus
/// the nominal one, where the traces that coincide in (B) come apart.
pub(crate) fn figure(d: &Fig7Data) -> Figure {
    let mut max_p = metric_panel("(A) MAX error, eq. (58)", "MAX (%)");
    let mut rms_p = metric_panel("(A) RMS error, eq. (57)", "RMS (%)");
    let mut u_p = Panel {
        title: "(B) proposed: command over one period".into(),
        x_label: "time (ms)".into(),
        y_label: "command u (V)".into(),
        legend: Legend::UpperLeft,
        ..Panel::default()
    };
    let mut du_p = Panel {
        title: "(B) minus the nominal stage's command".into(),
        x_label: "time (ms)".into(),
        y_label: "u − u(+0 %) (mV)".into(),
        legend: Legend::UpperLeft,
        zero_line: true,
        ..Panel::default()
    };
    let kinds: Vec<ControllerKind> = ControllerKind::ALL
        .into_iter()
        .filter(|k| d.runs.iter().any(|r| r.0 == *k))
        .collect();
    let mut key = Vec::new();
    for &k in &kinds {
        let (c, marker) = look(k);
        let mine: Vec<(f64, &RunOutcome)> = d
            .runs
            .iter()
            .filter(|r| r.0 == k)
            .filter_map(|r| r.2.as_ref().ok().map(|o| (r.1, o)))
            .collect();
        key.push(Series::key(key_label(d, k), c, Line::Solid, marker));
        let xs: Vec<f64> = mine.iter().map(|r| r.0).collect();
        let line = |x: Vec<f64>, y: Vec<f64>| Series::line("", x, y, c).with_marker(marker, 1);
        max_p.series.push(line(
            xs.clone(),
            mine.iter().map(|r| r.1.metrics.max_pct).collect(),
        ));
        rms_p
            .series
            .push(line(xs, mine.iter().map(|r| r.1.metrics.rms_pct).collect()));
        if k == ControllerKind::Fotsmc {
            let (u, du) = command_series(&last_periods(d.freq_hz, &mine));
            u_p.series.extend(u);
            du_p.series.extend(du);
        }
    }
    Figure {
        title: format!(
            "Fig. 7 — robustness at {} Hz, controllers designed for the nominal stage",
            d.freq_hz
        ),
        key,
        panels: vec![max_p, rms_p, u_p, du_p],
        columns: 2,
        height: 1150,
    }
}

/// A panel of (A): a metric against the increment, without a legend (the figure's key).
fn metric_panel(title: &str, y_label: &str) -> Panel {
    Panel {
        title: title.into(),
        x_label: "first-mode frequency and damping increment (%)".into(),
        y_label: y_label.into(),
        legend: Legend::None,
        ..Panel::default()
    }
}

/// `kind`'s entry in the key: its label, and the increments at which it diverged.
fn key_label(d: &Fig7Data, kind: ControllerKind) -> String {
    let diverged: Vec<String> = d
        .runs
        .iter()
        .filter(|r| r.0 == kind && r.2.is_err())
        .map(|r| increment(r.1))
        .collect();
    if diverged.is_empty() {
        kind.label().to_string()
    } else {
        format!("{} (diverged at {})", kind.label(), diverged.join(", "))
    }
}

/// The last period of each recorded run at `freq_hz`: `(increment, time from the period's
/// start (ms), command (V))`.
fn last_periods(freq_hz: f64, runs: &[(f64, &RunOutcome)]) -> Vec<(f64, Vec<f64>, Vec<f64>)> {
    runs.iter()
        .filter_map(|(inc, o)| {
            let t = o.trace.as_ref()?;
            let per = (1.0 / freq_hz / (t.t[1] - t.t[0])).round() as usize;
            let from = t.t.len().saturating_sub(per);
            let t0 = t.t[from];
            Some((
                *inc,
                t.t[from..].iter().map(|v| (v - t0) * 1e3).collect(),
                t.u[from..].to_vec(),
            ))
        })
        .collect()
}

/// (B)'s series: each period's command, and (B, difference)'s: each minus the nominal one
/// (mV), told apart by colour, pattern and width.
fn command_series(periods: &[(f64, Vec<f64>, Vec<f64>)]) -> (Vec<Series>, Vec<Series>) {
    const PATTERNS: [(Line, u32); 4] = [
        (Line::Solid, 5),
        (Line::Dashed, 3),
        (Line::Dotted, 4),
        (Line::Solid, 2),
    ];
    let nominal = periods.iter().find(|p| p.0 == 0.0).map(|p| p.2.clone());
    let (mut u_series, mut du_series) = (Vec::new(), Vec::new());
    for (j, (inc, x, u)) in periods.iter().enumerate() {
        let (line, w) = PATTERNS[j % PATTERNS.len()];
        let c = sequential(j, periods.len().max(2));
        u_series.push(
            Series::line(increment(*inc), x.clone(), u.clone(), c)
                .with_line(line)
                .with_width(w),
        );
        if let Some(u0) = &nominal {
            if *inc != 0.0 && u0.len() == u.len() {
                du_series.push(
                    Series::line(
                        increment(*inc),
                        x.clone(),
                        u.iter().zip(u0).map(|(a, b)| 1e3 * (a - b)).collect(),
                        c,
                    )
                    .with_line(line)
                    .with_width(w),
                );
            }
        }
    }
    (u_series, du_series)
}
