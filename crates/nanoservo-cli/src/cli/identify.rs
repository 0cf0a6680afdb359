//! `nanoservo identify`: a linear model (zeros, poles, gain, delay) from a chirp record.

use super::{CliError, CliResult, choice};
use clap::Args;
use nanoservo::ident::{self, DEFAULT_ITERATIONS, Estimator};
use nanoservo::ident::{DelaySpec, IdentifiedModel, LinearSettings, ReadRecord};
use nanoservo::lti::C64;
use std::path::PathBuf;

/// Arguments of `identify`.
#[derive(Args, Debug)]
pub struct IdentifyArgs {
    /// The record and how to read it.
    #[command(flatten)]
    record: super::RecordArgs,
    /// Number of poles N, or `auto`: the simplest structure that fits (fit/complexity
    /// trade-off, see README).
    #[arg(long, default_value = "auto")]
    poles: String,
    /// Number of zeros M < N, or `auto`.
    #[arg(long, default_value = "auto")]
    zeros: String,
    /// Lower end of the band (Hz).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    fmin: f64,
    /// Upper end of the band (Hz).
    #[arg(long, default_value_t = 1500.0, allow_negative_numbers = true)]
    fmax: f64,
    /// Samples from the command column to the DAC, or `auto` (default): found from the data
    /// with the orders, 0..=4 (the project's loop and `nanoservo experiment` have 1; a DAQ
    /// that writes the command at the sample it is read, 0).
    #[arg(long, default_value = "auto")]
    delay_samples: String,
    /// Frequency-response estimator.
    #[arg(long, value_parser = choice(&Estimator::ALL, Estimator::name), default_value = "auto")]
    estimator: Estimator,
    /// Print one JSON object instead of the human report.
    #[arg(long)]
    pub json: bool,
    /// Write the model (TOML, loadable by `nanoservo::model::ModelFile`).
    #[arg(long)]
    out: Option<PathBuf>,
}

fn delay(s: &str) -> CliResult<DelaySpec> {
    if s == "auto" {
        return Ok(DelaySpec::Auto { max: 4 });
    }
    s.parse::<u32>()
        .ok()
        .filter(|d| *d <= 64)
        .map(DelaySpec::Samples)
        .ok_or_else(|| CliError::Flag {
            flag: "--delay-samples",
            value: s.to_string(),
            reason: "must be an integer in 0..=64 or `auto`".into(),
        })
}

fn order(flag: &'static str, s: &str) -> CliResult<Option<usize>> {
    if s == "auto" {
        return Ok(None);
    }
    s.parse::<usize>().map(Some).map_err(|_| CliError::Flag {
        flag,
        value: s.to_string(),
        reason: "must be a non-negative integer or `auto`".into(),
    })
}

pub fn run(a: &IdentifyArgs) -> CliResult {
    let settings = settings(a)?;
    // orders first: they do not need the file
    ident::check_settings(&settings, f64::INFINITY)?;
    let read = a.record.read()?;
    let origin = a.record.origin();
    let mut m = ident::identify(&read.record, &settings, &origin)?;
    super::reader_warnings_first(&read, &mut m.warnings);
    check_finite(&m, &origin)?;
    if let Some(out) = &a.out {
        m.to_file(&origin).write(out)?;
    }
    if a.json {
        let obj = nanoservo::front::json::identify(&m, &origin, Some(&read.source));
        out!("{obj}");
        return Ok(());
    }
    print_human(a, &settings, &read, &m, &origin)
}

/// The fit's settings from the flags (`--poles`, `--zeros`, then `--delay-samples` checked).
fn settings(a: &IdentifyArgs) -> CliResult<LinearSettings> {
    Ok(LinearSettings {
        poles: order("--poles", &a.poles)?,
        zeros: order("--zeros", &a.zeros)?,
        fmin_hz: a.fmin,
        fmax_hz: a.fmax,
        delay: delay(&a.delay_samples)?,
        iterations: DEFAULT_ITERATIONS,
        estimator: a.estimator,
    })
}

/// A fit whose figures are not finite is no fit (a noise-only record, a corrupted sample):
/// refused here whatever the reader let through, never written or printed as numbers.
fn check_finite(m: &IdentifiedModel, origin: &str) -> CliResult {
    let figures = [m.fit.median_rel_error, m.fit.max_rel_error, m.zpk.gain()]
        .into_iter()
        .chain(
            m.fit
                .bands
                .iter()
                .flat_map(|b| [b.median_rel_error, b.max_rel_error]),
        )
        .chain(
            m.zpk
                .poles()
                .iter()
                .chain(m.zpk.zeros())
                .flat_map(|r| [r.re, r.im]),
        );
    if figures.into_iter().any(|v| !v.is_finite()) {
        return Err(nanoservo::Error::NoSolution(format!(
            "{origin}: the fit's error figures or roots are not finite (a record of noise \
             only, or a corrupted sample): no model identified; check the record"
        ))
        .into());
    }
    Ok(())
}

/// The human report: the structure, the record, the estimate, the model, the fit, the checks.
fn print_human(
    a: &IdentifyArgs,
    settings: &LinearSettings,
    read: &ReadRecord,
    m: &IdentifiedModel,
    origin: &str,
) -> CliResult {
    out!(
        "nanoservo identify: {} poles, {} zeros{} on {}-{} Hz from {origin}",
        m.zpk.poles().len(),
        m.zpk.zeros().len(),
        match (settings.poles, settings.zeros) {
            (Some(_), Some(_)) => " (as asked)",
            _ => " (chosen from the data)",
        },
        a.fmin,
        a.fmax
    );
    out!("  record      {}", super::describe_source(read));
    print_estimate(m, settings)?;
    print_model(m)?;
    print_fit(m)?;
    if m.warnings.is_empty() {
        out!("  checks      no warning");
    }
    for w in &m.warnings {
        out!("  warning     {}", super::error::with_flags(w));
    }
    if let Some(out) = &a.out {
        out!("  wrote {}", out.display());
    }
    Ok(())
}

/// The frequency-response estimate and the delay chosen.
fn print_estimate(m: &IdentifiedModel, settings: &LinearSettings) -> CliResult {
    out!(
        "  estimate    {}: {} bins at {:.4} Hz ({} segment(s) of {} samples)",
        m.fit.estimator.name(),
        m.fit.points,
        m.fit.resolution_hz,
        m.fit.segments,
        m.fit.segment_len
    );
    let per_delay: Vec<String> = m
        .fit
        .delay_candidates
        .iter()
        .map(|(d, e)| format!("{d}: {e:.3e}"))
        .collect();
    out!(
        "  delay       {} sample(s) between the command column and the DAC ({}; smallest \
         weighted error per delay: {})",
        m.delay_samples,
        match settings.delay {
            DelaySpec::Auto { .. } => "found from the data",
            DelaySpec::Samples(_) => "as given",
        },
        per_delay.join(", ")
    );
    Ok(())
}

/// The model: its gain and sampling, then its poles and zeros.
fn print_model(m: &IdentifiedModel) -> CliResult {
    let dc = m.zpk.eval(C64::new(0.0, 0.0)).re;
    out!(
        "  model       G(s) = k prod(s - z)/prod(s - p), k = {:.6e}, G(0) = {dc:.5} V/V; \
         sampled: z^-{} ZOH{{G}} at {} Hz",
        m.zpk.gain(),
        m.delay_samples,
        m.sample_rate_hz
    );
    print_roots("pole", m.zpk.poles())?;
    print_roots("zero", m.zpk.zeros())
}

/// One line per real root or conjugate pair of `v`, called `name`.
fn print_roots(name: &str, v: &[C64]) -> CliResult {
    for r in v.iter().filter(|r| r.im >= 0.0) {
        let f = r.norm() / (2.0 * std::f64::consts::PI);
        if r.im == 0.0 {
            out!("    {name:5} real {:14.3} rad/s  ({f:10.2} Hz)", r.re);
        } else {
            out!(
                "    {name:5} pair {:14.3} ± {:12.3}j rad/s  ({f:10.2} Hz, zeta {:.5})",
                r.re,
                r.im,
                -r.re / r.norm()
            );
        }
    }
    Ok(())
}

/// The fit's error against the estimate, overall and per band.
fn print_fit(m: &IdentifiedModel) -> CliResult {
    out!(
        "  fit         relative error against the estimate: median {:.3} %, max {:.3} %",
        100.0 * m.fit.median_rel_error,
        100.0 * m.fit.max_rel_error
    );
    for b in &m.fit.bands {
        out!(
            "    {:8.1}-{:8.1} Hz: median {:.3} %, max {:.3} %, mean coherence {:.5}, noise {:.3} % ({} bins)",
            b.fmin_hz,
            b.fmax_hz,
            100.0 * b.median_rel_error,
            100.0 * b.max_rel_error,
            b.mean_coherence,
            100.0 * b.median_rel_std,
            b.points
        );
    }
    Ok(())
}
