//! Command-line interface: the only place that knows flag names. Flags are parsed into plain
//! arguments, turned into the library's own types, and the library's errors (which name
//! settings in words) are mapped back to the flags that set them ([`error`]). Errors are
//! printed with what is wrong and the process exits non-zero ([`main`]); every write is
//! checked ([`output`]).

/// `println!`, checked ([`output::line`]): returns the error from the enclosing function.
macro_rules! out {
    () => {
        $crate::cli::output::line(format_args!(""))?
    };
    ($($t:tt)*) => {
        $crate::cli::output::line(format_args!($($t)*))?
    };
}

/// `print!`, checked ([`output::raw`]).
macro_rules! out_raw {
    ($($t:tt)*) => {
        $crate::cli::output::raw(format_args!($($t)*))?
    };
}

/// `eprintln!` that never panics ([`output::err_line`]).
macro_rules! err {
    ($($t:tt)*) => {
        $crate::cli::output::err_line(format_args!($($t)*))
    };
}

mod analyze;
mod bench;
mod ensemble;
mod error;
mod experiment;
mod export;
mod identify;
mod identify_hysteresis;
pub mod output;
mod reproduce;
mod table1;
mod track;
mod tune;

use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Parser, Subcommand};
pub use error::{CliError, CliResult};
use nanoservo::control::{DesignSource, Params};
use nanoservo::model::{HysteresisFile, ModelFile};
use nanoservo::stage::StageConfig;

/// A flag taking one of `all`, by the names `name` gives them (the library's names; the help
/// lists them).
pub fn choice<T: Copy + Send + Sync + 'static>(
    all: &'static [T],
    name: fn(T) -> &'static str,
) -> impl TypedValueParser<Value = T> {
    PossibleValuesParser::new(all.iter().map(move |&v| name(v))).try_map(move |s: String| {
        all.iter()
            .copied()
            .find(|&v| name(v) == s)
            .ok_or_else(|| format!("unknown value `{s}`"))
    })
}

/// `--stage` and `--params`: the stage simulated and the controller parameters.
#[derive(clap::Args, Debug, Default)]
pub struct SetupArgs {
    /// Stage file (TOML, the format of `data/reference_stage.toml`) instead of the embedded
    /// reference stage.
    #[arg(long)]
    stage: Option<std::path::PathBuf>,
    /// Controller parameters (TOML, the format of `data/default_parameters.toml`, e.g. written
    /// by `tune`) instead of the paper's; for `tune`, the starting point.
    #[arg(long)]
    params: Option<std::path::PathBuf>,
}

impl SetupArgs {
    /// The parameter file given, or the paper's.
    pub fn params(&self) -> nanoservo::Result<Params> {
        match &self.params {
            Some(p) => Params::from_file(p),
            None => Ok(Params::paper()),
        }
    }

    /// The stage file's name, or "the reference stage".
    pub fn stage_name(&self) -> String {
        self.stage
            .as_ref()
            .map_or("the reference stage".to_string(), |p| {
                p.display().to_string()
            })
    }

    /// The stage file given, or the reference stage.
    pub fn stage(&self) -> nanoservo::Result<StageConfig> {
        match &self.stage {
            Some(p) => StageConfig::from_file(p),
            None => Ok(StageConfig::reference()),
        }
    }

    /// The parameters and the stage, every section of the parameters checked against the
    /// stage whichever controller runs.
    pub fn load(&self) -> nanoservo::Result<(Params, StageConfig)> {
        let params = self.params()?;
        let stage = self.stage()?;
        let origin = self.params.as_ref().map_or_else(
            || "the default parameters".to_string(),
            |p| p.display().to_string(),
        );
        params.check_against(&stage, &origin)?;
        Ok((params, stage))
    }
}

/// `--freq` and `--amplitude` (µm; default from the parameters) checked, and the paper's run of
/// that reference (its warm-up and window from the parameters): the run and the amplitude.
pub fn reference_run(
    freq_hz: f64,
    amplitude_um: Option<f64>,
    shape: nanoservo::sim::Shape,
    params: &Params,
    seed: u64,
    record: bool,
) -> CliResult<(nanoservo::sim::RunSpec, f64)> {
    if !(freq_hz.is_finite() && freq_hz > 0.0) {
        return Err(CliError::Flag {
            flag: "--freq",
            value: nanoservo::error::show(freq_hz),
            reason: "must be a finite frequency > 0 Hz".into(),
        });
    }
    let amplitude_um = amplitude_um.unwrap_or(params.reference.amplitude_um);
    if !(amplitude_um.is_finite() && amplitude_um > 0.0) {
        return Err(CliError::Flag {
            flag: "--amplitude",
            value: nanoservo::error::show(amplitude_um),
            reason: "must be a finite amplitude > 0 um".into(),
        });
    }
    let spec = nanoservo::sim::RunSpec {
        shape,
        freq_hz,
        amplitude_m: amplitude_um * 1e-6,
        warmup_periods: params.reference.warmup_periods,
        measure_periods: params.reference.measure_periods,
        seed,
        record,
    };
    Ok((spec, amplitude_um))
}

/// `--design-model` and `--hysteresis`: identified models for the sliding-mode controllers.
#[derive(clap::Args, Debug, Default)]
pub struct DesignArgs {
    /// Identified linear model (`nanoservo identify --out`) to design the sliding-mode
    /// controllers from; the stage stays the truth that is simulated.
    #[arg(long)]
    design_model: Option<std::path::PathBuf>,
    /// Identified Bouc-Wen element (`nanoservo identify-hysteresis --out`) for the inverse
    /// hysteresis and the compensated gain.
    #[arg(long)]
    hysteresis: Option<std::path::PathBuf>,
}

impl DesignArgs {
    /// Load the files given.
    pub fn source(&self) -> nanoservo::Result<DesignSource> {
        Ok(DesignSource {
            model: self
                .design_model
                .as_deref()
                .map(ModelFile::from_file)
                .transpose()?,
            hysteresis: self
                .hysteresis
                .as_deref()
                .map(HysteresisFile::from_file)
                .transpose()?,
        })
    }
}

/// High-performance nanopositioning control: virtual piezo stage, controllers, experiments.
#[derive(Parser, Debug)]
#[command(name = "nanoservo", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Track a reference in closed loop on the virtual stage and report eq. (57)-(58).
    Track(track::TrackArgs),
    /// Table 1: every controller at 25, 50 and 100 Hz, beside the paper's figures.
    Table1(table1::Table1Args),
    /// Stability numbers of the proposed controller: convergence region (54), settling-time
    /// bound (56), and whether its law can be sampled.
    Analyze(analyze::AnalyzeArgs),
    /// Median cost of one control step per controller and the closed-loop simulation rate.
    Bench(bench::BenchArgs),
    /// Every controller, designed for the nominal stage, over plausible stages drawn around it:
    /// fraction that holds, MAX and RMS median and 95th percentile.
    Ensemble(ensemble::EnsembleArgs),
    /// Regenerate the paper's evaluation: Table 1, Figs. 1B and 4-7, robustness, report.
    Reproduce(reproduce::ReproduceArgs),
    /// Tune a controller's parameters by numerical search (differential evolution), starting
    /// from the paper's, stability enforced.
    Tune(tune::TuneArgs),
    /// Run an open-loop identification experiment on the virtual stage and write the record.
    Experiment(experiment::ExperimentArgs),
    /// Identify a linear model (zeros, poles, gain) from a chirp record.
    Identify(identify::IdentifyArgs),
    /// Identify a Bouc-Wen hysteresis element from a quasi-static record.
    IdentifyHysteresis(identify_hysteresis::IdentifyHysteresisArgs),
    /// Export a designed controller with its loop (sample period, limits, operating point,
    /// reference) for a firmware or a C host, and the host's closed-loop vectors.
    Export(export::ExportArgs),
}

/// Parse, run, report; returns the exit status (the README's "Guarantees"): 0 success,
/// 1 an error (bad input, a refused setting, a file or the output that could not be
/// written), 2 a usage error (clap's: unknown flag, missing or mistyped value), 3 the run
/// itself failed on valid input (the loop diverged, no feasible tuning or fit), 141 the
/// output pipe was closed by its reader.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // help and version go to stdout with status 0: lost, they are an error too
            // help and version go to stdout with status 0: written through the checked
            // output (clap's own print reports a closed pipe as a success)
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                return match output::raw(format_args!("{}", e.render()))
                    .and_then(|()| output::flush())
                {
                    Ok(()) => 0,
                    Err(e) => {
                        if !matches!(e, CliError::BrokenPipe) {
                            err!("error: {e}");
                        }
                        e.exit_status()
                    }
                };
            }
            let _ = e.print();
            return e.exit_code();
        }
    };
    let result = match cli.command {
        Command::Track(args) => track::run(&args),
        Command::Table1(args) => table1::run(&args),
        Command::Analyze(args) => analyze::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Ensemble(args) => ensemble::run(&args),
        Command::Reproduce(args) => reproduce::run(&args),
        Command::Tune(args) => tune::run(&args),
        Command::Experiment(args) => experiment::run(&args),
        Command::Identify(args) => identify::run(&args),
        Command::IdentifyHysteresis(args) => identify_hysteresis::run(&args),
        Command::Export(args) => export::run(&args),
    };
    match result.and_then(|()| output::flush()) {
        Ok(()) => 0,
        Err(CliError::BrokenPipe) => 141,
        Err(e) => {
            err!("error: {e}");
            e.exit_status()
        }
    }
}
