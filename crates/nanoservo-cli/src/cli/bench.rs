//! `nanoservo bench`.

use super::{CliError, CliResult};

/// Fewest steps per controller `bench` accepts.
const MIN_STEPS: usize = 100_000;
/// Most steps per controller: 10 times the default, about half a minute over the eight
/// controller and sensing cases for the costliest (1e13 tried to allocate 80 GB before).
const MAX_STEPS: usize = 2_000_000;
use crate::bench;
use clap::Args;
use nanoservo::control::{ControllerKind, SensingMode};
use nanoservo::sim::ReferenceConfig;

/// Arguments of `bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Steps per controller (100000 to 2000000: the median is over batches of 1000).
    #[arg(long, default_value_t = 200_000)]
    steps: usize,
    /// Stage and parameter files (default: the reference stage; the paper's parameters,
    /// scaled for another stage).
    #[command(flatten)]
    setup: super::SetupArgs,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &BenchArgs) -> CliResult {
    let stage = a.setup.stage()?;
    let params = super::DesignArgs::default()
        .resolve(&a.setup, &stage, &a.setup.stage_name())?
        .params;
    if a.steps < MIN_STEPS {
        return Err(CliError::Flag {
            flag: "--steps",
            value: a.steps.to_string(),
            reason: format!(
                "need at least {MIN_STEPS} steps per controller (the median is taken over \
                 batches of 1000 steps; fewer give a figure dominated by timer noise)"
            ),
        });
    }
    if a.steps > MAX_STEPS {
        return Err(CliError::Flag {
            flag: "--steps",
            value: a.steps.to_string(),
            reason: format!(
                "at most {MAX_STEPS} steps per controller (the median is already stable at \
                 the default 200000)"
            ),
        });
    }
    let steps = a.steps;
    let mut step_ns = serde_json::Map::new();
    let mut detail = Vec::new();
    let mut skipped = Vec::new();
    let stage_given = stage != nanoservo::stage::StageConfig::reference();
    for kind in ControllerKind::ALL {
        for &mode in bench::sensing_modes(kind) {
            let (inputs, c) = match bench::record(
                kind,
                &params,
                &stage,
                mode,
                20,
                ReferenceConfig::DEFAULT_FREQ_HZ,
            ) {
                Ok(r) => r,
                // the paper's order-10 ideal-sensing design needs a stage with ten poles; on
                // another stage that row is left out and said so
                Err(e) if mode == SensingMode::Ideal && stage_given => {
                    skipped.push(format!("{} (ideal sensing): {e}", kind.name()));
                    continue;
                }
                Err(e) => return Err(e.into()),
            };
            let ns = bench::step_cost_ns(&c, &inputs, steps);
            let order = kind
                .is_sliding_mode()
                .then(|| nanoservo::control::smc::design_order(&params, mode));
            if mode == SensingMode::Ideal || !kind.is_sliding_mode() {
                step_ns.insert(kind.name().to_string(), serde_json::json!(ns));
            }
            detail.push(serde_json::json!({"controller": kind.name(), "sensing": mode, "order": order, "step_ns": ns}));
        }
    }
    let rate = bench::simulation_rate(
        ControllerKind::Fotsmc,
        &params,
        &stage,
        SensingMode::Measured,
        ReferenceConfig::DEFAULT_FREQ_HZ,
    )?;
    // what makes the figures something other than this machine's cost of the optimised loop
    let mut warnings: Vec<String> = skipped
        .iter()
        .map(|s| format!("not measured: {s}"))
        .collect();
    if cfg!(debug_assertions) {
        warnings.push(
            "an unoptimised (debug) build: the costs are not those of the loop as deployed; \
             build with --release"
                .into(),
        );
    }
    if a.json {
        let doc = serde_json::json!({
            "step_ns": step_ns,
            "sim_samples_per_s": rate,
            "detail": detail,
            "steps_per_controller": steps,
            "skipped": skipped,
        });
        out!(
            "{}",
            nanoservo::front::json::document("bench", doc, &warnings)
        );
    } else {
        out!(
            "Median cost of one control step ({steps} steps each, replayed closed-loop inputs, {} Hz triangle):",
            ReferenceConfig::DEFAULT_FREQ_HZ
        );
        for d in &detail {
            out!(
                "  {:<9} {:<9} order {:<4} {:8.1} ns",
                d["controller"].as_str().unwrap_or(""),
                d["sensing"].as_str().unwrap_or(""),
                d["order"]
                    .as_u64()
                    .map_or("-".to_string(), |o| o.to_string()),
                d["step_ns"].as_f64().unwrap_or(f64::NAN)
            );
        }
        for sk in &skipped {
            out!("  skipped   {sk}");
        }
        out!(
            "Closed loop, fotsmc (measured sensing) on {}: {:.3e} samples/s",
            a.setup.stage_name(),
            rate
        );
        // the skipped rows are printed above
        for w in &warnings[skipped.len()..] {
            out!("  warning: {w}");
        }
    }
    Ok(())
}
