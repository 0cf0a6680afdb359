//! `nanoservo table1`.

use super::{CliResult, choice};
use clap::Args;
use nanoservo::control::{NO_SOURCE, SensingMode, Setup};
use nanoservo_paper::table1;

/// Arguments of `table1`.
#[derive(Args, Debug)]
pub struct Table1Args {
    /// Sliding-mode sensing (the linear controllers see only the position either way).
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
    /// Print one JSON object (its `cells`, `warnings`, ...) instead of the table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &Table1Args) -> CliResult {
    let stage = a.setup.stage()?;
    let d = a.design.resolve(&a.setup, &stage, &a.setup.stage_name())?;
    d.check_sensing(a.sensing)?;
    let setup = Setup {
        plant: &stage,
        design: &d.stage,
        source: &NO_SOURCE,
    };
    let cells = table1::run(&d.params, setup, a.sensing, a.seed)?;
    if a.json {
        out!("{}", table1::document(&cells, &a.setup.stage_name(), &d));
        return Ok(());
    }
    if d.name != a.setup.stage_name() || d.start.is_some() {
        out!("Stage {}, designed from {}.", a.setup.stage_name(), d.name);
        super::print_start(&d)?;
        out!("");
    }
    out_raw!("{}", table1::markdown(&cells, &table1::title(a.sensing)));
    Ok(())
}
