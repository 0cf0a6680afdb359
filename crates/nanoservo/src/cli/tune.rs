//! `nanoservo tune`.

use super::{CliResult, choice};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use nanoservo::control::ControllerKind;
use nanoservo::optimize::DifferentialEvolution;
use nanoservo::paper::protocol::SHOWCASE_FREQ_HZ;
use nanoservo::tune::{self, Objective, Scored, TuneSpec};
use std::io::IsTerminal;
use std::path::PathBuf;

/// Arguments of `tune`.
#[derive(Args, Debug)]
pub struct TuneArgs {
    /// Controller.
    #[arg(long, value_parser = choice(&ControllerKind::ALL, ControllerKind::name))]
    controller: ControllerKind,
    /// Metric to minimise (mean over the frequencies).
    #[arg(long, value_parser = choice(&Objective::ALL, Objective::name), default_value = "max")]
    objective: Objective,
    /// Triangle frequencies (Hz); repeat for several.
    #[arg(long = "freq", default_values_t = [SHOWCASE_FREQ_HZ], allow_negative_numbers = true)]
    freqs: Vec<f64>,
    /// Cost evaluations (each is one closed-loop run per frequency).
    #[arg(long, default_value_t = 400)]
    budget: usize,
    /// Seed of the search.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write the tuned parameter set (TOML, for `--params`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Stage and parameter files.
    #[command(flatten)]
    setup: super::SetupArgs,
    /// What the controllers are designed and tuned from.
    #[command(flatten)]
    design: super::DesignArgs,
    /// Robustness demanded of every candidate: `auto` (default) demands it of any stage but
    /// the embedded reference (a stage file, a twin above all, is a model of hardware, and the
    /// tuned loop must survive the model's error), `on` or `off` always.
    #[arg(long, value_parser = ["auto", "on", "off"], default_value = "auto")]
    robust: String,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

fn fmt_cells(s: &Scored) -> String {
    if s.cost.is_none() {
        return "infeasible (diverged, saturated or unstable)".into();
    }
    s.cells
        .iter()
        .map(|(f, r, m)| format!("{f} Hz: MAX {m:.3} %, RMS {r:.3} %"))
        .collect::<Vec<_>>()
        .join("; ")
}

pub fn run(a: &TuneArgs) -> CliResult {
    let stage = a.setup.stage()?;
    let d = a.design.resolve(&a.setup, &stage, &a.setup.stage_name())?;
    let base = d.params.clone();
    let spec = TuneSpec {
        controller: a.controller,
        objective: a.objective,
        freqs_hz: a.freqs.clone(),
        budget: a.budget,
        robust: match a.robust.as_str() {
            "on" => true,
            "off" => false,
            _ => d.stage != nanoservo::stage::StageConfig::reference(),
        },
    };
    let bar = if std::io::stderr().is_terminal() && !a.json {
        let b = ProgressBar::new(a.budget as u64);
        b.set_style(
            ProgressStyle::with_template("tuning {bar:40} {pos}/{len} evaluations")
                .expect("valid template"),
        );
        b
    } else {
        ProgressBar::hidden()
    };
    let t = tune::tune(
        &spec,
        &base,
        nanoservo::control::Setup {
            plant: &stage,
            design: &d.stage,
            source: &nanoservo::control::NO_SOURCE,
        },
        &DifferentialEvolution { seed: a.seed },
        &|done, total| {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        },
    )?;
    bar.finish_and_clear();
    // the tuned loop's margins (linear controllers), on the stage it was tuned on
    let margins =
        nanoservo::analysis::controller_margins_on(a.controller, &t.params, &d.stage, &stage)?;
    let (c0, c1) = (t.start.cost, t.tuned.cost);
    let improvement = match (c0, c1) {
        (Some(a), Some(b)) => Some(100.0 * (a - b) / a),
        _ => None,
    };
    if let Some(out) = &a.out {
        let freqs: Vec<String> = a.freqs.iter().map(|f| format!("--freq {f}")).collect();
        let mut text = format!(
            "# written by: nanoservo tune --controller {} --objective {} {} --budget {} --seed {}\n# {}: {} evaluations\n",
            a.controller.name(),
            a.objective.name(),
            freqs.join(" "),
            a.budget,
            a.seed,
            t.method,
            t.evaluations
        );
        for (name, v0, v1) in &t.knobs {
            text.push_str(&format!("# {name}: {v0:.6e} -> {v1:.6e}\n"));
        }
        text.push_str(&t.params.to_toml());
        std::fs::write(out, &text).map_err(|source| nanoservo::Error::Io {
            action: "write",
            path: out.clone(),
            source,
        })?;
    }
    if a.json {
        out!(
            "{}",
            serde_json::json!({
                "controller": a.controller.name(),
                "objective": a.objective.name(),
                "freqs_hz": a.freqs,
                "method": t.method,
                "evaluations": t.evaluations,
                "start": t.start,
                "tuned": t.tuned,
                "improvement_pct": improvement,
                "loop": margins,
                "stage": a.setup.stage_name(),
                "design_from": d.name,
                "start_scaling": super::start_json(&d),
                "parameters": t.knobs.iter().map(|(n, v0, v1)| serde_json::json!({"name": n, "start": v0, "tuned": v1})).collect::<Vec<_>>(),
            })
        );
        return Ok(());
    }
    let freqs: Vec<String> = a.freqs.iter().map(|f| f.to_string()).collect();
    out!(
        "nanoservo tune: {} ({}, {} evaluations), objective {} over {} Hz",
        a.controller.name(),
        t.method,
        t.evaluations,
        a.objective.label(),
        freqs.join(", ")
    );
    if d.name != a.setup.stage_name() {
        out!("  design from {}", d.name);
    }
    super::print_start(&d);
    for (name, v0, v1) in &t.knobs {
        out!("  {name:<36} {v0:>12.5e} -> {v1:>12.5e}");
    }
    out!("  start  {}", fmt_cells(&t.start));
    out!("  tuned  {}", fmt_cells(&t.tuned));
    match improvement {
        Some(p) => out!(
            "  {} error {:.3} % -> {:.3} % ({p:.1} % lower)",
            a.objective.label(),
            c0.unwrap_or(0.0),
            c1.unwrap_or(0.0)
        ),
        None => out!("  no feasible comparison"),
    }
    if let Some(m) = &margins {
        super::track::print_margins(m);
    }
    if let Some(o) = &a.out {
        out!("  wrote {}", o.display());
    }
    Ok(())
}
