//! Table 1: every controller at 25, 50 and 100 Hz, beside the paper's figures.

use super::protocol::{FREQUENCIES_HZ, paper_cell};
use nanoservo::control::{ControllerKind, LoopBuilder, Params, SensingMode, Setup};
use nanoservo::error::{Error, Result};
use nanoservo::sim::RunSpec;
use rayon::prelude::*;
use std::fmt::Write as _;

/// One cell pair of Table 1.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Cell {
    /// Controller name.
    pub controller: ControllerKind,
    /// Sensing mode of the run.
    pub sensing: SensingMode,
    /// Triangle frequency (Hz).
    pub freq_hz: f64,
    /// eq. (57) (%); `null` when the loop did not hold.
    pub rms_pct: Option<f64>,
    /// eq. (58) (%); `null` when the loop did not hold.
    pub max_pct: Option<f64>,
    /// Why the loop did not hold (`null` when it did): a loop that diverges is reported as
    /// such, never as numbers.
    pub diverged: Option<String>,
    /// Design order (sliding-mode controllers; `null` for the linear ones).
    pub order: Option<usize>,
    /// The paper's eq. (57) figure (`null` beyond the paper).
    pub paper_rms_pct: Option<f64>,
    /// The paper's eq. (58) figure (`null` beyond the paper).
    pub paper_max_pct: Option<f64>,
}

/// Run every controller of the registry at Table 1's frequencies (in parallel) for a sensing
/// mode, designed from the setup's design stage (or identified models) and run on its plant.
///
/// # Errors
/// A controller cannot be built. A run that diverges is a cell with [`Cell::diverged`].
pub fn run(
    params: &Params,
    setup: Setup<'_>,
    sensing: SensingMode,
    seed: u64,
) -> Result<Vec<Cell>> {
    let jobs: Vec<(ControllerKind, f64)> = ControllerKind::ALL
        .iter()
        .flat_map(|&k| FREQUENCIES_HZ.iter().map(move |&f| (k, f)))
        .collect();
    jobs.par_iter()
        .map(|&(kind, freq_hz)| {
            let lp = LoopBuilder::for_setup(kind, params, setup)
                .sensing(sensing)
                .build()?;
            let spec = RunSpec {
                seed,
                ..RunSpec::triangle(&params.reference, freq_hz)
            };
            let paper = paper_cell(kind, freq_hz);
            let (rms, max, diverged) = match lp.run(&spec) {
                Ok(out) => (Some(out.metrics.rms_pct), Some(out.metrics.max_pct), None),
                Err(Error::Diverged { t_s, reason }) => {
                    (None, None, Some(format!("at t = {t_s:.4} s: {reason}")))
                }
                Err(e) => return Err(e),
            };
            Ok(Cell {
                controller: kind,
                sensing,
                freq_hz,
                rms_pct: rms,
                max_pct: max,
                diverged,
                order: lp.order,
                paper_rms_pct: paper.map(|p| p.0),
                paper_max_pct: paper.map(|p| p.1),
            })
        })
        .collect()
}

/// What a reader of `cells` must not miss: every cell whose loop did not hold, and each
/// controller's warnings about its parameters on the design stage.
pub fn warnings(cells: &[Cell], design: &nanoservo::front::Design) -> Vec<String> {
    let mut w: Vec<String> = cells
        .iter()
        .filter_map(|c| {
            let why = c.diverged.as_ref()?;
            Some(format!(
                "{} at {} Hz does not hold ({} sensing): {why}",
                c.controller.name(),
                c.freq_hz,
                c.sensing.name()
            ))
        })
        .collect();
    for k in ControllerKind::ALL {
        if cells.iter().any(|c| c.controller == k) {
            w.extend(k.spec().warnings(&design.params, &design.stage));
        }
    }
    w
}

/// The `table1 --json` document: `cells` on the stage named `stage_name`, designed from
/// `design`.
pub fn document(
    cells: &[Cell],
    stage_name: &str,
    design: &nanoservo::front::Design,
) -> serde_json::Value {
    let sensing = cells.first().map(|c| c.sensing.name());
    nanoservo::front::json::document(
        "table1",
        serde_json::json!({
            "sensing": sensing,
            "frequencies_hz": FREQUENCIES_HZ,
            "stage": stage_name,
            "design_from": design.name,
            "start": nanoservo::front::json::start(design.start.as_ref()),
            "cells": cells,
        }),
        &warnings(cells, design),
    )
}

/// Markdown Table 1 of `cells`: one row per controller, ours (paper) per metric and frequency.
/// Controllers beyond the paper are marked † (a note says so). `title` heads it.
pub fn markdown(cells: &[Cell], title: &str) -> String {
    let find =
        |k: ControllerKind, f: f64| cells.iter().find(|c| c.controller == k && c.freq_hz == f);
    let mut s = format!("{title}: ours (paper), % of the reference range\n\n| controller |");
    for label in ["MAX", "RMS"] {
        for f in FREQUENCIES_HZ {
            let _ = write!(s, " {label} {f} Hz |");
        }
    }
    s.push_str("\n|---|");
    s.push_str(&"---|".repeat(2 * FREQUENCIES_HZ.len()));
    s.push('\n');
    let mut beyond = false;
    for k in ControllerKind::ALL {
        if !cells.iter().any(|c| c.controller == k) {
            continue;
        }
        if k.in_paper() {
            let _ = write!(s, "| {} |", k.label());
        } else {
            beyond = true;
            // marked, with the note below, to keep the table within a page's width
            let _ = write!(s, "| {} † |", k.label());
        }
        for pick_max in [true, false] {
            for f in FREQUENCIES_HZ {
                match find(k, f) {
                    Some(c) => {
                        let (ours, paper) = if pick_max {
                            (c.max_pct, c.paper_max_pct)
                        } else {
                            (c.rms_pct, c.paper_rms_pct)
                        };
                        let ours = ours.map_or("diverged".to_string(), |v| format!("{v:.2}"));
                        match paper {
                            Some(p) => {
                                let _ = write!(s, " {ours} ({p:.2}) |");
                            }
                            None => {
                                let _ = write!(s, " {ours} |");
                            }
                        }
                    }
                    None => s.push_str(" - |"),
                }
            }
        }
        s.push('\n');
    }
    if beyond {
        s.push_str("\n† beyond the paper: nanoservo's benchmarks, no printed figure.\n");
    }
    for c in cells.iter().filter(|c| c.diverged.is_some()) {
        let _ = writeln!(
            s,
            "\n{} at {} Hz does not hold: {}.",
            c.controller.label(),
            c.freq_hz,
            c.diverged.as_deref().unwrap_or("")
        );
    }
    if let Some(n) = cells.iter().find_map(|c| c.order) {
        let _ = writeln!(s, "\nSliding-mode design order: {n}.");
    }
    s
}

/// The title of Table 1 for a sensing mode.
pub fn title(sensing: SensingMode) -> String {
    format!("Table 1, {} sensing", sensing.name())
}

/// Table 1 cells of a tuned `kind` from its `(freq_hz, rms_pct, max_pct)` on the stage, the
/// paper's figures beside them (from `reference`, the paper-gain table).
#[cfg(feature = "figures")]
pub(crate) fn cells_of(
    kind: ControllerKind,
    scored: &[(f64, f64, f64)],
    reference: &[Cell],
) -> Vec<Cell> {
    scored
        .iter()
        .map(|&(f, rms, max)| {
            let paper = reference
                .iter()
                .find(|c| c.controller == kind && c.freq_hz == f);
            Cell {
                controller: kind,
                sensing: SensingMode::Measured,
                freq_hz: f,
                rms_pct: Some(rms),
                max_pct: Some(max),
                diverged: None,
                order: paper.and_then(|c| c.order),
                paper_rms_pct: paper.and_then(|c| c.paper_rms_pct),
                paper_max_pct: paper.and_then(|c| c.paper_max_pct),
            }
        })
        .collect()
}

/// The title of the auto-tuned table.
#[cfg(feature = "figures")]
pub(crate) fn tuned_title(budget: usize) -> String {
    format!(
        "Table 1, measured sensing, every controller auto-tuned (`nanoservo tune`, objective MAX \
         over 25, 50, 100 Hz, {budget} evaluations, from the paper's parameters)"
    )
}
