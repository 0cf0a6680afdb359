//! `nanoservo reproduce`: every table and figure of the paper's evaluation, and a report.

use super::figures;
use super::protocol::{FREQUENCIES_HZ, INCREMENTS_PCT, SEED, SHOWCASE_FREQ_HZ};
use super::report::{self, Outputs};
use super::table1::{self, Cell, tuned_cells, tuned_title};
use crate::analysis;
use crate::control::{ControllerKind, Params, SensingMode, Setup};
use crate::error::{Result, Setting};
use crate::optimize::DifferentialEvolution;
use crate::stage::StageConfig;
use crate::tune::{self, Objective, TuneSpec};
use crate::util::file_io;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Progress reporting: a bar on a terminal, a plain log otherwise.
pub trait Progress {
    /// Start a step.
    fn begin(&mut self, what: &str);
    /// Finish the current step.
    fn done(&mut self, what: &str, seconds: f64);
}

fn write(path: &Path, text: &str) -> Result<PathBuf> {
    file_io::write_text(path, text)?;
    Ok(path.to_path_buf())
}

/// Steps of [`run`], for a progress bar.
pub const STEPS: usize = 10;

/// Run everything into `out`.
///
/// # Errors
/// A budget below the minimum, an output that cannot be written, or any step's failure.
pub fn run(
    params: &Params,
    stage: &StageConfig,
    out: &Path,
    tune_budget: usize,
    progress: &mut dyn Progress,
) -> Result<Outputs> {
    tune::check_budget(Setting::ReproduceTuneBudget, tune_budget)?;
    std::fs::create_dir_all(out).map_err(file_io::io_error("create", out))?;
    let mut o = Outputs {
        tune_budget,
        ..Outputs::default()
    };
    macro_rules! step {
        ($name:expr, $body:block) => {{
            progress.begin($name);
            let t0 = Instant::now();
            let r = $body;
            let dt = t0.elapsed().as_secs_f64();
            progress.done($name, dt);
            o.timings.push(($name.to_string(), dt));
            r
        }};
    }
    step!("Table 1, measured sensing", {
        o.table_measured = held(
            table1::run(params, Setup::on(stage), SensingMode::Measured, SEED)?,
            stage,
        )?;
    });
    step!("Table 1, ideal sensing", {
        o.table_ideal = held(
            table1::run(params, Setup::on(stage), SensingMode::Ideal, SEED)?,
            stage,
        )?;
    });
    step!("Auto-tuning every controller", {
        for k in ControllerKind::ALL {
            let spec = TuneSpec {
                controller: k,
                objective: Objective::Max,
                freqs_hz: FREQUENCIES_HZ.to_vec(),
                budget: tune_budget,
                // the reference stage is the truth the simulator runs: no model error to survive
                robust: *stage != StageConfig::reference(),
            };
            let t = tune::tune(
                &spec,
                params,
                Setup::on(stage),
                &DifferentialEvolution { seed: SEED },
                &|_, _| {},
            )?;
            o.tuned.push((k, t));
        }
    });
    let tuned = tuned_cells(&o.tuned, &o.table_measured);
    o.files.push(write(
        &out.join("table1.csv"),
        &table_csv(&o.table_measured, &o.table_ideal, &tuned),
    )?);
    o.files.push(write(
        &out.join("table1.md"),
        &format!(
            "{}\n{}\n{}",
            table1::markdown(&o.table_measured, &table1::title(SensingMode::Measured)),
            table1::markdown(&o.table_ideal, &table1::title(SensingMode::Ideal)),
            table1::markdown(&tuned, &tuned_title(tune_budget))
        ),
    )?);
    step!("Fig. 1B: frequency response and identified model", {
        let d = figures::fig1b::compute(stage)?;
        o.files
            .extend(save(&figures::fig1b::figure(&d), out, "fig1b_frf")?);
        o.frf = Some(d.summary);
    });
    step!("Fig. 4: reaching laws", {
        let d = figures::fig4::compute(params)?;
        o.files
            .extend(save(&figures::fig4::figure(&d), out, "fig4_reaching_laws")?);
        o.reaching = Some(d.summary);
    });
    step!("Fig. 5: surfaces and phase plane", {
        let d = figures::fig5::compute(params, stage, SHOWCASE_FREQ_HZ)?;
        o.files
            .extend(save(&figures::fig5::figure(&d), out, "fig5_phase")?);
    });
    step!("Fig. 6: tracking", {
        let d = figures::fig6::compute(params, stage, &FREQUENCIES_HZ)?;
        o.files
            .extend(save(&figures::fig6::figure(&d), out, "fig6_tracking")?);
    });
    step!("Fig. 7: robustness", {
        let d = figures::fig7::compute(params, stage, SHOWCASE_FREQ_HZ, &INCREMENTS_PCT)?;
        o.files
            .extend(save(&figures::fig7::figure(&d), out, "fig7_robustness")?);
        o.robustness = d.points;
    });
    step!("Stability numbers", {
        o.stability = Some(analysis::stability_report(
            params,
            stage,
            None,
            SHOWCASE_FREQ_HZ,
        )?);
    });
    let report = report::render(params, &o);
    o.files.push(write(&out.join("report.md"), &report)?);
    Ok(o)
}

/// The cells; on the reference stage, the first loop that did not hold is an error (the
/// paper's evaluation needs every cell; on another stage the table says which did not hold).
fn held(cells: Vec<Cell>, stage: &StageConfig) -> Result<Vec<Cell>> {
    if *stage != StageConfig::reference() {
        return Ok(cells);
    }
    if let Some(c) = cells.iter().find(|c| c.diverged.is_some()) {
        return Err(crate::error::Error::Diverged {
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

/// `table1.csv`: one row per cell and sensing mode, ours beside the paper's.
pub fn table_csv(measured: &[Cell], ideal: &[Cell], tuned: &[Cell]) -> String {
    let mut s = String::from(
        "sensing,controller,freq_hz,rms_pct,max_pct,paper_rms_pct,paper_max_pct,order\n",
    );
    for (mode, cells) in [
        ("measured", measured),
        ("ideal", ideal),
        ("measured-autotuned", tuned),
    ] {
        for c in cells {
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
