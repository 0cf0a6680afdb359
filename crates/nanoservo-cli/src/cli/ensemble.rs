//! `nanoservo ensemble`: every controller, designed for the nominal stage, over plausible
//! stages drawn around it.

use super::{CliResult, choice};
use clap::Args;
use nanoservo::control::ControllerKind;
use nanoservo::front::{EnsembleRequest, json};
use nanoservo::sim::ReferenceConfig;

/// Arguments of `ensemble`.
#[derive(Args, Debug)]
pub struct EnsembleArgs {
    /// Stages drawn.
    #[arg(long, default_value_t = 200)]
    samples: usize,
    /// Spread of the distributions (%): modal frequencies and the static gain +-PCT, dampings
    /// and sensor noise log-uniform, hysteresis +-2 PCT, amplifier and sensor bandwidths +-PCT.
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    spread: f64,
    /// Controllers (comma-separated or repeated); default: all.
    #[arg(long, value_delimiter = ',', value_parser = choice(&ControllerKind::ALL, ControllerKind::name))]
    controllers: Vec<ControllerKind>,
    /// Triangle frequencies (Hz); repeat for several.
    #[arg(long = "freq", default_values_t = [ReferenceConfig::DEFAULT_FREQ_HZ], allow_negative_numbers = true)]
    freqs: Vec<f64>,
    /// Seed of the draws and of the runs' noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Percentage of stages with one more sample of computational delay.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    extra_delay: f64,
    /// Stage and parameter files (the nominal stage the others are drawn around; the
    /// parameters of every controller, default: the paper's, scaled for the design stage).
    #[command(flatten)]
    setup: super::SetupArgs,
    /// What the controllers are designed from (default: the nominal stage).
    #[command(flatten)]
    design: super::DesignArgs,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &EnsembleArgs) -> CliResult {
    let request = EnsembleRequest {
        samples: a.samples,
        spread_pct: a.spread,
        seed: a.seed,
        extra_delay_pct: a.extra_delay,
        controllers: a.controllers.clone(),
        freqs_hz: a.freqs.clone(),
    };
    request.check()?;
    let stage = a.setup.stage()?;
    let d = a.design.resolve(&a.setup, &stage, &a.setup.stage_name())?;
    let bar = super::progress::bar("ensemble", "runs", request.runs() as u64, !a.json);
    let e = request.run(&stage, &d, &|done, _| bar.set_position(done as u64))?;
    bar.finish_and_clear();
    if a.json {
        out!(
            "{}",
            json::ensemble(&request, &a.setup.stage_name(), &d, &e)
        );
        return Ok(());
    }
    let spec = request.spec();
    out!(
        "nanoservo ensemble: {} stages around {}, spread {} %, seed {} (measured sensing; every \
         controller designed for the nominal stage)",
        a.samples,
        a.setup.stage_name(),
        a.spread,
        a.seed
    );
    if d.name != a.setup.stage_name() {
        out!("  design from {}", d.name);
    }
    super::print_start(&d)?;
    for dist in spec.distributions() {
        out!("  {dist}");
    }
    out!();
    out!(
        "| controller | freq (Hz) | holds | MAX median | MAX p95 | RMS median | RMS p95 |\n|---|---|---|---|---|---|---|"
    );
    let f = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
    for s in &e.stats {
        out!(
            "| {} | {} | {:.1} % | {} | {} | {} | {} |",
            s.controller.label(),
            s.freq_hz,
            100.0 * s.fraction_stable,
            f(s.max_pct_median),
            f(s.max_pct_p95),
            f(s.rms_pct_median),
            f(s.rms_pct_p95)
        );
    }
    out!("(MAX and RMS in % of the reference range, over the stages on which the loop holds)");
    for w in &e.warnings {
        out!("warning: {w}");
    }
    Ok(())
}
