//! Cost of one control step and closed-loop simulation rate (`nanoservo bench`).
//!
//! Step costs use realistic inputs: the inputs each controller saw in a recorded closed-loop
//! run (a triangle on the stage, at the frequency the caller gives), replayed in a loop. Costs are medians over
//! batches of 1000 steps; speed belongs here, never in tests.

use nanoservo::control::{AnyController, ControllerKind, LoopBuilder, Params, SensingMode};
use nanoservo::error::Result;
use nanoservo::sim::{self, REFERENCE_DERIVATIVES, RunSpec};
use nanoservo::stage::StageConfig;
use nanoservo_core::{Controller, Fault, OperatingPoint, StepInput};
use std::hint::black_box;
use std::time::Instant;

type Row = [f64; REFERENCE_DERIVATIVES];

/// The inputs of a closed-loop run, to replay.
#[derive(Clone, Debug, Default)]
pub struct RecordedInputs {
    reference: Vec<Row>,
    ahead: Vec<Row>,
    y: Vec<f64>,
    derivatives: Vec<Row>,
    order: usize,
    op: Option<OperatingPoint>,
}

struct Recorder<'a> {
    inner: AnyController,
    rec: &'a mut RecordedInputs,
}

impl Controller for Recorder<'_> {
    fn step(&mut self, input: &StepInput<'_>) -> f64 {
        let copy = |s: Option<&[f64]>| {
            let mut r = [0.0; REFERENCE_DERIVATIVES];
            if let Some(s) = s {
                let n = s.len().min(REFERENCE_DERIVATIVES);
                r[..n].copy_from_slice(&s[..n]);
            }
            r
        };
        self.rec.reference.push(copy(Some(input.reference)));
        self.rec.ahead.push(copy(input.reference_ahead));
        self.rec.y.push(input.y);
        if let Some(d) = input.derivatives {
            self.rec.order = d.len() - 1;
            self.rec.derivatives.push(copy(Some(d)));
        }
        self.inner.step(input)
    }
    fn reset(&mut self, op: OperatingPoint) -> std::result::Result<(), Fault> {
        self.rec.op = Some(op);
        self.inner.reset(op)
    }
    fn fault(&self) -> Option<Fault> {
        self.inner.fault()
    }
    fn last_step_fault(&self) -> Option<Fault> {
        self.inner.last_step_fault()
    }
}

/// The sensing modes `kind` is benchmarked in: the sliding-mode controllers at the paper's
/// order 10 (ideal sensing, the heaviest case) and as deployed (measured sensing); the linear
/// ones see only the position either way.
pub fn sensing_modes(kind: ControllerKind) -> &'static [SensingMode] {
    if kind.is_sliding_mode() {
        &[SensingMode::Ideal, SensingMode::Measured]
    } else {
        &[SensingMode::Measured]
    }
}

/// Record the inputs of `periods` periods of a triangle at `freq_hz` tracked by `kind`.
///
/// # Errors
/// The controller cannot be built or the run diverges.
pub fn record(
    kind: ControllerKind,
    params: &Params,
    stage: &StageConfig,
    sensing: SensingMode,
    periods: u32,
    freq_hz: f64,
) -> Result<(RecordedInputs, AnyController)> {
    let lp = LoopBuilder::new(kind, params, stage)
        .sensing(sensing)
        .build()?;
    let spec = RunSpec {
        warmup_periods: 0,
        measure_periods: periods,
        ..RunSpec::triangle(&params.reference, freq_hz)
    };
    let mut rec = RecordedInputs::default();
    let mut r = Recorder {
        inner: lp.controller.clone(),
        rec: &mut rec,
    };
    let mut plant = lp.plant.instantiate(spec.seed)?;
    sim::simulate(&mut plant, &mut r, &spec, &mut |_, _| {})?;
    Ok((rec, lp.controller))
}

/// A controller reset at the recording's operating point, ready to [`replay`].
pub fn fresh(controller: &AnyController, inputs: &RecordedInputs) -> AnyController {
    let mut c = controller.clone();
    if let Some(op) = inputs.op {
        // the recorded run reset the same controller at this point: it is accepted
        let _ = c.reset(op);
    }
    c
}

/// Step `c` through `steps` recorded inputs from position `*at` (wrapping around and resetting
/// at the end of the recording); returns the sum of the commands.
#[inline]
pub fn replay(c: &mut AnyController, inputs: &RecordedInputs, at: &mut usize, steps: usize) -> f64 {
    let n = inputs.y.len();
    let nd = inputs.order + 1;
    let mut acc = 0.0;
    for _ in 0..steps {
        let i = *at;
        let input = StepInput {
            reference: &inputs.reference[i],
            y: inputs.y[i],
            reference_ahead: Some(&inputs.ahead[i]),
            derivatives: inputs.derivatives.get(i).map(|d| &d[..nd]),
        };
        acc += c.step(black_box(&input));
        *at += 1;
        if *at == n {
            *at = 0;
            if let Some(op) = inputs.op {
                let _ = c.reset(op); // accepted by the recorded run
            }
        }
    }
    acc
}

/// Median cost of one `step` (ns) replaying `inputs` for at least `min_steps` steps, in
/// batches of 1000 (at least 10 batches).
pub fn step_cost_ns(controller: &AnyController, inputs: &RecordedInputs, min_steps: usize) -> f64 {
    let mut c = fresh(controller, inputs);
    let batch = 1000;
    let batches = min_steps.div_ceil(batch).max(10);
    let mut per_step = Vec::with_capacity(batches);
    let mut at = 0;
    for _ in 0..batches {
        let t0 = Instant::now();
        black_box(replay(&mut c, inputs, &mut at, batch));
        per_step.push(t0.elapsed().as_nanos() as f64 / batch as f64);
    }
    per_step.sort_by(f64::total_cmp);
    per_step[per_step.len() / 2]
}

/// Closed-loop samples per second of `kind` on `stage` (median of 5 runs of 100 periods of a
/// triangle at `freq_hz`).
///
/// # Errors
/// The controller cannot be built or the run diverges.
pub fn simulation_rate(
    kind: ControllerKind,
    params: &Params,
    stage: &StageConfig,
    sensing: SensingMode,
    freq_hz: f64,
) -> Result<f64> {
    let mut rates = Vec::new();
    let lp = LoopBuilder::new(kind, params, stage)
        .sensing(sensing)
        .build()?;
    let spec = RunSpec {
        warmup_periods: 0,
        measure_periods: 100,
        ..RunSpec::triangle(&params.reference, freq_hz)
    };
    for _ in 0..5 {
        let t0 = Instant::now();
        let out = lp.run(&spec)?;
        rates.push(out.samples as f64 / t0.elapsed().as_secs_f64());
    }
    rates.sort_by(f64::total_cmp);
    Ok(rates[rates.len() / 2])
}
