//! `nanoservo identify`: a linear model (zeros, poles, gain) from a chirp record.

use super::{CliError, CliResult, choice};
use clap::Args;
use nanoservo::ident::frf::Estimator;
use nanoservo::ident::linear_model::{self, DEFAULT_ITERATIONS};
use nanoservo::ident::{DelaySpec, LinearSettings, Record};
use nanoservo::lti::C64;
use std::path::PathBuf;

/// Arguments of `identify`.
#[derive(Args, Debug)]
pub struct IdentifyArgs {
    /// Record (CSV with columns t, u, y: s, amplifier-input V, sensor V).
    #[arg(long)]
    data: PathBuf,
    /// Number of poles N.
    #[arg(long)]
    poles: usize,
    /// Number of zeros M < N.
    #[arg(long)]
    zeros: usize,
    /// Lower end of the band (Hz).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    fmin: f64,
    /// Upper end of the band (Hz).
    #[arg(long, default_value_t = 1500.0, allow_negative_numbers = true)]
    fmax: f64,
    /// Samples from the command column to the DAC (1 in the project's loop: y_k is read, then
    /// u_k written for the next tick), or `auto`: fit 0..=4 and keep the largest delay whose
    /// error is within 1.2 times the smallest. A delay is not identifiable in band (the model
    /// trades it against lag): `auto` gives a sampled model that fits, the true delay a G that
    /// is the continuous plant.
    #[arg(long, default_value = "1")]
    delay_samples: String,
    /// Frequency-response estimator.
    #[arg(long, value_parser = choice(&Estimator::ALL, Estimator::name), default_value = "auto")]
    estimator: Estimator,
    /// Print one JSON object instead of the human report.
    #[arg(long)]
    json: bool,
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

pub fn run(a: &IdentifyArgs) -> CliResult {
    let settings = LinearSettings {
        poles: a.poles,
        zeros: a.zeros,
        fmin_hz: a.fmin,
        fmax_hz: a.fmax,
        delay: delay(&a.delay_samples)?,
        iterations: DEFAULT_ITERATIONS,
        estimator: a.estimator,
    };
    // orders first: they do not need the file
    linear_model::check_settings(&settings, f64::INFINITY)?;
    let record = Record::from_csv_file(&a.data)?;
    let origin = a.data.display().to_string();
    let m = linear_model::identify(&record, &settings, &origin)?;
    // a fit whose figures are not finite is no fit (a noise-only record, a corrupted sample):
    // refused here whatever the reader let through, never written or printed as numbers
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
    if let Some(out) = &a.out {
        m.to_file(&origin).write(out)?;
    }
    let roots = |v: &[C64]| v.iter().map(|r| [r.re, r.im]).collect::<Vec<_>>();
    let dc = m.zpk.eval(C64::new(0.0, 0.0)).re;
    if a.json {
        let obj = serde_json::json!({
            "poles": roots(m.zpk.poles()),
            "zeros": roots(m.zpk.zeros()),
            "gain": m.zpk.gain(),
            "dc_gain": dc,
            "delay_samples": m.delay_samples,
            "sample_rate_hz": m.sample_rate_hz,
            "fmin_hz": m.fmin_hz,
            "fmax_hz": m.fmax_hz,
            "median_rel_error": m.fit.median_rel_error,
            "max_rel_error": m.fit.max_rel_error,
            "bands": m.fit.bands,
            "estimator": m.fit.estimator,
            "points": m.fit.points,
            "resolution_hz": m.fit.resolution_hz,
            "segment_len": m.fit.segment_len,
            "segments": m.fit.segments,
            "iterations": m.fit.iterations,
            "delay_candidates": m.fit.delay_candidates,
            "cancelling_pairs": m.fit.cancelling_pairs,
            "record": origin,
        });
        out!("{obj}");
        return Ok(());
    }
    out!(
        "nanoservo identify: {} poles, {} zeros on {}-{} Hz from {origin}",
        a.poles,
        a.zeros,
        a.fmin,
        a.fmax
    );
    out!(
        "  estimate    {}: {} bins at {:.4} Hz ({} segment(s) of {} samples)",
        m.fit.estimator.name(),
        m.fit.points,
        m.fit.resolution_hz,
        m.fit.segments,
        m.fit.segment_len
    );
    out!(
        "  model       G(s) = k prod(s - z)/prod(s - p), k = {:.6e}, G(0) = {dc:.5} V/V; \
         sampled: z^-{} ZOH{{G}} at {} Hz",
        m.zpk.gain(),
        m.delay_samples,
        m.sample_rate_hz
    );
    let table = |name: &str, v: &[C64]| -> CliResult {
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
    };
    table("pole", m.zpk.poles())?;
    table("zero", m.zpk.zeros())?;
    out!(
        "  fit         relative error against the estimate: median {:.3} %, max {:.3} %",
        100.0 * m.fit.median_rel_error,
        100.0 * m.fit.max_rel_error
    );
    for b in &m.fit.bands {
        out!(
            "    {:8.1}-{:8.1} Hz: median {:.3} %, max {:.3} %, mean coherence {:.5} ({} bins)",
            b.fmin_hz,
            b.fmax_hz,
            100.0 * b.median_rel_error,
            100.0 * b.max_rel_error,
            b.mean_coherence,
            b.points
        );
    }
    let c = &m.fit.cancelling_pairs;
    if !c.is_empty() {
        let list: Vec<String> = c
            .iter()
            .map(|p| format!("{:.2} Hz ({:.1e})", p.freq_hz, p.effect))
            .collect();
        out!(
            "  note        {} pole-zero pair(s) nearly cancel, at {}: the data are fitted as \
             well by fewer poles and zeros",
            c.len(),
            list.join(", ")
        );
    }
    if let Some(out) = &a.out {
        out!("  wrote {}", out.display());
    }
    Ok(())
}
