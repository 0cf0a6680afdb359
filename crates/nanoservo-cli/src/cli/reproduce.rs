//! `nanoservo reproduce`.

use super::CliResult;
use clap::Args;
use nanoservo::control::Params;
use nanoservo::stage::StageConfig;
use nanoservo_paper::precomputed::{RetuneSettings, SOURCE_TREE_DIR};
use nanoservo_paper::protocol::TUNE_BUDGET;
use nanoservo_paper::reproduce::{self, Progress, ReproduceOptions};
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Arguments of `reproduce`.
#[derive(Args, Debug)]
pub struct ReproduceArgs {
    /// Output directory.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Recompute the shipped results (every tuning, robust tuning and ensemble: minutes) instead
    /// of reading them, and write them to --tuned-dir.
    #[arg(long)]
    retune: bool,
    /// Where recomputed results are written [default: for the reference stage the shipped
    /// files' place in the source tree when run from the repository's root (rebuild to ship
    /// them); for --stage, OUT/tuned].
    #[arg(long)]
    tuned_dir: Option<PathBuf>,
    /// Evaluations of each tuning of --retune.
    #[arg(long, default_value_t = TUNE_BUDGET, requires = "retune")]
    tune_budget: usize,
    /// Stage file (e.g. a twin from `stage build`) instead of the embedded reference stage: the
    /// paper's parameters are scaled for it (see `track`) and the results shipped for the
    /// reference stage do not apply, so they are recomputed (as --retune: minutes).
    #[arg(long)]
    stage: Option<PathBuf>,
}

/// A bar on a terminal, a plain log otherwise (a line per step, and the tuning's
/// evaluations every tenth of the way).
enum Log {
    /// The bar, and what its message shows: the step begun last and the tuning's count.
    Bar(
        indicatif::ProgressBar,
        Mutex<(String, Option<(usize, usize)>)>,
    ),
    Plain {
        last_tenth: AtomicUsize,
    },
}

impl Log {
    /// Update the bar's message: the tuning's progress stays visible while other steps run.
    fn show(&self, step: Option<&str>, tuning: Option<(usize, usize)>) {
        if let Log::Bar(b, state) = self {
            let mut st = state.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(s) = step {
                st.0 = s.to_string();
            }
            if tuning.is_some() {
                st.1 = tuning;
            }
            let msg = match st.1 {
                Some((d, t)) if d < t => format!("tuning {d}/{t} · {}", st.0),
                _ => st.0.clone(),
            };
            b.set_message(msg);
        }
    }
}

impl Progress for Log {
    fn begin(&self, what: &str) {
        match self {
            Log::Bar(..) => self.show(Some(what), None),
            Log::Plain { .. } => err!("[reproduce] {what} ..."),
        }
    }
    fn advance(&self, what: &str, done: usize, total: usize) {
        let total = total.max(1);
        match self {
            Log::Bar(..) => self.show(None, Some((done, total))),
            Log::Plain { last_tenth } => {
                let tenth = 10 * done / total;
                if last_tenth.fetch_max(tenth, Ordering::Relaxed) < tenth {
                    err!("[reproduce] {what}: {done}/{total} evaluations");
                }
            }
        }
    }
    fn done(&self, what: &str, seconds: f64) {
        match self {
            Log::Bar(b, _) => {
                b.println(format!("{what}: {seconds:.1} s"));
                b.inc(1);
            }
            Log::Plain { .. } => err!("[reproduce] {what}: done in {seconds:.1} s"),
        }
    }
}

pub fn run(a: &ReproduceArgs) -> CliResult {
    let stage = match &a.stage {
        Some(p) => StageConfig::from_file(p)?,
        None => StageConfig::reference(),
    };
    let start = nanoservo::tune::starting_params(&Params::paper(), &stage)?;
    for n in &start.notes {
        err!("[reproduce] starting parameters: {n}");
    }
    let params = start.params;
    // the shipped results belong to the reference stage: another stage's are recomputed
    let own_stage = stage != StageConfig::reference();
    if own_stage && !a.retune {
        err!(
            "[reproduce] {}: the shipped tuning results are the reference stage's; recomputing \
             them for this stage (minutes)",
            a.stage
                .as_deref()
                .map_or(String::new(), |p| p.display().to_string())
        );
    }
    let tuned_dir = a.tuned_dir.clone().unwrap_or_else(|| {
        if own_stage {
            a.out.join("tuned")
        } else {
            PathBuf::from(SOURCE_TREE_DIR)
        }
    });
    let log = if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        let b = indicatif::ProgressBar::new(reproduce::STEPS as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("reproduce {bar:20} {pos}/{len} {wide_msg}")
                .expect("valid template"),
        );
        b.enable_steady_tick(std::time::Duration::from_millis(200));
        Log::Bar(b, Mutex::new((String::new(), None)))
    } else {
        Log::Plain {
            last_tenth: AtomicUsize::new(0),
        }
    };
    let t0 = std::time::Instant::now();
    let options = ReproduceOptions {
        retune: if a.retune || own_stage {
            nanoservo::tune::check_budget(nanoservo::Setting::ReproduceTuneBudget, a.tune_budget)?;
            Some((
                tuned_dir,
                RetuneSettings {
                    budget: a.tune_budget,
                    ..RetuneSettings::default()
                },
            ))
        } else {
            None
        },
    };
    let o = reproduce::run(&params, &stage, &a.out, &options, &log)?;
    if let Log::Bar(b, _) = &log {
        b.finish_and_clear();
    }
    err!(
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
