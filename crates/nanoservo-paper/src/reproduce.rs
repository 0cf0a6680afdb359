//! `nanoservo reproduce`: every table and figure of the paper's evaluation, the evidence beyond
//! it (the fair comparison, ensembles, ablations, the sampled-loop analysis), and a report.
//!
//! What takes minutes (every tuning and the ensembles) and the ablations are read from the
//! shipped results ([`super::precomputed`]); `retune` recomputes them first and writes them
//! where asked. Everything else is computed here, including the tuned sets' own figures on the
//! stage. The steps are independent and run concurrently (each is deterministic, so the outputs
//! do not depend on the schedule); the files are listed in a fixed order.

use super::ablations;
use super::figures;
use super::figures::learning::LearningData;
use super::figures::{FrfSummary, LoopSummary, ReachingSummary, RobustnessPoint};
use super::ppfi_limit;
use super::ppfi_limit::PpfiLimit;
use super::precomputed::{self, Precomputed, RetuneSettings, SetKind};
use super::protocol::{
    FREQUENCIES_HZ, INCREMENTS_PCT, INCREMENTS_SIGNED_PCT, LEARN_ITERATIONS, SEED, SHOWCASE_FREQ_HZ,
};
use super::report::{self, Order10Run};
use super::table1::{self, Cell};
use nanoservo::analysis::{self, SampledLawReport, StabilityReport};
use nanoservo::control::{ControllerKind, LoopBuilder, Params, SensingMode, Setup, smc};
use nanoservo::error::ParamContext;
use nanoservo::error::{Error, Result};
use nanoservo::io as file_io;
use nanoservo::sim::RunSpec;
use nanoservo::stage::StageConfig;
use nanoservo::tune::{self, Objective, TuneSpec};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

pub use super::report::Outputs;

/// Progress reporting: a bar on a terminal, a plain log otherwise. Steps run concurrently,
/// so the calls come from several threads.
pub trait Progress: Sync {
    /// A step starts.
    fn begin(&self, what: &str);
    /// Within a step: `done` of `total` units (the retuning's stages).
    fn advance(&self, what: &str, done: usize, total: usize);
    /// A step ends after `seconds`.
    fn done(&self, what: &str, seconds: f64);
}

fn write(path: &Path, text: &str) -> Result<PathBuf> {
    file_io::write_text(path, text)?;
    Ok(path.to_path_buf())
}

/// The steps of [`run`], in the order the report lists them.
const STEP_NAMES: [&str; 15] = [
    "Shipped results (tunings, ensembles, ablations)",
    "Table 1, measured sensing",
    "Table 1, ideal sensing",
    "The tuned sets on the stage",
    "Sampled-loop analysis and the order-10 measured run",
    "Fig. 1B: frequency response and identified model",
    "Fig. 4: reaching laws",
    "Fig. 5: surfaces and phase plane",
    "Fig. 6: tracking",
    "Fig. 7: robustness",
    "Loop of the linear controllers",
    "PPF+I limit",
    "Learned feedforward (beyond the paper)",
    "Stability numbers",
    "Report",
];

/// Steps of [`run`], for a progress bar.
pub const STEPS: usize = STEP_NAMES.len();

/// What to recompute.
#[derive(Clone, Debug, Default)]
pub struct ReproduceOptions {
    /// Recompute the shipped results with these settings and write them into this directory
    /// (`None`: read the shipped ones).
    pub retune: Option<(PathBuf, RetuneSettings)>,
}

/// The steps of [`run`], each an index into [`STEP_NAMES`].
#[derive(Clone, Copy, Debug)]
enum Step {
    /// Reading the shipped results, or recomputing them.
    Results,
    Measured,
    Ideal,
    Sets,
    Sampled,
    Fig1b,
    Fig4,
    Fig5,
    Fig6,
    Fig7,
    Loop,
    Ppfi,
    Learning,
    Stability,
    Report,
}

impl Step {
    /// The step's name in the progress log and the report's timings.
    fn name(self) -> &'static str {
        STEP_NAMES[self as usize]
    }
}

/// A step's result and its wall time (s); `None` until it ran.
type Timed<T> = Option<(Result<T>, f64)>;

/// `f` timed and reported to `progress` as `step`.
fn timed<T>(progress: &dyn Progress, step: Step, f: impl FnOnce() -> Result<T>) -> Timed<T> {
    let name = step.name();
    progress.begin(name);
    let t0 = Instant::now();
    let r = f();
    let dt = t0.elapsed().as_secs_f64();
    progress.done(name, dt);
    Some((r, dt))
}

/// A finished step's result, its time added to `timings`.
fn take_step<T>(timings: &mut Vec<(String, f64)>, step: Step, done: Timed<T>) -> Result<T> {
    let name = step.name();
    let (r, dt) = done.ok_or_else(|| Error::NoSolution(format!("{name} did not run")))?;
    timings.push((name.to_string(), dt));
    r
}

/// The sampled-loop analysis and its companions, as the report quotes them.
struct SampledEvidence {
    sampled: Vec<(&'static str, SampledLawReport)>,
    order10: Vec<Order10Run>,
    inverse_b_sections: (usize, usize),
    oustaloup_slowest_pole: Option<(f64, f64)>,
    stand_in: Vec<(usize, f64)>,
}

fn sampled_evidence(params: &Params, stage: &StageConfig) -> Result<SampledEvidence> {
    let cases = analysis::standard_cases(params, stage, &INCREMENTS_SIGNED_PCT);
    let sampled = cases
        .par_iter()
        .map(|(law, c)| Ok((*law, analysis::sampled_law(params, stage, c)?)))
        .collect::<Result<_>>()?;
    let pr = &params.proposed;
    let n = pr.p.len() + 1;
    let stand_in = [0, 1]
        .into_iter()
        .map(|d| {
            Ok((
                d,
                analysis::emulation_spectral_radius(
                    n,
                    pr.beta,
                    pr.phi1,
                    stage.sample_period_s(),
                    d,
                )?,
            ))
        })
        .collect::<Result<_>>()?;
    Ok(SampledEvidence {
        sampled,
        order10: order10_runs(params, stage)?,
        inverse_b_sections: inverse_b_sections(params, stage)?,
        oustaloup_slowest_pole: oustaloup_slowest_pole(params, stage)?,
        stand_in,
    })
}

/// The tuned and robust-tuned sets scored on the stage: `(kind, controller, cells)`.
type SetRuns = Vec<(SetKind, ControllerKind, Vec<(f64, f64, f64)>)>;

fn score_sets(params: &Params, stage: &StageConfig, pre: &Precomputed) -> Result<SetRuns> {
    let sets = pre.sets(params, &RetuneSettings::default())?;
    let jobs: Vec<(SetKind, ControllerKind, Params)> = sets
        .into_iter()
        .filter(|(kind, _)| *kind != SetKind::Paper)
        .flat_map(|(kind, set)| set.into_iter().map(move |(k, p)| (kind, k, p)))
        .collect();
    Ok(jobs
        .par_iter()
        .map(|(kind, k, p)| {
            let scored = tune::score(
                &TuneSpec::new(*k, Objective::Max, FREQUENCIES_HZ.to_vec(), 0),
                p,
                Setup::on(stage),
            );
            (*kind, *k, scored.cells)
        })
        .collect())
}

/// Run everything into `out`.
///
/// # Errors
/// An output that cannot be written, a shipped file that does not parse, or any step's
/// failure (the first in the order the report lists the steps).
pub fn run(
    params: &Params,
    stage: &StageConfig,
    out: &Path,
    options: &ReproduceOptions,
    progress: &dyn Progress,
) -> Result<Outputs> {
    let start = Instant::now();
    std::fs::create_dir_all(out).map_err(file_io::io_error("create", out))?;
    let mut o = Outputs {
        loop_rate_hz: stage.timing.sample_rate_hz,
        ..Outputs::default()
    };
    // the shipped results first: the tuned sets' step needs them
    let pre = shipped_results(params, stage, options, progress, &mut o)?;
    let steps = run_concurrently(params, stage, out, &pre, progress);
    let figure_files = take_concurrent(steps, &mut o)?;
    write_tables(out, &pre, &mut o)?;
    let ensemble_files = ensemble_figure(out, &pre, &mut o)?;
    o.ablations = pre.ablations.cells()?;
    o.files.extend(figure_files.in_order(ensemble_files));
    write_csvs(out, &pre, &mut o)?;
    o.wall_s = start.elapsed().as_secs_f64();
    write_report(params, stage, out, &pre, progress, &mut o)?;
    Ok(o)
}

/// The first step: the shipped results read (and checked against the current inputs), or
/// recomputed and written where `options` says; what the report says of them goes to `o`.
fn shipped_results(
    params: &Params,
    stage: &StageConfig,
    options: &ReproduceOptions,
    progress: &dyn Progress,
    o: &mut Outputs,
) -> Result<Precomputed> {
    let pre = timed(progress, Step::Results, || match &options.retune {
        Some((dir, settings)) => {
            let p = precomputed::regenerate(params, stage, settings, &|what, done, total| {
                if total > 0 {
                    progress.advance(what, done, total)
                } else {
                    progress.begin(what)
                }
            })?;
            let files = p.write(dir)?;
            Ok((p, files, Some(dir.clone()), vec![]))
        }
        None => {
            let p = Precomputed::shipped()?;
            let stale = p.stale(params, stage, &RetuneSettings::default());
            Ok((p, vec![], None, stale))
        }
    });
    let (pre, retuned_files, retuned_into, stale) = take_step(&mut o.timings, Step::Results, pre)?;
    o.files.extend(retuned_files);
    o.retuned_into = retuned_into;
    o.stale = stale;
    Ok(pre)
}

/// The steps that run concurrently, each with its time; a figure's step also returns the
/// files it wrote.
#[derive(Default)]
struct Concurrent {
    measured: Timed<Vec<Cell>>,
    ideal: Timed<Vec<Cell>>,
    sets: Timed<SetRuns>,
    sampled: Timed<SampledEvidence>,
    fig1b: Timed<(FrfSummary, Vec<PathBuf>)>,
    fig4: Timed<(ReachingSummary, Vec<PathBuf>)>,
    fig5: Timed<(Vec<f64>, Vec<PathBuf>)>,
    fig6: Timed<Vec<PathBuf>>,
    fig7: Timed<(Vec<RobustnessPoint>, Vec<PathBuf>)>,
    fig_loop: Timed<(Vec<LoopSummary>, Vec<PathBuf>)>,
    ppfi: Timed<PpfiLimit>,
    learning: Timed<(LearningData, Vec<PathBuf>)>,
    stability: Timed<StabilityReport>,
}

/// Every step but the first and the report, concurrently (each is deterministic, so the
/// results do not depend on the schedule); returns when all have run.
fn run_concurrently(
    params: &Params,
    stage: &StageConfig,
    out: &Path,
    pre: &Precomputed,
    progress: &dyn Progress,
) -> Concurrent {
    let mut c = Concurrent::default();
    let table = |sensing| held(table1::run(params, Setup::on(stage), sensing, SEED)?, stage);
    rayon::scope(|sc| {
        // longest first: the ideal-sensing runs at 1 MHz, then the rest
        sc.spawn(|_| c.ideal = timed(progress, Step::Ideal, || table(SensingMode::Ideal)));
        sc.spawn(|_| {
            c.sampled = timed(progress, Step::Sampled, || sampled_evidence(params, stage));
        });
        sc.spawn(|_| c.fig1b = timed(progress, Step::Fig1b, || fig1b(stage, out)));
        sc.spawn(|_| {
            c.stability = timed(progress, Step::Stability, || {
                analysis::stability_report(params, stage, None, SHOWCASE_FREQ_HZ)
            });
        });
        sc.spawn(|_| c.sets = timed(progress, Step::Sets, || score_sets(params, stage, pre)));
        sc.spawn(|_| c.fig5 = timed(progress, Step::Fig5, || fig5(params, stage, out)));
        sc.spawn(|_| {
            c.measured = timed(progress, Step::Measured, || table(SensingMode::Measured));
        });
        sc.spawn(|_| c.fig6 = timed(progress, Step::Fig6, || fig6(params, stage, out)));
        sc.spawn(|_| c.fig7 = timed(progress, Step::Fig7, || fig7(params, stage, out)));
        sc.spawn(|_| c.fig4 = timed(progress, Step::Fig4, || fig4(params, out)));
        sc.spawn(|_| {
            c.learning = timed(progress, Step::Learning, || learning(params, stage, out));
        });
        sc.spawn(|_| {
            c.ppfi = timed(progress, Step::Ppfi, || {
                ppfi_limit::compute(params, stage, FREQUENCIES_HZ[0])
            });
        });
        sc.spawn(|_| c.fig_loop = timed(progress, Step::Loop, || fig_loop(params, stage, out)));
    });
    c
}

/// The files of the figures drawn by the concurrent steps.
struct FigureFiles {
    fig1b: Vec<PathBuf>,
    fig4: Vec<PathBuf>,
    fig5: Vec<PathBuf>,
    fig6: Vec<PathBuf>,
    fig7: Vec<PathBuf>,
    fig_loop: Vec<PathBuf>,
    learning: Vec<PathBuf>,
}

impl FigureFiles {
    /// Every figure's files in the figures' order, Fig. 7's ensemble form (`fig7_ensemble`)
    /// after Fig. 7.
    fn in_order(self, fig7_ensemble: Vec<PathBuf>) -> impl Iterator<Item = PathBuf> {
        [
            self.fig1b,
            self.fig4,
            self.fig5,
            self.fig6,
            self.fig7,
            fig7_ensemble,
            self.fig_loop,
            self.learning,
        ]
        .into_iter()
        .flatten()
    }
}

/// The concurrent steps' results into `o`, in [`STEP_NAMES`] order (the first failure is the
/// error); the figures' files returned.
fn take_concurrent(c: Concurrent, o: &mut Outputs) -> Result<FigureFiles> {
    let t = &mut o.timings;
    o.table_measured = take_step(t, Step::Measured, c.measured)?;
    o.table_ideal = take_step(t, Step::Ideal, c.ideal)?;
    for (kind, k, cells) in take_step(t, Step::Sets, c.sets)? {
        let cells = table1::cells_of(k, &cells, &o.table_measured);
        match kind {
            SetKind::Tuned => o.tuned_cells.extend(cells),
            _ => o.robust_cells.extend(cells),
        }
    }
    let ev = take_step(t, Step::Sampled, c.sampled)?;
    o.sampled = ev.sampled;
    o.order10 = ev.order10;
    o.inverse_b_sections = ev.inverse_b_sections;
    o.oustaloup_slowest_pole = ev.oustaloup_slowest_pole;
    o.stand_in = ev.stand_in;
    let (frf, fig1b) = take_step(t, Step::Fig1b, c.fig1b)?;
    let (reaching, fig4) = take_step(t, Step::Fig4, c.fig4)?;
    let (surface_peaks, fig5) = take_step(t, Step::Fig5, c.fig5)?;
    let fig6 = take_step(t, Step::Fig6, c.fig6)?;
    let (robustness, fig7) = take_step(t, Step::Fig7, c.fig7)?;
    let (loops, fig_loop) = take_step(t, Step::Loop, c.fig_loop)?;
    o.ppfi_limit = Some(take_step(t, Step::Ppfi, c.ppfi)?);
    let (learned, learning) = take_step(t, Step::Learning, c.learning)?;
    o.stability = Some(take_step(t, Step::Stability, c.stability)?);
    o.frf = Some(frf);
    o.reaching = Some(reaching);
    o.surface_peaks_us = surface_peaks;
    o.robustness = robustness;
    o.loops = loops;
    o.learning = Some(learned);
    Ok(FigureFiles {
        fig1b,
        fig4,
        fig5,
        fig6,
        fig7,
        fig_loop,
        learning,
    })
}

/// `table1.csv` and `table1.md`: the paper-gain tables in both sensing modes, the auto-tuned
/// and the robust-tuned ones.
fn write_tables(out: &Path, pre: &Precomputed, o: &mut Outputs) -> Result<()> {
    o.files.push(write(
        &out.join("table1.csv"),
        &table_csv(&[
            ("measured", &o.table_measured),
            ("ideal", &o.table_ideal),
            ("measured-autotuned", &o.tuned_cells),
            ("measured-robust-tuned", &o.robust_cells),
        ]),
    )?);
    o.files.push(write(
        &out.join("table1.md"),
        &format!(
            "{}\n{}\n{}\n{}",
            table1::markdown(&o.robust_cells, &report::robust_title(pre)),
            table1::markdown(&o.table_measured, &table1::title(SensingMode::Measured)),
            table1::markdown(&o.table_ideal, &table1::title(SensingMode::Ideal)),
            table1::markdown(&o.tuned_cells, &table1::tuned_title(pre.tuned.budget))
        ),
    )?);
    Ok(())
}

/// Fig. 7 over the shipped ensembles (cheap: their summaries), beside the nominal cells of
/// `o`'s tables; its points into `o`, its files returned.
fn ensemble_figure(out: &Path, pre: &Precomputed, o: &mut Outputs) -> Result<Vec<PathBuf>> {
    let nominal = |set: SetKind, k: ControllerKind| {
        let cells = match set {
            SetKind::Paper => &o.table_measured,
            SetKind::Tuned => &o.tuned_cells,
            SetKind::Robust => &o.robust_cells,
        };
        cells
            .iter()
            .find(|c| c.controller == k && c.freq_hz == pre.ensemble.freq_hz)
            .and_then(|c| c.max_pct)
    };
    let points = figures::fig7_ensemble::compute(pre, &[SetKind::Paper, SetKind::Robust], &nominal);
    let files = save(
        &figures::fig7_ensemble::figure(&points, pre.ensemble.freq_hz, pre.ensemble.samples),
        out,
        "fig7_ensemble",
    )?;
    o.ensemble_points = points;
    Ok(files)
}

/// `learning.csv`, `learning.md`, `ensemble.csv` and `ablations.csv`.
fn write_csvs(out: &Path, pre: &Precomputed, o: &mut Outputs) -> Result<()> {
    if let Some(learned) = &o.learning {
        let csv = figures::learning::csv(learned, &o.table_measured);
        let md = figures::learning::markdown(learned, &o.table_measured);
        o.files.push(write(&out.join("learning.csv"), &csv)?);
        o.files.push(write(&out.join("learning.md"), &md)?);
    }
    o.files
        .push(write(&out.join("ensemble.csv"), &ensemble_csv(pre))?);
    o.files.push(write(
        &out.join("ablations.csv"),
        &ablations::csv(&o.ablations),
    )?);
    Ok(())
}

/// The last step: `report.md` from everything in `o`.
fn write_report(
    params: &Params,
    stage: &StageConfig,
    out: &Path,
    pre: &Precomputed,
    progress: &dyn Progress,
    o: &mut Outputs,
) -> Result<()> {
    let report = timed(progress, Step::Report, || {
        let text = report::render(params, stage, o, pre);
        write(&out.join("report.md"), &text)
    });
    let (path, dt) = report.ok_or_else(|| Error::NoSolution("the report did not run".into()))?;
    o.timings.push((Step::Report.name().to_string(), dt));
    o.files.push(path?);
    Ok(())
}

/// Fig. 1B computed and drawn: its numbers and files.
fn fig1b(stage: &StageConfig, out: &Path) -> Result<(FrfSummary, Vec<PathBuf>)> {
    let d = figures::fig1b::compute(stage)?;
    let files = save(&figures::fig1b::figure(&d), out, "fig1b_frf")?;
    Ok((d.summary, files))
}

/// Fig. 4 computed and drawn: its numbers and files.
fn fig4(params: &Params, out: &Path) -> Result<(ReachingSummary, Vec<PathBuf>)> {
    let d = figures::fig4::compute(params)?;
    let files = save(&figures::fig4::figure(&d), out, "fig4_reaching_laws")?;
    Ok((d.summary, files))
}

/// Fig. 5 computed and drawn: each surface's peak after the first turn-around (µs), and
/// the files.
fn fig5(params: &Params, stage: &StageConfig, out: &Path) -> Result<(Vec<f64>, Vec<PathBuf>)> {
    let d = figures::fig5::compute(params, stage, SHOWCASE_FREQ_HZ)?;
    let files = save(&figures::fig5::figure(&d), out, "fig5_phase")?;
    Ok((d.peak_after_turn_us, files))
}

/// Fig. 6 computed and drawn: its files.
fn fig6(params: &Params, stage: &StageConfig, out: &Path) -> Result<Vec<PathBuf>> {
    let d = figures::fig6::compute(params, stage, &FREQUENCIES_HZ)?;
    save(&figures::fig6::figure(&d), out, "fig6_tracking")
}

/// Fig. 7 computed and drawn: its points and files.
fn fig7(
    params: &Params,
    stage: &StageConfig,
    out: &Path,
) -> Result<(Vec<RobustnessPoint>, Vec<PathBuf>)> {
    let d = figures::fig7::compute(params, stage, SHOWCASE_FREQ_HZ, &INCREMENTS_PCT)?;
    let files = save(&figures::fig7::figure(&d), out, "fig7_robustness")?;
    Ok((d.points, files))
}

/// The linear controllers' loop figure computed and drawn: its numbers and files.
fn fig_loop(
    params: &Params,
    stage: &StageConfig,
    out: &Path,
) -> Result<(Vec<LoopSummary>, Vec<PathBuf>)> {
    let d = figures::fig_loop::compute(params, stage)?;
    let files = save(&figures::fig_loop::figure(&d), out, "fig_loop")?;
    Ok((d.summary(), files))
}

/// The learned feedforward (beyond the paper) computed and drawn: its data and files.
fn learning(
    params: &Params,
    stage: &StageConfig,
    out: &Path,
) -> Result<(LearningData, Vec<PathBuf>)> {
    let d = figures::learning::compute(params, stage, &FREQUENCIES_HZ, LEARN_ITERATIONS)?;
    let files = save(&figures::learning::figure(&d), out, "fig_learning")?;
    Ok((d, files))
}

/// The cells; on the reference stage, the first loop that did not hold is an error (the
/// paper's evaluation needs every cell; on another stage the table says which did not hold).
fn held(cells: Vec<Cell>, stage: &StageConfig) -> Result<Vec<Cell>> {
    if *stage != StageConfig::reference() {
        return Ok(cells);
    }
    if let Some(c) = cells.iter().find(|c| c.diverged.is_some()) {
        return Err(Error::Diverged {
            t_s: 0.0,
            reason: format!(
                "{} at {} Hz: {}",
                c.controller.name(),
                c.freq_hz,
                c.diverged.as_deref().unwrap_or("")
            ),
        });
    }
    Ok(cells)
}

fn save(fig: &super::plot::Figure, out: &Path, stem: &str) -> Result<Vec<PathBuf>> {
    let p = out.join(stem);
    fig.save(&p)?;
    Ok(vec![p.with_extension("png"), p.with_extension("svg")])
}

/// The printed order-10 law under measured sensing (`smc.measured_order = 10`,
/// `smc.measured_beta` = the printed `β`), as it runs: Table 1's frequencies, and the first
/// mode +5 % at the lowest.
fn order10_runs(params: &Params, stage: &StageConfig) -> Result<Vec<Order10Run>> {
    let mut p = params.clone();
    p.smc.measured_order = p.proposed.p.len() + 1;
    p.smc.measured_beta = p.proposed.beta;
    let mut jobs: Vec<(f64, f64)> = FREQUENCIES_HZ.iter().map(|&f| (f, 0.0)).collect();
    jobs.push((FREQUENCIES_HZ[0], 5.0));
    jobs.par_iter()
        .map(|&(freq_hz, shift)| {
            let plant = stage.with_mode1_shift(shift)?;
            let lp = LoopBuilder::new(ControllerKind::Fotsmc, &p, &plant)
                .design_stage(stage)
                .build()?;
            let r = lp.run(&RunSpec::triangle(&p.reference, freq_hz));
            Ok(Order10Run {
                freq_hz,
                mode1_shift_pct: shift,
                rms_pct: r.as_ref().ok().map(|o| o.metrics.rms_pct),
                max_pct: r.as_ref().ok().map(|o| o.metrics.max_pct),
                failure: r.err().map(|e| e.to_string()),
            })
        })
        .collect()
}

/// The slowest pole of the proposed law's `D^-μ1` sections at the stage's rate, `(|z|, Hz)`.
fn oustaloup_slowest_pole(params: &Params, stage: &StageConfig) -> Result<Option<(f64, f64)>> {
    let rp = nanoservo::control::fotsmc::reaching_params(params)?;
    let [lo, hi] = params.smc.oustaloup_band_hz;
    let t = stage.sample_period_s();
    let o = nanoservo_core::filter::fractional::OustaloupParams::new(
        -rp.mu1(),
        lo,
        hi,
        params.smc.oustaloup_n,
        t,
    )
    .param_context("D^-mu1")?;
    // first-order sections: the pole is -a1
    Ok(o.sections()
        .iter()
        .map(|s| -s.a[0])
        .filter(|z| *z > 0.0)
        .fold(None, |best: Option<f64>, z| {
            Some(best.map_or(z, |b| b.max(z)))
        })
        .map(|z| (z, -z.ln() / (2.0 * std::f64::consts::PI * t))))
}

/// The `1/B(s)` sections of eq. (33) in the shipped designs, `(measured, ideal)`.
fn inverse_b_sections(params: &Params, stage: &StageConfig) -> Result<(usize, usize)> {
    let n = |sensing, st: &StageConfig| -> Result<usize> {
        Ok(smc::plan(params, st, sensing)?
            .core
            .design()
            .inverse_b_sections()
            .len())
    };
    Ok((
        n(SensingMode::Measured, stage)?,
        n(SensingMode::Ideal, &stage.idealised_timing())?,
    ))
}

/// `table1.csv`: one row per cell and table, ours beside the paper's.
fn table_csv(tables: &[(&str, &[Cell])]) -> String {
    let mut s = String::from(
        "sensing,controller,freq_hz,rms_pct,max_pct,paper_rms_pct,paper_max_pct,order\n",
    );
    for (mode, cells) in tables {
        for c in *cells {
            let _ = writeln!(
                s,
                "{mode},{},{},{},{},{},{},{}",
                c.controller.name(),
                c.freq_hz,
                c.rms_pct.map_or(String::new(), |v| format!("{v:.4}")),
                c.max_pct.map_or(String::new(), |v| format!("{v:.4}")),
                c.paper_rms_pct.map_or(String::new(), |v| format!("{v:.2}")),
                c.paper_max_pct.map_or(String::new(), |v| format!("{v:.2}")),
                c.order.map_or(String::new(), |n| n.to_string())
            );
        }
    }
    s
}

/// `ensemble.csv`: the shipped ensembles' summaries.
fn ensemble_csv(pre: &Precomputed) -> String {
    let mut s = String::from(
        "set,controller,spread_pct,freq_hz,samples,fraction_stable,max_pct_median,max_pct_p95,rms_pct_median,rms_pct_p95\n",
    );
    let f = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.4}"));
    for r in &pre.ensemble.summary {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{:.4},{},{},{},{}",
            match r.set {
                SetKind::Paper => "paper",
                SetKind::Tuned => "tuned",
                SetKind::Robust => "robust",
            },
            r.controller,
            r.spread_pct,
            pre.ensemble.freq_hz,
            pre.ensemble.samples,
            r.fraction_stable,
            f(r.max_pct_median),
            f(r.max_pct_p95),
            f(r.rms_pct_median),
            f(r.rms_pct_p95)
        );
    }
    s
}
