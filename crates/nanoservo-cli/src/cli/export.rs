//! `nanoservo export`.

use super::{CliResult, choice};
use clap::Args;
use nanoservo::control::{ControllerKind, LoopBuilder, NO_SOURCE, SensingMode};
use nanoservo::export;
use nanoservo::learn::{self, LearnSpec};
use nanoservo::sim::{RunSpec, Shape};
use nanoservo::stage::StageConfig;
use nanoservo_core::deploy::{Deployable, DeployedLoop, LoopSpec, image};
use nanoservo_core::learn::{LearnForm, LearnerParams};
use std::path::{Path, PathBuf};

/// Arguments of `export`.
#[derive(Args, Debug)]
pub struct ExportArgs {
    /// Controller.
    #[arg(long, value_parser = choice(&ControllerKind::ALL, ControllerKind::name))]
    controller: ControllerKind,
    /// Sliding-mode sensing: `measured` (the deployable controller: sampled position only) or
    /// `ideal` (order 10 with the true derivative states, which each step must then be given).
    #[arg(long, value_parser = choice(&SensingMode::ALL, SensingMode::name), default_value = "measured")]
    sensing: SensingMode,
    /// Frequency of the reference the exported loop tracks (Hz).
    #[arg(long, default_value_t = 50.0, allow_negative_numbers = true)]
    freq: f64,
    /// Reference amplitude, peak (µm); default from the parameters.
    #[arg(long, allow_negative_numbers = true)]
    amplitude: Option<f64>,
    /// Reference waveform.
    #[arg(long, value_parser = choice(&[Shape::Triangle, Shape::Sine, Shape::Rounded], Shape::name), default_value = "triangle")]
    reference: Shape,
    /// Stage and parameter files.
    #[command(flatten)]
    setup: super::SetupArgs,
    /// What the controller is designed from (default: the stage).
    #[command(flatten)]
    design: super::DesignArgs,
    /// Noise seed of the closed-loop run that gives the vectors.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The export image to write (binary; the format is in `nanoservo_core::deploy::image`).
    #[arg(long)]
    out: PathBuf,
    /// Also write the host's closed-loop vectors (CSV `k,y_v,u_v`) for a replay on the target.
    #[arg(long)]
    vectors: Option<PathBuf>,
    /// Samples of vectors, from the reset [default: 4000; with `--learn`, the whole run
    /// `track --learn` simulates: the warm-up, the learning iterations and the window].
    #[arg(long)]
    steps: Option<usize>,
    /// Print one JSON object instead of the human summary.
    #[arg(long)]
    pub json: bool,
    /// A learned feedforward carried to the target (designed as `track --learn` designs it;
    /// measured sensing, and `--freq` must divide the loop rate).
    #[command(flatten)]
    learning: super::LearnArgs,
}

/// Samples of vectors of a plain export by default.
const DEFAULT_STEPS: usize = 4000;

/// What the export wrote, whichever kind.
struct Written {
    image: Vec<u8>,
    loop_spec: LoopSpec,
    order: Option<usize>,
    replay: Option<export::Replay>,
    learner: Option<LearnerParams>,
    warnings: Vec<String>,
}

/// Writes the image, then (with `--vectors`) the vectors, and replays them through the file
/// loaded back as a client would.
fn write<C: Deployable>(
    a: &ExportArgs,
    d: &DeployedLoop<C>,
    vectors: impl FnOnce() -> nanoservo::Result<export::Vectors>,
    load: impl FnOnce(&Path) -> nanoservo::Result<Box<DeployedLoop<C>>>,
) -> CliResult<(Vec<u8>, Option<export::Replay>)> {
    let image = export::image(d);
    std::fs::write(&a.out, &image).map_err(|source| nanoservo::Error::Io {
        action: "write",
        path: a.out.clone(),
        source,
    })?;
    let Some(path) = &a.vectors else {
        return Ok((image, None));
    };
    let v = vectors()?;
    export::write_vectors(path, &v)?;
    let mut loaded = load(&a.out)?;
    let r = export::replay(&mut loaded, &v);
    if r.max_abs_diff_v != 0.0 || r.faulted_steps != 0 {
        return Err(nanoservo::Error::NoSolution(format!(
            "the exported image does not replay the host's run: max |du| = {:e} V, {} faulted \
             steps (please report this)",
            r.max_abs_diff_v, r.faulted_steps
        ))
        .into());
    }
    Ok((image, Some(r)))
}

fn check_steps(steps: usize) -> CliResult {
    if (1..=export::MAX_VECTOR_STEPS).contains(&steps) {
        Ok(())
    } else {
        Err(super::CliError::Flag {
            flag: "--steps",
            value: steps.to_string(),
            reason: format!("must be between 1 and {}", export::MAX_VECTOR_STEPS),
        })
    }
}

pub fn run(a: &ExportArgs) -> CliResult {
    if let Some(n) = a.steps {
        check_steps(n)?;
    }
    let stage = a.setup.stage()?;
    let design = a.design.resolve(&a.setup, &stage, &a.setup.stage_name())?;
    design.check_sensing(a.sensing)?;
    let params = &design.params;
    let (spec, amplitude_um) =
        super::reference_run(a.freq, a.amplitude, a.reference, params, a.seed, false)?;
    // designed from the design stage; the vectors are the loop on the stage
    let w = match a.learning.spec() {
        None => export_plain(a, &stage, &design, &spec)?,
        Some(ls) => export_learned(a, &stage, &design, &spec, &ls)?,
    };
    report(a, amplitude_um, &design, &w)
}

/// The controller alone: designed, written and (with `--vectors`) replayed.
fn export_plain(
    a: &ExportArgs,
    stage: &StageConfig,
    design: &super::Design,
    spec: &RunSpec,
) -> CliResult<Written> {
    let lp = LoopBuilder::new(a.controller, &design.params, stage)
        .design_stage(&design.stage)
        .sensing(a.sensing)
        .build()?;
    let d = export::deployment(&lp, spec)?;
    let steps = a.steps.unwrap_or(DEFAULT_STEPS);
    let (image, replay) = write(
        a,
        &d,
        || export::vectors(&lp, spec, steps),
        |p| export::load(p).map(Box::new),
    )?;
    Ok(Written {
        image,
        loop_spec: *d.loop_spec(),
        order: d.derivative_order(),
        replay,
        learner: None,
        warnings: Vec::new(),
    })
}

/// The controller with its learned feedforward (the design of `track --learn`): designed,
/// written and (with `--vectors`) replayed.
fn export_learned(
    a: &ExportArgs,
    stage: &StageConfig,
    design: &super::Design,
    spec: &RunSpec,
    ls: &LearnSpec,
) -> CliResult<Written> {
    let ll = learn::design_loop(
        a.controller,
        &design.params,
        stage,
        &design.stage,
        &NO_SOURCE,
        a.sensing,
        spec,
        ls,
    )?;
    let d = export::learned_deployment(&ll, spec)?;
    let whole = export::learned_run_steps(&ll, spec);
    let steps = a.steps.unwrap_or(whole.min(export::MAX_VECTOR_STEPS));
    check_steps(steps)?;
    let (image, replay) = write(
        a,
        &d,
        || export::learned_vectors(&ll, spec, steps),
        export::load_learned,
    )?;
    let p = ll.design.params;
    let warnings = if a.vectors.is_some() {
        coverage_warnings(&p, steps)
    } else {
        Vec::new()
    };
    Ok(Written {
        image,
        loop_spec: *d.loop_spec(),
        order: d.derivative_order(),
        replay,
        learner: Some(p),
        warnings,
    })
}

/// A warning if vectors of `steps` samples end before the learner's first update or before
/// its feedforward freezes.
fn coverage_warnings(p: &LearnerParams, steps: usize) -> Vec<String> {
    let mut warnings = Vec::new();
    let n = p.period();
    let first_update = (p.start_period() as usize + 1) * n;
    let frozen = match p.form() {
        LearnForm::Ilc { iterations } if iterations > 0 => {
            Some((p.start_period() as usize + iterations as usize + 1) * n)
        }
        _ => None,
    };
    if steps <= first_update {
        warnings.push(format!(
            "the vectors ({steps} steps) end before the learner's first update (step \
             {first_update}): the replay does not exercise the learner"
        ));
    } else if let Some(f) = frozen.filter(|&f| steps <= f) {
        warnings.push(format!(
            "the vectors ({steps} steps) end before the learned feedforward freezes \
             (step {f}): the replay does not cover the frozen phase"
        ));
    }
    warnings
}

/// What was written, as JSON or in words.
fn report(a: &ExportArgs, amplitude_um: f64, design: &super::Design, w: &Written) -> CliResult {
    if a.json {
        print_json(a, amplitude_um, design, w)
    } else {
        print_human(a, amplitude_um, design, w)
    }
}

/// The learned feedforward's settings for JSON.
fn learning_json(p: &LearnerParams) -> serde_json::Value {
    let (form, iterations) = match p.form() {
        LearnForm::Ilc { iterations } => ("ilc", Some(iterations)),
        LearnForm::Rc => ("rc", None),
    };
    serde_json::json!({
        "form": form,
        "period_samples": p.period(),
        "start_period": p.start_period(),
        "iterations": iterations,
        "q_filter_taps": p.q_filter().taps().len(),
        "update_filter_taps": p.update_filter().taps().len(),
        "f_max_v": p.f_max(),
    })
}

/// The JSON document.
fn print_json(a: &ExportArgs, amplitude_um: f64, design: &super::Design, w: &Written) -> CliResult {
    let spec_loop = &w.loop_spec;
    let version = image::version_of(&w.image).unwrap_or(0);
    let learning = w.learner.as_ref().map(learning_json);
    out!(
        "{}",
        nanoservo::front::json::document(
            "export",
            serde_json::json!({
                "controller": a.controller.name(),
                "sensing": a.sensing,
                "stage": a.setup.stage_name(),
                "design_from": design.name,
                "start": super::start_json(design),
                "out": a.out.display().to_string(),
                "bytes": w.image.len(),
                "format_version": version,
                "sample_rate_hz": 1.0 / spec_loop.sample_period_s,
                "operating_point": {"y_m": spec_loop.operating_point.y, "u_v": spec_loop.operating_point.u},
                "reference": a.reference.name(),
                "freq_hz": a.freq,
                "amplitude_um": amplitude_um,
                "derivatives_per_step": w.order.map(|n| n + 1),
                "vectors": a.vectors.as_ref().map(|p| p.display().to_string()),
                "steps": w.replay.map(|r| r.steps),
                "host_replay_max_abs_diff_v": w.replay.map(|r| r.max_abs_diff_v),
                "learning": learning,
            }),
            &w.warnings
        )
    );
    Ok(())
}

/// The human summary: the image and its loop, the design, the learner, the vectors, the
/// warnings.
fn print_human(
    a: &ExportArgs,
    amplitude_um: f64,
    design: &super::Design,
    w: &Written,
) -> CliResult {
    let spec_loop = &w.loop_spec;
    let version = image::version_of(&w.image).unwrap_or(0);
    out!(
        "wrote {} ({} bytes, format version {version}): {} ({}), {} Hz loop, \
         {} {} Hz {amplitude_um} um from y0 = {:.4} um at u0 = {} V",
        a.out.display(),
        w.image.len(),
        a.controller.label(),
        a.sensing.name(),
        1.0 / spec_loop.sample_period_s,
        a.reference.name(),
        a.freq,
        spec_loop.operating_point.y * 1e6,
        spec_loop.operating_point.u,
    );
    if design.name != a.setup.stage_name() {
        out!("design from {}", design.name);
    }
    super::print_start(design)?;
    if let Some(p) = &w.learner {
        print_learner(p)?;
    }
    if let Some(n) = w.order {
        out!(
            "ideal sensing: each step needs the true derivatives y^(0..={n}) (m/s^k) \
             beside the sensor reading"
        );
    }
    if let (Some(path), Some(r)) = (&a.vectors, w.replay) {
        out!(
            "wrote {} ({} steps from the reset); the file loaded back replays them exactly \
             (max |du| = {:e} V)",
            path.display(),
            r.steps,
            r.max_abs_diff_v
        );
    }
    for warning in &w.warnings {
        out!("  warning     {warning}");
    }
    Ok(())
}

/// The learned feedforward's line of the human summary.
fn print_learner(p: &LearnerParams) -> CliResult {
    let form = match p.form() {
        LearnForm::Ilc { iterations } => {
            format!("iterative learning, frozen after {iterations} updates")
        }
        LearnForm::Rc => "repetitive control".to_string(),
    };
    out!(
        "learned feedforward: {form}, period {} samples, from period {}, Q-filter {} taps, \
         update filter {} taps",
        p.period(),
        p.start_period(),
        p.q_filter().taps().len(),
        p.update_filter().taps().len()
    );
    Ok(())
}
