//! `nanoservo identify-hysteresis`: a Bouc-Wen element from a quasi-static record.

use super::CliResult;
use clap::Args;
use nanoservo::ident::{
    HysteresisModel, HysteresisSettings, ReadRecord, Record, identify_hysteresis,
};
use std::path::PathBuf;

/// Arguments of `identify-hysteresis`.
#[derive(Args, Debug)]
pub struct IdentifyHysteresisArgs {
    /// The record (quasi-static) and how to read it.
    #[command(flatten)]
    record: super::RecordArgs,
    /// Print one JSON object instead of the human report.
    #[arg(long)]
    pub json: bool,
    /// Write the element (TOML, loadable by `nanoservo::model::HysteresisFile`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Differential-evolution seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

pub fn run(a: &IdentifyHysteresisArgs) -> CliResult {
    let read = a.record.read()?;
    let origin = a.record.origin();
    let mut m = fit(&read.record, a.seed, &origin, !a.json)?;
    super::reader_warnings_first(&read, &mut m.warnings);
    check_usable(&m, &origin)?;
    if let Some(out) = &a.out {
        m.to_file(&origin).write(out)?;
    }
    if a.json {
        let obj = nanoservo::front::json::hysteresis(&m, &origin, Some(&read.source));
        out!("{obj}");
        return Ok(());
    }
    print_human(a, &read, &m, &origin)
}

/// The differential-evolution fit of `record`, with a progress bar on a terminal (none under
/// `--json`, as every command's).
fn fit(
    record: &Record,
    seed: u64,
    origin: &str,
    shown: bool,
) -> nanoservo::Result<HysteresisModel> {
    let settings = HysteresisSettings::with_seed(seed);
    let total = settings.generations as u64 + 1;
    let bar = super::progress::bar("differential evolution", "generations", total, shown);
    let result = identify_hysteresis(record, settings, origin, &|_| bar.inc(1));
    bar.finish_and_clear();
    result
}

/// A fit whose figures are not finite is no fit (a noise-only record, a corrupted sample),
/// and an element without a positive small-signal slope is no stage: refused here whatever
/// the reader let through, never written or printed as numbers.
fn check_usable(m: &HysteresisModel, origin: &str) -> CliResult {
    let p = m.params;
    let figures = [
        m.fit.rms_error_pct,
        m.fit.max_error_pct,
        m.fit.output_range_v,
        m.offset_v,
        m.h0_v,
        m.u0_v,
    ];
    if figures.iter().any(|v| !v.is_finite()) {
        return Err(nanoservo::Error::NoSolution(format!(
            "{origin}: the fit's error figures are not finite (a record of noise only, or a \
             corrupted sample): no element identified; check the record"
        ))
        .into());
    }
    if p.alpha1() >= p.d() {
        return Err(nanoservo::Error::NoSolution(format!(
            "{origin}: the fitted element has alpha1 = {} >= d = {} (no positive slope at \
             h = 0: the record shows no usable input-output relation); check the record",
            nanoservo::error::show(p.alpha1()),
            nanoservo::error::show(p.d())
        ))
        .into());
    }
    Ok(())
}

/// The human report: the record, the element, the fit, the search, the checks.
fn print_human(
    a: &IdentifyHysteresisArgs,
    read: &ReadRecord,
    m: &HysteresisModel,
    origin: &str,
) -> CliResult {
    let p = m.params;
    out!("nanoservo identify-hysteresis: Bouc-Wen (eq. 2) from {origin}");
    out!("  record      {}", super::describe_source(read));
    out!(
        "  element     y = c + d u - h, dh = a1 du - a2 |du| h - a3 du |h| (u amplifier-input V, y sensor V)"
    );
    out!(
        "              d = {:.6} V/V, alpha1 = {:.6} V/V, alpha2 = {:.6} 1/V, alpha3 = {:.6} 1/V",
        p.d(),
        p.alpha1(),
        p.alpha2(),
        p.alpha3()
    );
    out!(
        "              c = {:.6} V, h = {:.6} V at u = {:.6} V (first sample)",
        m.offset_v,
        m.h0_v,
        m.u0_v
    );
    out!(
        "  loop fit    RMS {:.4} %, max {:.4} % of the output range {:.4} V",
        m.fit.rms_error_pct,
        m.fit.max_error_pct,
        m.fit.output_range_v
    );
    out!(
        "  search      differential evolution, current-to-best/1/bin, population {}, {} \
         generations ({} evaluations on {} samples), seed {}",
        m.fit.population,
        m.fit.generations,
        m.fit.evaluations,
        m.fit.points_used,
        m.fit.seed
    );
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
