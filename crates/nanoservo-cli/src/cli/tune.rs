//! `nanoservo tune`.

use super::{CliResult, choice};
use clap::Args;
use nanoservo::control::ControllerKind;
use nanoservo::front::{Design, TuneReport, TuneRequest, Variants};
use nanoservo::sim::ReferenceConfig;
use nanoservo::tune::{self, Objective, RobustStatistic, Scored};
use nanoservo_paper::protocol::{ROBUST_SEED, ROBUST_SPREAD_PCT};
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
    #[arg(long = "freq", default_values_t = [ReferenceConfig::DEFAULT_FREQ_HZ], allow_negative_numbers = true)]
    freqs: Vec<f64>,
    /// Cost evaluations (each is one closed-loop run per frequency).
    #[arg(long, default_value_t = 400)]
    budget: usize,
    /// Seed of the search.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Robust tuning: score each candidate over N stages drawn around the stage (the
    /// `ensemble` command's distributions; the same stages for every candidate).
    #[arg(long, value_name = "N")]
    robust: Option<usize>,
    /// Spread of the robust tuning's ensemble (%).
    #[arg(long, default_value_t = ROBUST_SPREAD_PCT, requires = "robust", allow_negative_numbers = true)]
    spread: f64,
    /// Seed of the robust tuning's ensemble (by default not the `ensemble` command's, so that
    /// an evaluation there is on other stages).
    #[arg(long, default_value_t = ROBUST_SEED, requires = "robust")]
    robust_seed: u64,
    /// How the stages' costs reduce to one.
    #[arg(long, value_parser = choice(&RobustStatistic::ALL, RobustStatistic::name), default_value = "p95", requires = "robust")]
    robust_statistic: RobustStatistic,
    /// Write the tuned parameter set (TOML, for `--params`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Stage and parameter files.
    #[command(flatten)]
    setup: super::SetupArgs,
    /// What the controllers are designed and tuned from.
    #[command(flatten)]
    design: super::DesignArgs,
    /// Demand that every candidate also holds on variants of the stage (its static gain x and
    /// / 1.25, an extra lag at Nyquist, and for a stage known only to a band, such as a twin,
    /// a probe mode at each of 2-5.66 times the band's top): `auto` (default) demands it of any stage but the
    /// embedded reference (a stage file, a twin above all, is a model of hardware, and the
    /// tuned loop must survive the model's error), `on` or `off` always.
    #[arg(long, value_parser = choice(&Variants::ALL, Variants::name), default_value = "auto")]
    variants: Variants,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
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

/// `p` as one shell word: as is when it is plain, else in single quotes.
fn shell_word(p: &std::path::Path) -> String {
    let s = p.display().to_string();
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "_./-+=:,@%".contains(c));
    if plain {
        s
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// The command that writes this file again: every setting that shaped it, as flags.
fn command_line(a: &TuneArgs, out: &std::path::Path) -> String {
    let mut words = vec![
        "nanoservo tune".to_string(),
        format!("--controller {}", a.controller.name()),
        format!("--objective {}", a.objective.name()),
    ];
    words.extend(a.freqs.iter().map(|f| format!("--freq {f}")));
    words.push(format!("--budget {}", a.budget));
    words.push(format!("--seed {}", a.seed));
    if let Some(n) = a.robust {
        words.push(format!(
            "--robust {n} --spread {} --robust-seed {} --robust-statistic {}",
            a.spread,
            a.robust_seed,
            a.robust_statistic.name()
        ));
    }
    if a.variants != Variants::Auto {
        words.push(format!("--variants {}", a.variants.name()));
    }
    for (flag, path) in [
        ("--stage", &a.setup.stage),
        ("--params", &a.setup.params),
        ("--design-from", &a.design.design_from),
        ("--design-model", &a.design.design_model),
        ("--hysteresis", &a.design.hysteresis),
    ] {
        if let Some(p) = path {
            words.push(format!("{flag} {}", shell_word(p)));
        }
    }
    words.push(format!("--out {}", shell_word(out)));
    words.join(" ")
}

impl TuneArgs {
    /// The library's request.
    fn request(&self) -> TuneRequest {
        let request = TuneRequest {
            objective: self.objective,
            freqs_hz: self.freqs.clone(),
            budget: self.budget,
            seed: self.seed,
            variants: self.variants,
            ..TuneRequest::new(self.controller)
        };
        match self.robust {
            Some(n) => request.robust(n, self.spread, self.robust_seed, self.robust_statistic),
            None => request,
        }
    }
}

pub fn run(a: &TuneArgs) -> CliResult {
    let stage = a.setup.stage()?;
    let d = a.design.resolve(&a.setup, &stage, &a.setup.stage_name())?;
    let request = a.request();
    let bar = super::progress::bar("tuning", "evaluations", a.budget as u64, !a.json);
    // without a terminal (a log), a line every tenth of the way
    let log = !std::io::stderr().is_terminal();
    let last_tenth = std::sync::atomic::AtomicUsize::new(0);
    let report = request.run(&stage, &d, &|done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        let tenth = 10 * done / total.max(1);
        if log && last_tenth.fetch_max(tenth, std::sync::atomic::Ordering::Relaxed) < tenth {
            err!("[tune] {done}/{total} evaluations");
        }
    })?;
    bar.finish_and_clear();
    if let Some(out) = &a.out {
        write_params(a, out, &report)?;
    }
    if a.json {
        out!("{}", report.document(&request, &a.setup.stage_name(), &d));
        return Ok(());
    }
    print_human(a, &report, &d, &stage)
}

/// The tuned set as a `--params` file, headed by the command that writes it again and the
/// knobs' moves.
fn write_params(a: &TuneArgs, out: &std::path::Path, report: &TuneReport) -> CliResult {
    let t = &report.tuned;
    let mut text = format!(
        "# {}\n# {}: {} evaluations\n",
        command_line(a, out),
        t.method,
        t.evaluations
    );
    for (name, v0, v1) in &t.knobs {
        text.push_str(&format!("# {name}: {v0:.6e} -> {v1:.6e}\n"));
    }
    text.push_str(&t.params.to_toml());
    std::fs::write(out, &text).map_err(|source| nanoservo::Error::Io {
        action: "write",
        path: out.to_path_buf(),
        source,
    })?;
    Ok(())
}

/// The human report.
fn print_human(
    a: &TuneArgs,
    report: &TuneReport,
    d: &Design,
    stage: &nanoservo::stage::StageConfig,
) -> CliResult {
    let t = &report.tuned;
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
    super::print_start(d)?;
    for (name, v0, v1) in &t.knobs {
        out!("  {name:<36} {v0:>12.5e} -> {v1:>12.5e}");
    }
    if !report.probes_hz.is_empty() {
        out!(
            "  probes      the loop must hold with a mode at {} Hz (the stage is known to {} Hz)",
            tune::hz_list(&report.probes_hz),
            stage.mechanics.known_to_hz.unwrap_or(f64::NAN)
        );
    }
    out!("  start  {}", fmt_cells(&t.start));
    out!("  tuned  {}", fmt_cells(&t.tuned));
    print_objective(a, report)?;
    print_variants(a, report)?;
    for w in &report.warnings {
        out!("  warning: {w}");
    }
    if let Some(m) = &report.margins {
        super::track::print_margins(m)?;
    }
    if let Some(o) = &a.out {
        out!("  wrote {}", o.display());
    }
    Ok(())
}

/// The objective before and after, and on how many stages a robust tuning holds.
fn print_objective(a: &TuneArgs, report: &TuneReport) -> CliResult {
    let t = &report.tuned;
    let what = match &t.robust {
        Some(r) => format!(
            "{} of the {} error over {} stages (spread {} %, seed {})",
            match r.statistic {
                RobustStatistic::Worst => "worst",
                RobustStatistic::P95 => "95th percentile",
            },
            a.objective.label(),
            r.ensemble.samples,
            r.ensemble.spread_pct,
            r.ensemble.seed
        ),
        None => format!("{} error", a.objective.label()),
    };
    let (c0, c1) = report.objectives();
    match report.improvement_pct() {
        Some(p) => out!(
            "  {what} {:.3} % -> {:.3} % ({p:.1} % lower)",
            c0.unwrap_or(0.0),
            c1.unwrap_or(0.0)
        ),
        None => out!("  no feasible comparison"),
    }
    if let (Some(r), Some(h0), Some(h1)) = (&t.robust, t.start.robust_holds, t.tuned.robust_holds) {
        out!(
            "  holds on {h0} -> {h1} of the {} stages (a stage that does not hold costs {} %)",
            r.ensemble.samples,
            tune::FAILED_STAGE_COST_PCT
        );
    }
    Ok(())
}

/// The tuned loop's figure on each variant of the stage.
fn print_variants(a: &TuneArgs, report: &TuneReport) -> CliResult {
    if report.tuned.variants.is_empty() {
        return Ok(());
    }
    let v: Vec<String> = report
        .tuned
        .variants
        .iter()
        .map(|v| match v.cost {
            Some(c) => format!("{} {c:.3} %", v.variant),
            None => format!("{} does not hold", v.variant),
        })
        .collect();
    out!(
        "  variants    tuned {} {}",
        a.objective.label(),
        v.join(", ")
    );
    Ok(())
}
