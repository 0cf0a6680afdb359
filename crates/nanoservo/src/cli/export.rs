//! `nanoservo export`.

use super::{CliResult, choice};
use clap::Args;
use nanoservo::control::{ControllerKind, LoopBuilder, SensingMode};
use nanoservo::export;
use nanoservo::sim::Shape;
use nanoservo_core::deploy::image::FORMAT_VERSION;
use std::path::PathBuf;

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
    /// Identified models for the sliding-mode controllers.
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
    /// Samples of vectors, from the reset.
    #[arg(long, default_value_t = 4000)]
    steps: usize,
    /// Print one JSON object instead of the human summary.
    #[arg(long)]
    json: bool,
}

pub fn run(a: &ExportArgs) -> CliResult {
    if !(1..=export::MAX_VECTOR_STEPS).contains(&a.steps) {
        return Err(super::CliError::Flag {
            flag: "--steps",
            value: a.steps.to_string(),
            reason: format!("must be between 1 and {}", export::MAX_VECTOR_STEPS),
        });
    }
    let (params, stage) = a.setup.load()?;
    let (spec, amplitude_um) =
        super::reference_run(a.freq, a.amplitude, a.reference, &params, a.seed, false)?;
    let source = a.design.source()?;
    let lp = LoopBuilder::new(a.controller, &params, &stage)
        .sensing(a.sensing)
        .design_source(&source)
        .build()?;
    let deployment = export::deployment(&lp, &spec)?;
    let image = export::image(&deployment);
    std::fs::write(&a.out, &image).map_err(|source| nanoservo::Error::Io {
        action: "write",
        path: a.out.clone(),
        source,
    })?;
    // the written file, loaded back as a client would, replays the host's run exactly
    let replay = match &a.vectors {
        Some(path) => {
            let v = export::vectors(&lp, &spec, a.steps)?;
            export::write_vectors(path, &v)?;
            let mut loaded = export::load(&a.out)?;
            let r = export::replay(&mut loaded, &v);
            if r.max_abs_diff_v != 0.0 || r.faulted_steps != 0 {
                return Err(nanoservo::Error::NoSolution(format!(
                    "the exported image does not replay the host's run: max |du| = {:e} V, {} \
                     faulted steps (please report this)",
                    r.max_abs_diff_v, r.faulted_steps
                ))
                .into());
            }
            Some(r)
        }
        None => None,
    };
    let spec_loop = deployment.loop_spec();
    let order = deployment.derivative_order();
    if a.json {
        out!(
            "{}",
            serde_json::json!({
                "controller": a.controller.name(),
                "sensing": a.sensing,
                "out": a.out.display().to_string(),
                "bytes": image.len(),
                "format_version": FORMAT_VERSION,
                "sample_rate_hz": 1.0 / spec_loop.sample_period_s,
                "operating_point": {"y_m": spec_loop.operating_point.y, "u_v": spec_loop.operating_point.u},
                "reference": a.reference.name(),
                "freq_hz": a.freq,
                "amplitude_um": amplitude_um,
                "derivatives_per_step": order.map(|n| n + 1),
                "vectors": a.vectors.as_ref().map(|p| p.display().to_string()),
                "steps": replay.map(|r| r.steps),
                "host_replay_max_abs_diff_v": replay.map(|r| r.max_abs_diff_v),
            })
        );
    } else {
        out!(
            "wrote {} ({} bytes, format version {FORMAT_VERSION}): {} ({}), {} Hz loop, \
             {} {} Hz {amplitude_um} um from y0 = {:.4} um at u0 = {} V",
            a.out.display(),
            image.len(),
            a.controller.label(),
            a.sensing.name(),
            1.0 / spec_loop.sample_period_s,
            a.reference.name(),
            a.freq,
            spec_loop.operating_point.y * 1e6,
            spec_loop.operating_point.u,
        );
        if let Some(n) = order {
            out!(
                "ideal sensing: each step needs the true derivatives y^(0..={n}) (m/s^k) \
                 beside the sensor reading"
            );
        }
        if let (Some(path), Some(r)) = (&a.vectors, replay) {
            out!(
                "wrote {} ({} steps from the reset); the file loaded back replays them exactly \
                 (max |du| = {:e} V)",
                path.display(),
                r.steps,
                r.max_abs_diff_v
            );
        }
    }
    Ok(())
}
