//! `nanoservo experiment chirp|hysteresis`: open-loop identification experiments on the
//! virtual stage, written as `t,u,y` records.

use super::{CliResult, choice};
use clap::{Args, Subcommand};
use nanoservo::error::Result;
use nanoservo::ident::run_chirp_with;
use nanoservo::ident::{Chirp, HysteresisCycle, Record, Sweep, run_hysteresis};
use nanoservo::stage::{Faults, StageConfig};
use std::path::PathBuf;

/// Arguments of `experiment`.
#[derive(Args, Debug)]
pub struct ExperimentArgs {
    #[command(subcommand)]
    kind: ExperimentKind,
}

#[derive(Subcommand, Debug)]
enum ExperimentKind {
    /// Swept sine about the bias (paper section 2.2): frequency response.
    Chirp(ChirpArgs),
    /// Slow cycles of growing amplitude (section 3.2): hysteresis loops.
    Hysteresis(HysteresisArgs),
}

/// Arguments of `experiment chirp`.
#[derive(Args, Debug)]
struct ChirpArgs {
    /// Record file (CSV t,u,y).
    #[arg(long)]
    out: PathBuf,
    /// Sweep duration (s).
    #[arg(long, default_value_t = 12.0, allow_negative_numbers = true)]
    duration: f64,
    /// Sweep law.
    #[arg(long, value_parser = choice(&Sweep::ALL, Sweep::name), default_value = "linear")]
    sweep: Sweep,
    /// Amplitude at the amplifier input (V), about the stage's bias.
    #[arg(long, default_value_t = 0.2, allow_negative_numbers = true)]
    amplitude: f64,
    /// Start frequency (Hz).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    fmin: f64,
    /// End frequency (Hz).
    #[arg(long, default_value_t = 1500.0, allow_negative_numbers = true)]
    fmax: f64,
    /// Stage file (TOML) instead of the embedded reference stage.
    #[arg(long)]
    stage: Option<PathBuf>,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Record layout: `csv` (`t,u,y` in s and V) or `labview` (a LabVIEW-style tab file with
    /// a preamble, time in ms and voltages in mV, as a lab's DAQ writes it).
    #[arg(long, value_parser = ["csv", "labview"], default_value = "csv")]
    format: String,
    /// Skip the preconditioning sweep and rest (the record then starts straight after
    /// settling, its hysteresis state drifting through the sweep, as on a stage driven
    /// without one).
    #[arg(long)]
    no_precondition: bool,
}

/// Arguments of `experiment hysteresis`.
#[derive(Args, Debug)]
struct HysteresisArgs {
    /// Record file (CSV t,u,y).
    #[arg(long)]
    out: PathBuf,
    /// Largest amplitude about the bias (V); default 90 % of the room to the command range.
    #[arg(long, allow_negative_numbers = true)]
    amplitude: Option<f64>,
    /// Period of one cycle (s).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    period: f64,
    /// Amplitude levels (A/levels, 2A/levels, ..., A), two periods each.
    #[arg(long, default_value_t = 4)]
    levels: u32,
    /// Stage file (TOML) instead of the embedded reference stage.
    #[arg(long)]
    stage: Option<PathBuf>,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Record layout: `csv` (`t,u,y` in s and V) or `labview` (a LabVIEW-style tab file with
    /// a preamble, time in ms and voltages in mV, as a lab's DAQ writes it).
    #[arg(long, value_parser = ["csv", "labview"], default_value = "csv")]
    format: String,
}

fn stage(path: &Option<PathBuf>) -> Result<StageConfig> {
    match path {
        Some(p) => StageConfig::from_file(p),
        None => Ok(StageConfig::reference()),
    }
}

pub fn run(a: &ExperimentArgs) -> CliResult {
    match &a.kind {
        ExperimentKind::Chirp(c) => {
            let st = stage(&c.stage)?;
            let chirp = Chirp {
                fmin_hz: c.fmin,
                fmax_hz: c.fmax,
                amplitude_v: c.amplitude,
                duration_s: c.duration,
                sweep: c.sweep,
            };
            let (rec, faults) = run_chirp_with(&st, c.seed, &chirp, !c.no_precondition)?;
            write(&rec, &c.out, &c.format)?;
            out!(
                "nanoservo experiment chirp: {} sweep {}-{} Hz over {} s, {} V about the bias \
                 {} V (precondition: {}; recorded: rest, sweep, rest)",
                c.sweep.name(),
                c.fmin,
                c.fmax,
                c.duration,
                c.amplitude,
                st.operating_point.bias_v,
                if c.no_precondition {
                    "none"
                } else {
                    "the sweep once, then rest"
                }
            );
            report(&c.out, &rec, faults)?;
        }
        ExperimentKind::Hysteresis(h) => {
            let st = stage(&h.stage)?;
            let mut cycle = HysteresisCycle::for_stage(&st);
            if let Some(a) = h.amplitude {
                cycle.amplitude_v = a;
            }
            cycle.period_s = h.period;
            cycle.levels = h.levels;
            let (rec, faults) = run_hysteresis(&st, h.seed, &cycle)?;
            write(&rec, &h.out, &h.format)?;
            let b = st.operating_point.bias_v;
            out!(
                "nanoservo experiment hysteresis: {} levels x {} periods of {} s, up to {} V \
                 about the bias {b} V ({:.3}-{:.3} V), from the virgin curve at the bias",
                cycle.levels,
                cycle.periods_per_level,
                cycle.period_s,
                cycle.amplitude_v,
                b - cycle.amplitude_v,
                b + cycle.amplitude_v
            );
            report(&h.out, &rec, faults)?;
        }
    }
    Ok(())
}

fn write(rec: &Record, path: &std::path::Path, format: &str) -> Result<()> {
    match format {
        "labview" => rec.write_labview(path),
        _ => rec.write_csv(path),
    }
}

fn report(path: &std::path::Path, rec: &Record, f: Faults) -> super::CliResult {
    out!(
        "  wrote {}: {} samples ({:.3} s at {} Hz)",
        path.display(),
        rec.len(),
        rec.duration_s(),
        rec.sample_rate_hz()
    );
    out!(
        "  faults      DAC clipped {}, amplifier saturated {}, ADC clipped {} (samples)",
        f.dac_clipped,
        f.amplifier_saturated,
        f.adc_clipped
    );
    Ok(())
}
