//! `nanoservo controllers`: the registry as the program has it, so that scripts and other
//! tools take the list from here instead of keeping their own (`scripts/qemu-m7.sh`, `.ci/run`).

use super::CliResult;
use clap::Args;
use nanoservo::control::ControllerKind;
use serde_json::json;

/// Arguments of `controllers`.
#[derive(Args, Debug)]
pub struct ControllersArgs {
    /// Print one JSON object (name, label, summary, the paper's Table 1 column, family, the
    /// Cortex-M7 instruction budgets).
    #[arg(long)]
    pub json: bool,
    /// Print each controller's Cortex-M7 instruction budget per step, `name:sensing:budget`
    /// (what `scripts/qemu-m7.sh` enforces).
    #[arg(long, conflicts_with = "json")]
    pub budgets: bool,
}

/// One name per line (for `for c in $(nanoservo controllers)`), or the document.
pub fn run(a: &ControllersArgs) -> CliResult {
    if a.json {
        let list: Vec<serde_json::Value> = ControllerKind::ALL
            .iter()
            .map(|k| {
                let i = k.spec().info();
                json!({
                    "name": i.name,
                    "label": i.label,
                    "summary": i.summary,
                    "paper_column": i.paper_column,
                    "sliding_mode": i.sliding_mode,
                    "m7_instructions_per_step": {
                        "measured": i.m7_instructions_per_step[0],
                        "ideal": i.m7_instructions_per_step[1],
                    },
                })
            })
            .collect();
        let doc = json!({ "controllers": list });
        out!(
            "{}",
            nanoservo::front::json::document("controllers", doc, &[])
        );
        return Ok(());
    }
    for k in ControllerKind::ALL {
        if a.budgets {
            let [m, i] = k.spec().info().m7_instructions_per_step;
            out!("{}:measured:{m}", k.name());
            out!("{}:ideal:{i}", k.name());
        } else {
            out!("{}", k.name());
        }
    }
    Ok(())
}
