//! `nanoservo table1`.

use super::{CliResult, choice};
use clap::Args;
use nanoservo::control::SensingMode;
use nanoservo::paper::table1;

/// Arguments of `table1`.
#[derive(Args, Debug)]
pub struct Table1Args {
    /// Sliding-mode sensing (the linear controllers see only the position either way).
    #[arg(long, value_parser = choice(&SensingMode::ALL, SensingMode::name), default_value = "measured")]
    sensing: SensingMode,
    /// Stage and parameter files.
    #[command(flatten)]
    setup: super::SetupArgs,
    /// Identified models for the sliding-mode controllers.
    #[command(flatten)]
    design: super::DesignArgs,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print a JSON array of cells instead of the table.
    #[arg(long)]
    json: bool,
}

pub fn run(a: &Table1Args) -> CliResult {
    let (params, stage) = a.setup.load()?;
    let cells = table1::run(&params, &stage, a.sensing, a.seed, &a.design.source()?)?;
    if a.json {
        out!(
            "{}",
            serde_json::to_string(&cells).expect("cells serialise")
        );
        return Ok(());
    }
    out_raw!("{}", table1::markdown(&cells, &table1::title(a.sensing)));
    Ok(())
}
