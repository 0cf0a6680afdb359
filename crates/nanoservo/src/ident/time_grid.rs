//! The time axis of a record: timestamps checked against a uniform grid (with a tolerance for
//! jitter) and the sample rate taken from them, for every way a record is read (a file's
//! time column, sampled arrays).

use crate::error::{Error, Result};

/// Largest deviation of a time stamp from the least-squares uniform grid, as a fraction of
/// the sample period: a quarter period keeps every sample in its own slot of the grid.
pub(crate) const JITTER_TOLERANCE: f64 = 0.25;

/// Sample rates a record may have (Hz): the loop rates a stage file accepts.
pub(crate) const SAMPLE_RATE_RANGE_HZ: (f64, f64) = (100.0, 1.0e7);

/// An [`Error::Record`] of `file` (at `line`, when known).
pub(super) fn record_err(file: &str, line: Option<usize>, message: String) -> Error {
    Error::Record {
        file: file.to_string(),
        line,
        message,
    }
}

/// A period whose rate is within 1e-9 of a rate of nine significant digits (25 kHz from
/// timestamps printed as multiples of 4e-5 s) is that rate's: the least-squares slope of
/// printed timestamps carries their rounding.
fn snap_period(dt: f64) -> f64 {
    1.0 / snap_rate(1.0 / dt)
}

/// A rate within 1e-9 of a rate of nine significant digits is that rate.
pub(crate) fn snap_rate(fs: f64) -> f64 {
    if !(fs.is_finite() && fs > 0.0) {
        return fs;
    }
    let mag = 10f64.powf(fs.log10().floor() - 8.0);
    let round = (fs / mag).round() * mag;
    if ((round - fs) / fs).abs() < 1e-9 {
        round
    } else {
        fs
    }
}

/// `(t0, period, rms and largest deviation in periods)` of increasing timestamps on a uniform
/// grid (least-squares line through `t` against the sample number); `at(k)` locates sample
/// `k` in errors: its line, how to name its time (`column `t``, `t[3]`) and where it is
/// (`line 7`, `t[3]`).
pub(super) fn time_grid(
    t: &[f64],
    at: &dyn Fn(usize) -> (Option<usize>, String, String),
    origin: &str,
) -> Result<(f64, f64, f64, f64)> {
    for k in 1..t.len() {
        if t[k] <= t[k - 1] {
            let (line, name, _) = at(k);
            return Err(record_err(
                origin,
                line,
                format!(
                    "{name}: time {} does not increase (previous {})",
                    t[k],
                    t[k - 1]
                ),
            ));
        }
    }
    let n = t.len() as f64;
    let km = (n - 1.0) / 2.0;
    let tm = t.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (k, &v) in t.iter().enumerate() {
        let x = k as f64 - km;
        sxy += x * (v - tm);
        sxx += x * x;
    }
    let dt = snap_period(sxy / sxx);
    let t0 = tm - km * dt;
    let (mut ss, mut worst, mut worst_k) = (0.0f64, 0.0f64, 0);
    for (k, &v) in t.iter().enumerate() {
        let dev = (v - (t0 + k as f64 * dt)) / dt;
        ss += dev * dev;
        if dev.abs() > worst {
            worst = dev.abs();
            worst_k = k;
        }
    }
    if worst > JITTER_TOLERANCE {
        // a missing sample shows as a step of two periods
        let gap = (1..t.len())
            .map(|k| (t[k] - t[k - 1]) / dt)
            .enumerate()
            .find(|(_, g)| *g > 1.5);
        let why = match gap {
            Some((k, g)) => format!(
                "a gap of {g:.2} periods before {} (samples missing?)",
                at(k + 1).2
            ),
            None => format!("time {} is {:.2} periods off the grid", t[worst_k], worst),
        };
        let (line, name, _) = at(worst_k);
        return Err(record_err(
            origin,
            line,
            format!(
                "{name}: sampling is not uniform: {why} of period {} (tolerance {} of \
                 a period)",
                crate::error::show(dt),
                JITTER_TOLERANCE
            ),
        ));
    }
    Ok((t0, dt, (ss / n).sqrt(), worst))
}
