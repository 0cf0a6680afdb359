//! Command-line interface: the only place that knows flag names. Flags are parsed into plain
//! arguments, turned into the library's own types, and the library's errors (which name
//! settings in words) are mapped back to the flags that set them ([`error`]). Errors are
//! printed with what is wrong and the process exits non-zero ([`main`]: 1 for an error, 2
//! for clap's usage errors, 3 for a record, model or run that cannot be used, the message
//! saying what to do instead); every write is checked ([`output`]).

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
mod controllers;
mod ensemble;
mod error;
mod experiment;
mod export;
mod generate;
mod identify;
mod identify_hysteresis;
pub mod output;
mod progress;
mod reproduce;
mod stage;
mod table1;
mod track;
mod tune;

use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Parser, Subcommand};
pub use error::{CliError, CliResult};
use nanoservo::control::{DesignSource, Params};
use nanoservo::front::DesignRequest;
use nanoservo::learn::{LearnKind, LearnSpec};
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

/// `--learn`, `--iterations`, `--learn-gain`, `--q-bandwidth`: a learned feedforward
/// (`track` runs it, `export` carries it to the target).
#[derive(clap::Args, Debug, Default)]
pub struct LearnArgs {
    /// Learn a feedforward added to the controller's command: `ilc` (iterative learning, one
    /// update per period, frozen after the iterations) or `rc` (repetitive control, never
    /// stops). The metrics then cover the window after the last iteration.
    #[arg(long, value_parser = choice(&LearnKind::ALL, LearnKind::name))]
    pub learn: Option<LearnKind>,
    /// Learning iterations (periods) before the metrics window [default: 30].
    #[arg(long, requires = "learn")]
    iterations: Option<u32>,
    /// Learning gain: the learning filter is this times the (robust) inverse of the closed
    /// loop [default: 0.5].
    #[arg(long, requires = "learn", allow_negative_numbers = true)]
    learn_gain: Option<f64>,
    /// Q-filter bandwidth (Hz, where the zero-phase Q-filter is 1/2) [default: the highest
    /// that keeps |Q (1 - L P_cl)| <= 0.95 on every model of the design].
    #[arg(long, requires = "learn", allow_negative_numbers = true)]
    q_bandwidth: Option<f64>,
}

impl LearnArgs {
    /// The learning settings, if `--learn` was given.
    pub fn spec(&self) -> Option<LearnSpec> {
        self.learn.map(|kind| {
            let mut s = LearnSpec::new(kind);
            if let Some(n) = self.iterations {
                s.iterations = n;
            }
            if let Some(g) = self.learn_gain {
                s.gain = g;
            }
            s.q_bandwidth_hz = self.q_bandwidth;
            s
        })
    }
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
}

/// `--data` and how to read it: a record as a lab's DAQ writes it.
#[derive(clap::Args, Debug)]
pub struct RecordArgs {
    /// Record: time, command (amplifier input) and output (sensor) columns, separated by
    /// tabs, semicolons, commas or spaces (found from the file), `#`/`%` comments, a header
    /// naming the columns (t/time, u/cmd/command/input, y/sensor/output/position, any case;
    /// units such as `time [ms]` or `y_mV` are read).
    #[arg(long)]
    data: std::path::PathBuf,
    /// Columns T,U,Y by header name or 1-based index (U,Y with --sample-rate).
    #[arg(long, value_delimiter = ',')]
    columns: Option<Vec<String>>,
    /// Seconds per unit of the time column (0.001 for ms); default: the header's unit, else s.
    #[arg(long, allow_negative_numbers = true)]
    time_scale: Option<f64>,
    /// Volts per unit of the command column (0.001 for mV); default: the header's unit, else V.
    #[arg(long, allow_negative_numbers = true)]
    u_scale: Option<f64>,
    /// Volts per unit of the output column (0.001 for mV); default: the header's unit, else V.
    #[arg(long, allow_negative_numbers = true)]
    y_scale: Option<f64>,
    /// Sample rate (Hz) instead of a time column.
    #[arg(long, allow_negative_numbers = true)]
    sample_rate: Option<f64>,
}

impl RecordArgs {
    /// The record's name in messages.
    pub fn origin(&self) -> String {
        self.data.display().to_string()
    }

    /// Read the record.
    pub fn read(&self) -> nanoservo::Result<nanoservo::ident::ReadRecord> {
        use nanoservo::ident::{ColumnRef, RecordFormat};
        RecordFormat {
            columns: self
                .columns
                .as_ref()
                .map(|c| c.iter().map(|x| ColumnRef::parse(x)).collect()),
            time_scale: self.time_scale,
            u_scale: self.u_scale,
            y_scale: self.y_scale,
            sample_rate_hz: self.sample_rate,
        }
        .read(&self.data)
    }
}

/// The reader's warnings (how the record was read) put before a fit's own.
pub fn reader_warnings_first(read: &nanoservo::ident::ReadRecord, warnings: &mut Vec<String>) {
    let fit = std::mem::take(warnings);
    warnings.extend(read.source.warnings.iter().cloned());
    warnings.extend(fit);
}

/// One line saying how a record was read.
pub fn describe_source(r: &nanoservo::ident::ReadRecord) -> String {
    let s = &r.source;
    let col = |c: &nanoservo::ident::ColumnUse, unit: &str| {
        format!(
            "`{}` (column {}) x {} {unit} ({})",
            c.name,
            c.index,
            nanoservo::error::show(c.scale),
            c.scale_from
        )
    };
    let time = match &s.time {
        Some(t) => format!(
            "t = {}, jitter {:.2} % RMS",
            col(t, "s"),
            100.0 * s.jitter_rms
        ),
        None => "sample rate given".into(),
    };
    format!(
        "{}-separated{}, {}; {time}; u = {}; y = {}; {} samples at {} Hz",
        s.delimiter.name(),
        if s.decimal_comma {
            ", decimal comma"
        } else {
            ""
        },
        match s.header_line {
            Some(l) => format!("header on line {l}"),
            None => "no header".into(),
        },
        col(&s.command, "V"),
        col(&s.output, "V"),
        r.record.len(),
        nanoservo::error::show(r.record.sample_rate_hz())
    )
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
    use nanoservo::{Error, Setting};
    nanoservo::front::track::reference_run(freq_hz, amplitude_um, shape, params, seed, record)
        .map_err(|e| match e {
            Error::Argument {
                setting: setting @ (Setting::ReferenceFrequency | Setting::ReferenceAmplitude),
                value,
                reason,
            } => CliError::Flag {
                flag: if setting == Setting::ReferenceFrequency {
                    "--freq"
                } else {
                    "--amplitude"
                },
                value,
                reason,
            },
            e => CliError::Lib(e),
        })
}

/// `--design-from`, `--design-model` and `--hysteresis`: what the controllers are designed from.
#[derive(clap::Args, Debug, Default)]
pub struct DesignArgs {
    /// Stage the controllers are designed and tuned from (a stage file, e.g. a twin from
    /// `stage build`, or the same stage as `--stage`); default: the simulated stage.
    #[arg(long)]
    design_from: Option<std::path::PathBuf>,
    /// Identified linear model (`nanoservo identify --out`) to design from: with the design
    /// stage's datasheet values it becomes the design stage (a twin); the simulated stage
    /// stays the truth.
    #[arg(long)]
    design_model: Option<std::path::PathBuf>,
    /// Identified Bouc-Wen element (`nanoservo identify-hysteresis --out`) for the design
    /// (the inverse hysteresis and the compensated gain), likewise.
    #[arg(long)]
    hysteresis: Option<std::path::PathBuf>,
}

pub use nanoservo::front::Design;

impl DesignArgs {
    /// Load the identified models given.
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

    /// The design stage for `plant` (named `plant_name`) and the parameters to design with,
    /// the files read and handed to the library's [`nanoservo::front::DesignRequest`].
    pub fn resolve(
        &self,
        setup: &SetupArgs,
        plant: &StageConfig,
        plant_name: &str,
    ) -> nanoservo::Result<Design> {
        let design_from = match &self.design_from {
            Some(p) => Some((StageConfig::from_file(p)?, p.display().to_string())),
            None => None,
        };
        let params = match &setup.params {
            Some(p) => Some((Params::from_file(p)?, p.display().to_string())),
            None => None,
        };
        let source = self.source()?;
        let source_names: Vec<String> = [&self.design_model, &self.hysteresis]
            .iter()
            .filter_map(|p| p.as_ref().map(|p| p.display().to_string()))
            .collect();
        DesignRequest {
            plant,
            plant_name,
            design_from: design_from.as_ref().map(|(s, n)| (s, n.as_str())),
            source: &source,
            source_names: &source_names,
            params: params.as_ref().map(|(p, n)| (p, n.as_str())),
        }
        .resolve()
    }
}

/// How the starting parameters were made, for the human reports.
pub fn print_start(d: &Design) -> CliResult {
    if let Some(s) = &d.start {
        out!(
            "  start       the paper's gains scaled for the design stage: first mode x {:.3}, \
             small-signal gain x {:.3}",
            s.scale.first_mode_ratio,
            s.scale.gain_ratio
        );
        for n in &s.notes {
            out!("              {n}");
        }
    }
    Ok(())
}

/// The same for JSON.
pub fn start_json(d: &Design) -> serde_json::Value {
    nanoservo::front::json::start(d.start.as_ref())
}

/// High-performance nanopositioning control: virtual piezo stage, controllers, experiments.
#[derive(Parser, Debug)]
#[command(name = "nanoservo", version, about, long_about = None)]
pub(crate) struct Cli {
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
    /// Stage files: `stage build` makes a digital twin from identified models.
    Stage(stage::StageArgs),
    /// Export a designed controller with its loop (sample period, limits, operating point,
    /// reference) for a firmware or a C host, and the host's closed-loop vectors.
    Export(export::ExportArgs),
    /// The controllers, one name per line (or `--json`): the list scripts iterate.
    Controllers(controllers::ControllersArgs),
    /// The man page or a shell's completions, generated from these command definitions.
    Generate(generate::GenerateArgs),
}

impl Command {
    /// The command's name when it was asked for `--json` (its failure is then a document
    /// too).
    fn json_name(&self) -> Option<&'static str> {
        let (name, json) = match self {
            Command::Track(a) => ("track", a.json),
            Command::Table1(a) => ("table1", a.json),
            Command::Analyze(a) => ("analyze", a.json),
            Command::Bench(a) => ("bench", a.json),
            Command::Ensemble(a) => ("ensemble", a.json),
            Command::Tune(a) => ("tune", a.json),
            Command::Identify(a) => ("identify", a.json),
            Command::IdentifyHysteresis(a) => ("identify-hysteresis", a.json),
            Command::Export(a) => ("export", a.json),
            Command::Controllers(a) => ("controllers", a.json),
            Command::Reproduce(_)
            | Command::Experiment(_)
            | Command::Stage(_)
            | Command::Generate(_) => return None,
        };
        json.then_some(name)
    }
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
            // help and version go to stdout with status 0: lost, they are an error too; so
            // they are written through the checked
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
    let json_name = cli.command.json_name();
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
        Command::Stage(args) => stage::run(&args),
        Command::Export(args) => export::run(&args),
        Command::Controllers(args) => controllers::run(&args),
        Command::Generate(args) => generate::run(&args),
    };
    match result.and_then(|()| output::flush()) {
        Ok(()) => 0,
        Err(CliError::BrokenPipe) => 141,
        Err(e) => {
            err!("error: {e}");
            failure_document(json_name, &e)
        }
    }
}

/// Under `--json`, a run that gave no usable result (status 3) still prints its document
/// (`status` says why, `error` the message); the exit status is the error's.
fn failure_document(json_name: Option<&str>, e: &CliError) -> i32 {
    if let (Some(name), CliError::Lib(lib)) = (json_name, e) {
        if let Some(doc) = nanoservo::front::json::failure(name, lib, &e.to_string()) {
            if let Err(out) = output::line(format_args!("{doc}")).and_then(|()| output::flush()) {
                return out.exit_status();
            }
        }
    }
    e.exit_status()
}
