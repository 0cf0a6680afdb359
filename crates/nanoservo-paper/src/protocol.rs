//! The paper's evaluation protocol, in one place: what section 5 runs, and nanoservo's
//! choices where it is silent. The rest of this crate reads these; the library below it does
//! not (its layers take frequencies and budgets as arguments).
//!
//! The triangle's amplitude and the metrics window are parameters (`[reference]` of
//! `data/default_parameters.toml`), since a user may change them.

use nanoservo::control::ControllerKind;

/// Table 1's triangle frequencies (Hz), section 5.3.
pub const FREQUENCIES_HZ: [f64; 3] = [25.0, 50.0, 100.0];

/// The frequency of the single-frequency experiments (Hz): Fig. 5's phase plane, Fig. 7's
/// robustness, the `Δ̄` measurement of section 4's numbers, and the step-cost benchmark. The
/// paper's Fig. 7 is at 50 Hz; the middle of Table 1's frequencies, and the library's default
/// reference frequency.
pub const SHOWCASE_FREQ_HZ: f64 = nanoservo::sim::ReferenceConfig::DEFAULT_FREQ_HZ;

/// Fig. 7's "disturbance increments" of the first mode's frequency and damping (%).
pub const INCREMENTS_PCT: [f64; 4] = [0.0, 5.0, 10.0, 20.0];

/// First-mode shifts of the sampled-loop analysis (%): Fig. 7's increments both ways.
pub const INCREMENTS_SIGNED_PCT: [f64; 6] = [-20.0, -10.0, -5.0, 5.0, 10.0, 20.0];

/// Evaluations per controller for the auto-tuned table (each: one run per frequency). A
/// nanoservo choice: enough for the differential evolution to converge on four knobs.
pub const TUNE_BUDGET: usize = 240;

/// Learning iterations of the learned-feedforward table and figure (beyond the paper): the
/// budget the learning acceptance states ("after at most 30 iterations").
pub const LEARN_ITERATIONS: u32 = 30;

/// Seed of the runs' sensor noise and of the searches.
pub const SEED: u64 = 1;

/// Stages a robust tuning scores on (the fair comparison's search). A nanoservo choice: 20
/// stages make the 95th percentile a statistic of the two worst, at 20 times the cost of a
/// plain tuning.
pub const ROBUST_SAMPLES: usize = 20;

/// Spread of the robust tuning's ensemble (%), the ensemble command's default.
pub const ROBUST_SPREAD_PCT: f64 = 10.0;

/// Seed of the robust tuning's ensemble: not [`ENSEMBLE_SEED`], so that the evaluation is on
/// stages the tuning never saw.
pub const ROBUST_SEED: u64 = 1001;

/// Stages of the evaluation ensembles.
pub const ENSEMBLE_SAMPLES: usize = 200;

/// Seed of the evaluation ensembles.
pub const ENSEMBLE_SEED: u64 = 1;

/// The headline ensemble's spread (%).
pub const ENSEMBLE_SPREAD_PCT: f64 = 10.0;

/// The spreads of the ensemble form of Fig. 7 (%): its "disturbance increments" become the
/// width of the distributions every parameter of the stage is drawn from.
pub const ENSEMBLE_SPREADS_PCT: [f64; 3] = [5.0, 10.0, 20.0];

/// The paper's Table 1 as printed (`data/paper_table1.csv`).
pub const PAPER_TABLE1_CSV: &str = include_str!("../data/paper_table1.csv");

/// The paper's `(rms, max)` (% of range) for a controller and frequency; `None` for a
/// controller beyond the paper or a frequency it does not print.
pub fn paper_cell(kind: ControllerKind, freq_hz: f64) -> Option<(f64, f64)> {
    let column = kind.spec().info().paper_column?;
    let mut lines = PAPER_TABLE1_CSV.lines();
    let header: Vec<&str> = lines.next()?.split(',').collect();
    let col = header.iter().position(|h| *h == column)?;
    let (mut rms, mut max) = (None, None);
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != header.len() || f[1].parse::<f64>().ok() != Some(freq_hz) {
            continue;
        }
        let v = f[col].parse::<f64>().ok();
        match f[0] {
            "rms_pct" => rms = v,
            "max_pct" => max = v,
            _ => {}
        }
    }
    Some((rms?, max?))
}
