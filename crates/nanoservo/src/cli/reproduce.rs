//! `nanoservo reproduce`.

use super::CliResult;
use clap::Args;
use nanoservo::control::Params;
use nanoservo::paper::protocol::TUNE_BUDGET;
use nanoservo::paper::reproduce::{self, Progress};
use nanoservo::stage::StageConfig;
use std::path::PathBuf;

/// Arguments of `reproduce`.
#[derive(Args, Debug)]
pub struct ReproduceArgs {
    /// Output directory.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Evaluations per controller for the auto-tuned row of Table 1.
    #[arg(long, default_value_t = TUNE_BUDGET)]
    tune_budget: usize,
    /// Stage file (e.g. a twin from `stage build`) instead of the embedded reference stage; the
    /// paper's parameters are then scaled for it (see `track`).
    #[arg(long)]
    stage: Option<PathBuf>,
}

/// A bar on a terminal, a plain log otherwise.
enum Log {
    Bar(indicatif::ProgressBar),
    Plain,
}

impl Progress for Log {
    fn begin(&mut self, what: &str) {
        match self {
            Log::Bar(b) => b.set_message(what.to_string()),
            Log::Plain => eprintln!("[reproduce] {what} ..."),
        }
    }
    fn done(&mut self, what: &str, seconds: f64) {
        match self {
            Log::Bar(b) => {
                b.println(format!("{what}: {seconds:.1} s"));
                b.inc(1);
            }
            Log::Plain => eprintln!("[reproduce] {what}: done in {seconds:.1} s"),
        }
    }
}

pub fn run(a: &ReproduceArgs) -> CliResult {
    let stage = match &a.stage {
        Some(p) => StageConfig::from_file(p)?,
        None => StageConfig::reference(),
    };
    let start = nanoservo::tune::starting_params(&Params::paper(), &stage);
    for n in &start.notes {
        eprintln!("[reproduce] starting parameters: {n}");
    }
    let params = start.params;
    let mut log = if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        let b = indicatif::ProgressBar::new(reproduce::STEPS as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("reproduce {bar:30} {pos}/{len} {msg}")
                .expect("valid template"),
        );
        Log::Bar(b)
    } else {
        Log::Plain
    };
    let t0 = std::time::Instant::now();
    let o = reproduce::run(&params, &stage, &a.out, a.tune_budget, &mut log)?;
    if let Log::Bar(b) = &log {
        b.finish_and_clear();
    }
    eprintln!(
        "[reproduce] {} files in {} ({:.1} s)",
        o.files.len(),
        a.out.display(),
        t0.elapsed().as_secs_f64()
    );
    for f in &o.files {
        out!("{}", f.display());
    }
    Ok(())
}
