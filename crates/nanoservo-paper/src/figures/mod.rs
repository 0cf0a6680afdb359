//! The paper's figures, and one beyond it (the learned feedforward). Each file computes what its figure needs (`compute`: the runs, the
//! numbers a report quotes) and, separately, lays it out as a declarative
//! [`Figure`](super::plot::Figure) (`figure`); [`super::plot`] draws it.

pub(crate) mod fig1b;
pub(crate) mod fig4;
pub(crate) mod fig5;
pub(crate) mod fig6;
pub(crate) mod fig7;
pub(crate) mod fig7_ensemble;
pub(crate) mod fig_loop;
pub(crate) mod learning;

pub(crate) use fig_loop::LoopSummary;
pub(crate) use fig1b::FrfSummary;
pub(crate) use fig4::ReachingSummary;
pub(crate) use fig7::RobustnessPoint;
pub(crate) use fig7_ensemble::EnsemblePoint;

use super::plot::{Marker, Rgb, palette};
use nanoservo::control::{ControllerKind, LoopBuilder, Params};
use nanoservo::error::Result;
use nanoservo::sim::{RunOutcome, RunSpec};
use nanoservo::stage::StageConfig;
use rayon::prelude::*;

/// A controller's colour and marker in every figure: by its place in the registry (Okabe-Ito
/// colours after black, which is kept for references), so a controller added to the registry
/// gets its own look without touching the figures.
pub(crate) fn look(kind: ControllerKind) -> (Rgb, Marker) {
    const MARKERS: [Marker; 6] = [
        Marker::Circle,
        Marker::Square,
        Marker::Triangle,
        Marker::Diamond,
        Marker::Cross,
        Marker::OpenCircle,
    ];
    let i = ControllerKind::ALL
        .iter()
        .position(|k| *k == kind)
        .unwrap_or(0);
    (palette(1 + i % 6), MARKERS[i % MARKERS.len()])
}

/// Keep at most `max` evenly spaced points.
fn decimate(x: &[f64], y: &[f64], max: usize) -> (Vec<f64>, Vec<f64>) {
    let step = (x.len() / max.max(1)).max(1);
    (
        x.iter().step_by(step).copied().collect(),
        y.iter().step_by(step).copied().collect(),
    )
}

/// Recorded runs of the paper's controllers at `freq_hz` (measured sensing), designed for
/// `design` and run on `plant`, in registry order.
fn paper_runs(
    params: &Params,
    design: &StageConfig,
    plant: &StageConfig,
    freq_hz: f64,
) -> Result<Vec<(ControllerKind, RunOutcome)>> {
    let spec = RunSpec {
        record: true,
        ..RunSpec::triangle(&params.reference, freq_hz)
    };
    ControllerKind::ALL
        .into_iter()
        .filter(|k| k.in_paper())
        .collect::<Vec<_>>()
        .par_iter()
        .map(|&k| {
            let lp = LoopBuilder::new(k, params, plant)
                .design_stage(design)
                .build()?;
            Ok((k, lp.run(&spec)?))
        })
        .collect()
}

/// Phases in degrees, unwrapped along the sequence (the figures' frequency-response panels).
fn unwrapped_deg(h: &[nanoservo::lti::C64]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::with_capacity(h.len());
    let mut off = 0.0;
    for z in h {
        let p = z.arg().to_degrees();
        if let Some(&prev) = out.last() {
            let d = p + off - prev;
            if d > 180.0 {
                off -= 360.0;
            } else if d < -180.0 {
                off += 360.0;
            }
        }
        out.push(p + off);
    }
    out
}
