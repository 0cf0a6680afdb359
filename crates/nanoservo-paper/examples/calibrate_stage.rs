//! How the reference stage was calibrated (bounded effort: one grid, printed in full).
//!
//! `cargo run --release -p nanoservo-paper --example calibrate_stage`
//!
//! Free parameters (the paper does not print them): the small-signal DC gain `G0` (through
//! `d - alpha1`), the hysteresis strength (`alpha1/d`, `alpha2 + alpha3`), the first-mode damping,
//! the PID derivative-filter corner (a controller choice), and the triangle amplitude. Fixed:
//! everything the paper prints (716 Hz, 20 kHz, gain 20, 0-200 V, 16 bit) and the higher modes.
//!
//! Objective: the six PID and six PPF+I cells of Table 1, `sum (ln(ours/paper))^2`, subject to
//! both loops being stable with some damping (closed-loop spectral radius < `RHO_MAX`) at every
//! hysteresis slope the Bouc-Wen element can take. The LSMC and proposed columns are not used.

use nanoservo::analysis;
use nanoservo::control::{ControllerKind, LoopBuilder, Params};
use nanoservo::sim::{RunSpec, Shape};
use nanoservo::stage::StageConfig;
use nanoservo_paper::protocol::{FREQUENCIES_HZ, paper_cell};
use rayon::prelude::*;
use std::sync::LazyLock;

/// One frequency of Table 1 (paper): `(freq, PID MAX, PID RMS, PPF+I MAX, PPF+I RMS)` (Hz,
/// % of the range).
type PaperRow = (f64, f64, f64, f64, f64);

/// Table 1 (paper) at each of its frequencies, read from the shipped table.
static TABLE1: LazyLock<[PaperRow; 3]> = LazyLock::new(|| {
    FREQUENCIES_HZ.map(|f| {
        let cell = |kind| paper_cell(kind, f).expect("Table 1 prints the PID and PPF+I cells");
        let ((pid_rms, pid_max), (ppfi_rms, ppfi_max)) =
            (cell(ControllerKind::Pid), cell(ControllerKind::Ppfi));
        (f, pid_max, pid_rms, ppfi_max, ppfi_rms)
    })
});

/// Largest admissible closed-loop pole magnitude at any hysteresis slope. At 1 kHz and 20 kHz
/// sampling, 0.995 is a closed-loop damping ratio of about 0.016.
const RHO_MAX: f64 = 0.995;

#[derive(Clone, Copy, Debug)]
struct Candidate {
    g0: f64,
    zeta1: f64,
    dcut_hz: f64,
    a1_frac: f64,
    a23: f64,
}

/// Triangle amplitude (µm, peak) used for the calibration runs; an earlier grid with 5 µm gave
/// cells within a few percent of these (the benchmarks' errors are ramp lag, not hysteresis).
const AMPLITUDE_UM: f64 = 2.0;

/// A stable candidate with its cost, its Table 1 cells (per frequency: PID MAX, PID RMS,
/// PPF+I MAX, PPF+I RMS) and its worst closed-loop pole magnitudes (PID, PPF+I).
struct Scored {
    candidate: Candidate,
    cost: f64,
    cells: [[f64; 4]; 3],
    rho: [f64; 2],
}

/// The reference stage with the candidate's free parameters; `None` when they do not make a
/// valid stage.
fn stage_for(c: &Candidate) -> Option<StageConfig> {
    let reference = StageConfig::reference();
    let s = reference.sensor.sensitivity_v_per_um;
    let g = reference.amplifier.gain_v_per_v;
    // G0 = g S (d - alpha1) with d - alpha1 = d (1 - a1_frac)
    let d = c.g0 / (g * s) / (1.0 - c.a1_frac);
    reference
        .with("the calibration candidate", |st| {
            st.hysteresis.d_um_per_v = d;
            st.hysteresis.alpha1_um_per_v = d * c.a1_frac;
            st.hysteresis.alpha2_per_v = 0.5 * c.a23;
            st.hysteresis.alpha3_per_v = 0.5 * c.a23;
            st.mechanics.modes[0].zeta = c.zeta1;
        })
        .ok()
}

fn evaluate(c: &Candidate) -> Option<(f64, [[f64; 4]; 3], [f64; 2])> {
    let mut params = Params::paper();
    params.pid.derivative_cutoff_hz = c.dcut_hz;
    evaluate_stage(&stage_for(c)?, &params)
}

fn evaluate_stage(st: &StageConfig, params: &Params) -> Option<(f64, [[f64; 4]; 3], [f64; 2])> {
    let st = st.clone();
    let params = params.clone();
    let mut rho = [0.0f64; 2];
    for (i, kind) in [ControllerKind::Pid, ControllerKind::Ppfi]
        .into_iter()
        .enumerate()
    {
        for r in analysis::controller_margins(kind, &params, &st).ok()?? {
            rho[i] = rho[i].max(r.spectral_radius);
        }
    }
    // Stable, and no closed-loop pole so lightly damped that the hysteresis can sustain it.
    if rho[0] >= RHO_MAX || rho[1] >= RHO_MAX {
        return None;
    }
    let mut cells = [[0.0; 4]; 3];
    let mut cost = 0.0;
    for (i, &(f, pm, pr, qm, qr)) in TABLE1.iter().enumerate() {
        let spec = RunSpec {
            shape: Shape::Triangle,
            freq_hz: f,
            amplitude_m: AMPLITUDE_UM * 1e-6,
            warmup_periods: params.reference.warmup_periods,
            measure_periods: params.reference.measure_periods,
            seed: 1,
            record: false,
        };
        for (j, kind) in [ControllerKind::Pid, ControllerKind::Ppfi]
            .into_iter()
            .enumerate()
        {
            let lp = LoopBuilder::new(kind, &params, &st).build().ok()?;
            let out = lp.run(&spec).ok()?;
            cells[i][2 * j] = out.metrics.max_pct;
            cells[i][2 * j + 1] = out.metrics.rms_pct;
        }
        let paper = [pm, pr, qm, qr];
        for k in 0..4 {
            cost += (cells[i][k] / paper[k]).ln().powi(2);
        }
    }
    Some((cost, cells, rho))
}

fn main() {
    let mut grid = Vec::new();
    for &g0 in &[0.45, 0.5, 0.54, 0.58, 0.62, 0.66] {
        for &zeta1 in &[0.008, 0.012, 0.02] {
            for &dcut_hz in &[5000.0, 6000.0] {
                for &a1_frac in &[0.02, 0.05, 0.1] {
                    for &a23 in &[0.004, 0.012] {
                        grid.push(Candidate {
                            g0,
                            zeta1,
                            dcut_hz,
                            a1_frac,
                            a23,
                        });
                    }
                }
            }
        }
    }
    eprintln!("{} candidates", grid.len());
    let mut results: Vec<Scored> = grid
        .par_iter()
        .filter_map(|c| {
            evaluate(c).map(|(cost, cells, rho)| Scored {
                candidate: *c,
                cost,
                cells,
                rho,
            })
        })
        .collect();
    results.sort_by(|a, b| a.cost.total_cmp(&b.cost));
    println!(
        "{} stable candidates; best 15 (cost = sum ln(ours/paper)^2 over 12 cells):",
        results.len()
    );
    for r in results.iter().take(15) {
        println!(
            "cost {:.3}  G(0) {} zeta1 {} derivative cutoff {} Hz alpha1/d {} alpha2+alpha3 {} 1/V  rho pid {:.4} ppfi {:.4}",
            r.cost,
            r.candidate.g0,
            r.candidate.zeta1,
            r.candidate.dcut_hz,
            r.candidate.a1_frac,
            r.candidate.a23,
            r.rho[0],
            r.rho[1]
        );
        for (i, row) in r.cells.iter().enumerate() {
            let p = TABLE1[i];
            println!(
                "    {:>3} Hz  PID MAX {:.2} ({:.2}) RMS {:.2} ({:.2})  PPF+I MAX {:.2} ({:.2}) RMS {:.2} ({:.2})",
                p.0, row[0], p.1, row[1], p.2, row[2], p.3, row[3], p.4
            );
        }
    }
    match evaluate_stage(&StageConfig::reference(), &Params::paper()) {
        Some((cost, _, rho)) => println!(
            "shipped reference stage: cost {cost:.3} (rank {} of {}), rho pid {:.4} ppfi {:.4}",
            results.iter().filter(|r| r.cost < cost).count() + 1,
            results.len(),
            rho[0],
            rho[1]
        ),
        None => println!("shipped reference stage: not admissible"),
    }
}
