//! `nanoservo track`.

use super::{CliResult, choice};
use clap::Args;
use nanoservo::analysis::LoopReport;
use nanoservo::control::smc::DesignSummary;
use nanoservo::control::{ControllerKind, SensingMode};
use nanoservo::error::Result;
use nanoservo::front::track::{self, TrackSetup, Tracked};
use nanoservo::learn::{self, LearnOutcome};
use nanoservo::sim::{RunOutcome, RunSpec, Shape};
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `track`.
#[derive(Args, Debug)]
pub struct TrackArgs {
    /// Controller.
    #[arg(long, value_parser = choice(&ControllerKind::ALL, ControllerKind::name))]
    controller: ControllerKind,
    /// Reference fundamental frequency (Hz).
    #[arg(long, allow_negative_numbers = true)]
    freq: f64,
    /// Reference amplitude, peak (µm); default from the parameters (2 µm, i.e. 4 µm peak-to-peak).
    #[arg(long, allow_negative_numbers = true)]
    amplitude: Option<f64>,
    /// Reference waveform.
    #[arg(long, value_parser = choice(&[Shape::Triangle, Shape::Sine, Shape::Rounded], Shape::name), default_value = "triangle")]
    reference: Shape,
    /// First-mode frequency and damping change (%), the paper's "disturbance increment".
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    mode1_shift: f64,
    /// Sliding-mode sensing: `measured` (sampled position only, as on hardware) or `ideal`
    /// (true derivative states of the design model, simulated as the plant).
    #[arg(long, value_parser = choice(&SensingMode::ALL, SensingMode::name), default_value = "measured")]
    sensing: SensingMode,
    /// Stage and parameter files.
    #[command(flatten)]
    setup: super::SetupArgs,
    /// What the controllers are designed from.
    #[command(flatten)]
    design: super::DesignArgs,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print one JSON object instead of the human report.
    #[arg(long)]
    pub json: bool,
    /// Write the time series (t, y_ref, y, e, u; SI units: s, m, m, m, V) to this CSV file.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Learned feedforward.
    #[command(flatten)]
    learning: super::LearnArgs,
}

pub fn run(a: &TrackArgs) -> CliResult {
    let base = a.setup.stage()?;
    let d = a.design.resolve(&a.setup, &base, &a.setup.stage_name())?;
    let params = &d.params;
    // the reference and the design checked, and the trace's size bounded, before running
    let (spec, _) = super::reference_run(
        a.freq,
        a.amplitude,
        a.reference,
        params,
        a.seed,
        a.csv.is_some(),
    )?;
    d.check_sensing(a.sensing)?;
    let learn = a.learning.spec();
    if a.csv.is_some() {
        check_csv_size(&spec, &base, learn.as_ref().map_or(0, |l| l.iterations))?;
    }
    let setup = TrackSetup {
        amplitude_um: a.amplitude,
        shape: a.reference,
        mode1_shift_pct: a.mode1_shift,
        sensing: a.sensing,
        seed: a.seed,
        record: a.csv.is_some(),
        learn,
        ..TrackSetup::new(a.controller, a.freq)
    };
    let t = track::run(&setup, params, &base, &d.stage)?;
    if let Some(path) = &a.csv {
        write_csv(path, &t.outcome)?;
    }
    if a.json {
        let obj = nanoservo::front::json::track(&t, &a.setup.stage_name(), &d);
        out!("{obj}");
    } else {
        print_human(a, &t, &d)?;
        for w in &t.warnings {
            out!("  warning     {w}");
        }
    }
    Ok(())
}

fn print_learning(l: &LearnOutcome) -> super::CliResult {
    let d = &l.design;
    let c = &d.convergence;
    out!(
        "  learning    {} iterations, gain {}, Q-bandwidth {:.0} Hz{}, learning filter {} taps \
         looking ahead {} samples, Q-filter {} taps",
        l.iterations.len().saturating_sub(1),
        d.gain,
        d.q_bandwidth_hz,
        if d.q_bandwidth_auto {
            format!(
                " (automatic: the highest keeping |Q (1 - L P_cl)| <= {} on every model)",
                learn::RHO_TARGET
            )
        } else {
            String::new()
        },
        d.l.taps().len(),
        d.lead_samples,
        d.params.q_filter().taps().len()
    );
    out!(
        "  models      {} ({})",
        match l.model_source {
            learn::ModelSource::Analytic => "analytic P/(1+KP)",
            learn::ModelSource::Simulated => "identified on a noise-free twin",
        },
        d.models.join(", ")
    );
    out!(
        "  convergence max |Q (1 - L P_cl)| {:.3} nominal, {:.3} worst ({} at {:.0} Hz)",
        c.max_nominal,
        c.max_worst,
        c.worst_model,
        c.worst_hz
    );
    let per: Vec<String> = l
        .iterations
        .iter()
        .map(|s| format!("{:.3}", s.max_pct))
        .collect();
    out!(
        "  MAX per iteration (%, 0 = before learning): {}",
        per.join(" ")
    );
    out!(
        "  after the last iteration: command {:.3} .. {:.3} V, feedforward peak {:.3} V",
        l.command_range_v.0,
        l.command_range_v.1,
        l.peak_feedforward_v
    );
    for w in l.warnings() {
        out!("  warning: {w}");
    }
    Ok(())
}

/// Most samples `--csv` writes: 2e6 (100 s of loop at 20 kHz), about 170 MB at
/// [`CSV_ROW_BYTES`]; a run at the simulator's 1e7-sample limit would write 850 MB and hold
/// five traces of it in memory.
const MAX_CSV_SAMPLES: f64 = 2e6;
/// Bytes of one CSV row (`{:.8e}` and `{:.10e}` fields, signs, separators).
const CSV_ROW_BYTES: f64 = 85.0;

/// Refuse a `--csv` run whose trace would exceed [`MAX_CSV_SAMPLES`] before running it.
fn check_csv_size(spec: &RunSpec, stage: &nanoservo::stage::StageConfig, learn: u32) -> CliResult {
    let rate = stage.timing.sample_rate_hz;
    // a run too long for the simulator is that error (naming --freq), not this one
    nanoservo::sim::check_run(rate, spec)?;
    let samples = nanoservo::sim::run_samples(rate, spec) + f64::from(learn) * rate / spec.freq_hz;
    if samples <= MAX_CSV_SAMPLES {
        return Ok(());
    }
    let show = nanoservo::error::show;
    Err(super::CliError::Flag {
        flag: "--csv",
        value: format!("({} samples)", show(samples.round())),
        reason: format!(
            "the time series would be {} samples, about {} MB, above the {} samples \
             ({} MB) --csv writes: raise --freq, or lower reference.warmup_periods / \
             measure_periods in --params (or --iterations)",
            show(samples.round()),
            show((samples * CSV_ROW_BYTES / 1e6).round()),
            show(MAX_CSV_SAMPLES),
            show((MAX_CSV_SAMPLES * CSV_ROW_BYTES / 1e6).round()),
        ),
    })
}

fn write_csv(path: &PathBuf, out: &RunOutcome) -> Result<()> {
    let io = |source| nanoservo::Error::Io {
        action: "write",
        path: path.clone(),
        source,
    };
    let tr = out
        .trace
        .as_ref()
        .expect("trace recorded when --csv is given");
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).map_err(|source| {
        nanoservo::Error::Io {
            action: "create",
            path: path.clone(),
            source,
        }
    })?);
    writeln!(w, "t,y_ref,y,e,u").map_err(io)?;
    for i in 0..tr.t.len() {
        writeln!(
            w,
            "{:.8e},{:.10e},{:.10e},{:.10e},{:.8e}",
            tr.t[i], tr.y_ref[i], tr.y[i], tr.e[i], tr.u[i]
        )
        .map_err(io)?;
    }
    w.flush().map_err(io)
}

fn fmt_opt(v: Option<f64>, unit: &str, f: Option<f64>) -> String {
    match (v, f) {
        (Some(v), Some(f)) => format!("{v:.1} {unit} at {f:.0} Hz"),
        _ => "none (no crossing)".into(),
    }
}

/// The human report: the design, the run, its errors and command, the margins.
fn print_human(a: &TrackArgs, t: &Tracked, d: &super::Design) -> super::CliResult {
    out!(
        "nanoservo track: {} on {}",
        a.controller.name(),
        a.setup.stage_name()
    );
    if d.name != a.setup.stage_name() {
        out!("  design from {}", d.name);
    }
    super::print_start(d)?;
    if let Some(dm) = &t.design_model {
        print_design_model(dm)?;
    }
    print_run(a, t)?;
    if let Some(l) = t.learned.as_ref() {
        print_learning(l)?;
    }
    print_outcome(&t.outcome, t.learned.is_some())?;
    if let Some(m) = t.margins.as_ref() {
        print_margins(m)?;
    }
    Ok(())
}

/// What the sliding-mode design used: its poles and zeros (Hz), gain and delay.
fn print_design_model(dm: &DesignSummary) -> super::CliResult {
    let hz = |v: &[[f64; 2]]| {
        v.iter()
            .filter(|r| r[1] >= 0.0)
            .map(|r| {
                format!(
                    "{:.1} Hz",
                    (r[0] * r[0] + r[1] * r[1]).sqrt() / (2.0 * std::f64::consts::PI)
                )
            })
            .collect::<Vec<_>>()
    };
    let zeros = hz(&dm.zeros);
    out!(
        "  design      poles at {}, zeros of B(s) {}, static gain {:.4} um/V, delay {} sample(s)",
        hz(&dm.poles).join(", "),
        if zeros.is_empty() {
            "none".to_string()
        } else {
            zeros.join(", ")
        },
        dm.static_gain_m_per_v * 1e6,
        dm.delay_samples
    );
    Ok(())
}

/// The run: the reference, the sensing, the first-mode shift, the window.
fn print_run(a: &TrackArgs, t: &Tracked) -> super::CliResult {
    let (amp_um, spec, out) = (t.amplitude_um, &t.spec, &t.outcome);
    out!(
        "  reference   {}, {} Hz, {} um peak ({} um peak-to-peak) about y0 = {:.3} um",
        a.reference.name(),
        a.freq,
        amp_um,
        2.0 * amp_um,
        out.y0_m * 1e6
    );
    if let Some(n) = t.order {
        out!(
            "  sensing     {}, design order {n}{}",
            a.sensing.name(),
            if a.sensing == SensingMode::Ideal {
                " (plant: the design model with the stage's converters, limits and hysteresis)"
            } else {
                ""
            }
        );
    }
    if a.mode1_shift != 0.0 {
        out!(
            "  first mode  frequency and damping x {:.3}",
            1.0 + a.mode1_shift / 100.0
        );
    }
    out!(
        "  window      {} periods after {} warm-up periods{} ({} samples in all), seed {}",
        spec.measure_periods,
        spec.warmup_periods,
        t.learned.as_ref().map_or(String::new(), |l| format!(
            " and {} learning iterations",
            l.iterations.len().saturating_sub(1)
        )),
        out.samples,
        a.seed
    );
    Ok(())
}

/// The outcome: the errors (eq. 57, 58), the command, the faults.
fn print_outcome(out: &RunOutcome, learned: bool) -> super::CliResult {
    out!(
        "  error       RMS {:.3} %   MAX {:.3} %   (eq. 57, 58; measured position{})",
        out.metrics.rms_pct,
        out.metrics.max_pct,
        if learned {
            "; after the last iteration"
        } else {
            ""
        }
    );
    out!(
        "              RMS {:.3} %   MAX {:.3} %   (true position)",
        out.metrics_true.rms_pct,
        out.metrics_true.max_pct
    );
    out!(
        "  command     mean {:.3} V, peak-to-peak {:.3} V",
        out.u_mean_v,
        out.u_pp_v
    );
    let f = out.faults;
    out!(
        "  faults      DAC clipped {}, amplifier saturated {}, ADC clipped {} (samples)",
        f.dac_clipped,
        f.amplifier_saturated,
        f.adc_clipped
    );
    Ok(())
}

/// The linearised loop's margins at the three hysteresis slopes.
pub fn print_margins(m: &[LoopReport; 3]) -> super::CliResult {
    out!("  linearised loop (hysteresis slope lowest / at h = 0 / highest):");
    for r in m {
        out!(
            "    slope {:.4} um/V, plant DC gain {:.3}: GM {}, PM {}, closed-loop |pole| max {:.4} ({})",
            r.hysteresis_slope_m_per_v * 1e6,
            r.plant_dc_gain,
            fmt_opt(r.gain_margin_db, "dB", r.gain_margin_hz),
            fmt_opt(r.phase_margin_deg, "deg", r.phase_margin_hz),
            r.spectral_radius,
            if r.stable() { "stable" } else { "UNSTABLE" }
        );
    }
    Ok(())
}
