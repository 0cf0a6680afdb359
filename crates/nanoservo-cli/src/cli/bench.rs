//! `nanoservo bench`.

use super::{CliError, CliResult};

/// Fewest steps per controller `bench` accepts.
const MIN_STEPS: usize = 100_000;
/// Most steps per controller: 10 times the default, about half a minute over the eight
/// controller and sensing cases for the costliest (1e13 tried to allocate 80 GB before).
const MAX_STEPS: usize = 2_000_000;
use crate::bench;
use clap::Args;
use nanoservo::control::{ControllerKind, Params, SensingMode};
use nanoservo::sim::ReferenceConfig;
use nanoservo::stage::StageConfig;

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

/// The step costs measured.
struct Costs {
    /// Per controller, the ideal-sensing cost of a sliding-mode law, else the only one (ns).
    step_ns: serde_json::Map<String, serde_json::Value>,
    /// One object per controller and sensing mode measured.
    detail: Vec<serde_json::Value>,
    /// The cases not measured, with why.
    skipped: Vec<String>,
}

pub fn run(a: &BenchArgs) -> CliResult {
    let stage = a.setup.stage()?;
    let params = super::DesignArgs::default()
        .resolve(&a.setup, &stage, &a.setup.stage_name())?
        .params;
    check_steps(a.steps)?;
    let costs = measure(&params, &stage, a.steps)?;
    let rate = bench::simulation_rate(
        ControllerKind::Fotsmc,
        &params,
        &stage,
        SensingMode::Measured,
        ReferenceConfig::DEFAULT_FREQ_HZ,
    )?;
    let warnings = warnings(&costs.skipped);
    if a.json {
        print_json(a.steps, &costs, rate, &warnings)
    } else {
        print_human(a, &costs, rate, &warnings)
    }
}

/// `--steps` within [`MIN_STEPS`]..=[`MAX_STEPS`].
fn check_steps(steps: usize) -> CliResult {
    if steps < MIN_STEPS {
        return Err(CliError::Flag {
            flag: "--steps",
            value: steps.to_string(),
            reason: format!(
                "need at least {MIN_STEPS} steps per controller (the median is taken over \
                 batches of 1000 steps; fewer give a figure dominated by timer noise)"
            ),
        });
    }
    if steps > MAX_STEPS {
        return Err(CliError::Flag {
            flag: "--steps",
            value: steps.to_string(),
            reason: format!(
                "at most {MAX_STEPS} steps per controller (the median is already stable at \
                 the default 200000)"
            ),
        });
    }
    Ok(())
}

/// The median step cost of every controller in each sensing mode it has, `steps` steps each.
fn measure(params: &Params, stage: &StageConfig, steps: usize) -> CliResult<Costs> {
    let mut step_ns = serde_json::Map::new();
    let mut detail = Vec::new();
    let mut skipped = Vec::new();
    let stage_given = *stage != StageConfig::reference();
    for kind in ControllerKind::ALL {
        for &mode in bench::sensing_modes(kind) {
            let (inputs, c) = match bench::record(
                kind,
                params,
                stage,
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
                .then(|| nanoservo::control::smc::design_order(params, mode));
            if mode == SensingMode::Ideal || !kind.is_sliding_mode() {
                step_ns.insert(kind.name().to_string(), serde_json::json!(ns));
            }
            detail.push(serde_json::json!({"controller": kind.name(), "sensing": mode, "order": order, "step_ns": ns}));
        }
    }
    Ok(Costs {
        step_ns,
        detail,
        skipped,
    })
}

/// What makes the figures something other than this machine's cost of the optimised loop: the
/// skipped cases first.
fn warnings(skipped: &[String]) -> Vec<String> {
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
    warnings
}

/// The JSON document.
fn print_json(steps: usize, c: &Costs, rate: f64, warnings: &[String]) -> CliResult {
    let doc = serde_json::json!({
        "step_ns": c.step_ns,
        "sim_samples_per_s": rate,
        "detail": c.detail,
        "steps_per_controller": steps,
        "skipped": c.skipped,
    });
    out!(
        "{}",
        nanoservo::front::json::document("bench", doc, warnings)
    );
    Ok(())
}

/// The human report: one line per case, the skipped ones, the simulation rate, the warnings.
fn print_human(a: &BenchArgs, c: &Costs, rate: f64, warnings: &[String]) -> CliResult {
    out!(
        "Median cost of one control step ({} steps each, replayed closed-loop inputs, {} Hz triangle):",
        a.steps,
        ReferenceConfig::DEFAULT_FREQ_HZ
    );
    for d in &c.detail {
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
    for sk in &c.skipped {
        out!("  skipped   {sk}");
    }
    out!(
        "Closed loop, fotsmc (measured sensing) on {}: {:.3e} samples/s",
        a.setup.stage_name(),
        rate
    );
    // the skipped rows are printed above
    for w in &warnings[c.skipped.len()..] {
        out!("  warning: {w}");
    }
    Ok(())
}
