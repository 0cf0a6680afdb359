//! Export: a designed loop as the core's [`Deployment`] (written as an export image that
//! firmware and the C ABI load), and the host's closed-loop vectors for replaying it on a
//! target.
//!
//! The vectors are the first `steps` samples of the host's closed-loop run from the reset: the
//! sensor volts the controller was given and the command volts it returned (and, under ideal
//! sensing, the true derivatives it was handed). A client replaying them through the loaded
//! image from its reset state must get the same commands: the image holds the controller at
//! rest and the reference generator, so the replay needs nothing else.
//!
//! A loop with a learned feedforward ([`LearnedLoop`], designed by [`crate::learn`]) exports
//! as a [`LearnedDeployment`] (the image carries the learner's section) and its vectors are
//! the host's run with the learner, the very run `track --learn` simulates.

use crate::control::ClosedLoop;
use crate::error::{Error, Result, Setting};
use crate::learn::LearnedLoop;
use crate::sim::{self, RunSpec};
use crate::util::file_io::{io_error, read_text, write_text};
use nanoservo_core::Controller;
use nanoservo_core::deploy::{
    Deployable, DeployedLoop, Deployment, LearnedDeployment, LoadError, LoopSpec,
};
use std::fmt::Write as _;
use std::path::Path;

/// Most vector samples one export writes (a CSV of about 50 MB at ideal sensing).
pub const MAX_VECTOR_STEPS: usize = 1_000_000;

/// The loop of `lp` under `spec`: the plant's period, sensitivity and delay, its operating
/// point, and the reference of `spec` about it.
///
/// # Errors
/// The plant cannot be built or the run is refused.
fn loop_spec(lp: &ClosedLoop, spec: &RunSpec) -> Result<LoopSpec> {
    let mut plant = lp.plant.instantiate(spec.seed)?;
    sim::check_run(1.0 / plant.sample_period_s(), spec)?;
    let op = sim::operating_point(&mut plant);
    let clock = sim::reference_clock(&plant, spec, op.y)?;
    Ok(LoopSpec {
        sample_period_s: plant.sample_period_s(),
        sensor_v_per_m: plant.sensor_v_per_m(),
        limits: lp.controller.limits(),
        operating_point: op,
        reference: *clock.wave(),
        ahead_samples: plant.delay_samples(),
    })
}

fn refused(lp: &ClosedLoop) -> impl FnOnce(LoadError) -> Error + '_ {
    |source| Error::Image {
        origin: format!("{} controller", lp.kind.name()),
        source,
    }
}

/// The controller of `lp` in the loop `spec` runs: the plant's period, sensitivity and delay,
/// its operating point, and the reference of `spec` about it; at rest.
///
/// # Errors
/// The plant cannot be built, or the core refuses the loop (see [`Deployment::new`]).
pub fn deployment(lp: &ClosedLoop, spec: &RunSpec) -> Result<Deployment> {
    Deployment::new(lp.controller.clone(), loop_spec(lp, spec)?).map_err(refused(lp))
}

/// [`deployment`] with the learner of `ll` on top of the controller (boxed: the learner's
/// banks are large).
///
/// # Errors
/// As [`deployment`].
pub fn learned_deployment(ll: &LearnedLoop, spec: &RunSpec) -> Result<Box<LearnedDeployment>> {
    let loop_spec = loop_spec(&ll.lp, spec)?;
    let d = LearnedDeployment::new(*ll.controller(), loop_spec).map_err(refused(&ll.lp))?;
    Ok(Box::new(d))
}

/// The export image of `d`.
pub fn image<C: Deployable>(d: &DeployedLoop<C>) -> Vec<u8> {
    let mut buf = vec![0u8; d.encoded_len()];
    let n = d
        .to_bytes(&mut buf)
        .expect("the buffer has the encoded length");
    buf.truncate(n);
    buf
}

fn read_image<C: Deployable>(path: &Path) -> Result<DeployedLoop<C>> {
    let bytes = std::fs::read(path).map_err(io_error("read", path))?;
    DeployedLoop::<C>::from_bytes(&bytes).map_err(|source: LoadError| Error::Image {
        origin: path.display().to_string(),
        source,
    })
}

/// Loads an export image from `path`.
///
/// # Errors
/// The file cannot be read, or the image is refused (named with the file; an image with a
/// learner: [`LoadError::LearnerMismatch`], see [`load_learned`]).
pub fn load(path: &Path) -> Result<Deployment> {
    read_image(path)
}

/// Loads an export image with a learner from `path`.
///
/// # Errors
/// As [`load`]; an image without a learner is [`LoadError::LearnerMismatch`].
pub fn load_learned(path: &Path) -> Result<Box<LearnedDeployment>> {
    read_image(path).map(Box::new)
}

/// A closed-loop run's inputs and outputs at the controller, from the reset.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Vectors {
    /// Sensor readings given to the controller (V).
    pub y_v: Vec<f64>,
    /// Commands it returned (V).
    pub u_v: Vec<f64>,
    /// The true derivatives `y^(0..=n)` handed over with each reading (m/s^k; ideal sensing),
    /// empty otherwise.
    pub derivatives: Vec<Vec<f64>>,
}

impl Vectors {
    /// Samples.
    pub fn len(&self) -> usize {
        self.y_v.len()
    }
    /// No sample.
    pub fn is_empty(&self) -> bool {
        self.y_v.is_empty()
    }
}

/// The first `steps` samples of the closed-loop run of `lp` under `spec` (its warm-up and
/// window replaced by as many periods as `steps` needs); the derivatives only if the
/// controller needs them.
///
/// # Errors
/// `steps` is 0 or above [`MAX_VECTOR_STEPS`], or the run fails.
pub fn vectors(lp: &ClosedLoop, spec: &RunSpec, steps: usize) -> Result<Vectors> {
    record(lp, &mut lp.controller.clone(), spec, steps)
}

/// [`vectors`] of the loop with its learner: the first `steps` samples of the run
/// [`crate::learn::run`] simulates (the learner starting after the warm-up of `spec`).
///
/// # Errors
/// As [`vectors`].
pub fn learned_vectors(ll: &LearnedLoop, spec: &RunSpec, steps: usize) -> Result<Vectors> {
    record(&ll.lp, ll.controller().as_mut(), spec, steps)
}

/// Samples of the whole run [`crate::learn::run`] simulates: warm-up, learning, window.
pub fn learned_run_steps(ll: &LearnedLoop, spec: &RunSpec) -> usize {
    ll.run_periods(spec) as usize * ll.design.params.period()
}

fn record<C: Controller + ?Sized>(
    lp: &ClosedLoop,
    controller: &mut C,
    spec: &RunSpec,
    steps: usize,
) -> Result<Vectors> {
    if steps == 0 || steps > MAX_VECTOR_STEPS {
        return Err(Error::Argument {
            setting: Setting::VectorSteps,
            value: steps.to_string(),
            reason: format!("must be between 1 and {MAX_VECTOR_STEPS}"),
        });
    }
    let rate = 1.0 / lp.stage().sample_period_s();
    let periods = (steps as f64 * spec.freq_hz / rate).ceil().max(1.0);
    if !(periods.is_finite() && periods <= f64::from(u32::MAX)) {
        return Err(Error::Argument {
            setting: Setting::ReferenceFrequency,
            value: crate::error::show(spec.freq_hz),
            reason: "gives no whole number of periods for the vectors".into(),
        });
    }
    let run = RunSpec {
        warmup_periods: 0,
        measure_periods: periods as u32,
        record: true,
        ..spec.clone()
    };
    let mut plant = lp.plant.instantiate(run.seed)?;
    let out = sim::simulate(&mut plant, controller, &run, &mut |_, _| {})?;
    let trace = out.trace.unwrap_or_default();
    if trace.y_v.len() < steps {
        return Err(Error::Argument {
            setting: Setting::VectorSteps,
            value: steps.to_string(),
            reason: format!("the run gave only {} samples", trace.y_v.len()),
        });
    }
    // the derivatives only where the controller takes them (ideal-sensing sliding modes)
    let derivatives = match lp.controller.derivative_order() {
        Some(_) => trace.derivatives.into_iter().take(steps).collect(),
        None => Vec::new(),
    };
    Ok(Vectors {
        y_v: trace.y_v[..steps].to_vec(),
        u_v: trace.u[..steps].to_vec(),
        derivatives,
    })
}

/// The CSV of `v`: header `k,y_v,u_v` (then `d0,...,dn`, the derivatives in m/s^k, under ideal
/// sensing), one row per step from the reset, every number in the shortest form that reads
/// back to the same double.
fn vectors_csv(v: &Vectors) -> String {
    let mut s = String::with_capacity(48 * v.len());
    s.push_str("k,y_v,u_v");
    let n = v.derivatives.first().map_or(0, Vec::len);
    for j in 0..n {
        let _ = write!(s, ",d{j}");
    }
    s.push('\n');
    for k in 0..v.len() {
        let _ = write!(s, "{k},{:e},{:e}", v.y_v[k], v.u_v[k]);
        if let Some(d) = v.derivatives.get(k) {
            for x in d {
                let _ = write!(s, ",{x:e}");
            }
        }
        s.push('\n');
    }
    s
}

/// Writes the vectors CSV.
///
/// # Errors
/// The file cannot be written.
pub fn write_vectors(path: &Path, v: &Vectors) -> Result<()> {
    write_text(path, &vectors_csv(v))
}

/// Reads a vectors CSV (as [`write_vectors`] writes it).
///
/// # Errors
/// The file cannot be read, the header is not `k,y_v,u_v[,d0,...]`, or a row has the wrong
/// number of values, a `k` out of sequence or a value that is not a finite number (named with
/// its line).
pub fn read_vectors(path: &Path) -> Result<Vectors> {
    let text = read_text(path)?;
    let file = path.display().to_string();
    let bad = |line: usize, message: String| Error::Record {
        file: file.clone(),
        line: Some(line),
        message,
    };
    let mut lines = text.lines().enumerate();
    let header = lines.next().map(|(_, h)| h.trim()).unwrap_or("");
    let cols: Vec<&str> = header.split(',').collect();
    let derivs = cols.len().saturating_sub(3);
    let expected: Vec<String> = ["k", "y_v", "u_v"]
        .iter()
        .map(|s| s.to_string())
        .chain((0..derivs).map(|j| format!("d{j}")))
        .collect();
    if cols.len() < 3 || cols != expected {
        return Err(bad(
            1,
            format!(
                "header must be `k,y_v,u_v` (then d0,d1,... under ideal sensing), found `{header}`"
            ),
        ));
    }
    let mut v = Vectors::default();
    for (i, line) in lines {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != cols.len() {
            return Err(bad(
                i + 1,
                format!("{} values, the header has {}", fields.len(), cols.len()),
            ));
        }
        if fields[0].parse::<usize>().ok() != Some(v.len()) {
            return Err(bad(i + 1, format!("k = {} out of sequence", fields[0])));
        }
        let mut nums = Vec::with_capacity(fields.len() - 1);
        for (f, name) in fields[1..].iter().zip(&cols[1..]) {
            match f.parse::<f64>() {
                Ok(x) if x.is_finite() => nums.push(x),
                _ => {
                    return Err(bad(
                        i + 1,
                        format!("`{name}` = `{f}` is not a finite number"),
                    ));
                }
            }
        }
        v.y_v.push(nums[0]);
        v.u_v.push(nums[1]);
        if derivs > 0 {
            v.derivatives.push(nums[2..].to_vec());
        }
    }
    Ok(v)
}

/// How a replay of vectors through a deployment went.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Replay {
    /// Samples replayed.
    pub steps: usize,
    /// Largest `|u - u_vectors|` (V).
    pub max_abs_diff_v: f64,
    /// Steps the controller held on a fault.
    pub faulted_steps: usize,
}

/// Steps `d` (from its reset) through `v` and compares the commands.
pub fn replay<C: Deployable>(d: &mut DeployedLoop<C>, v: &Vectors) -> Replay {
    let mut worst = 0.0f64;
    let mut faulted = 0;
    let _ = d.reset();
    for k in 0..v.len() {
        let out = d.step(v.y_v[k], v.derivatives.get(k).map(Vec::as_slice));
        faulted += usize::from(out.fault.is_some());
        let diff = (out.u_v - v.u_v[k]).abs();
        worst = if diff.is_nan() {
            f64::INFINITY
        } else {
            worst.max(diff)
        };
    }
    Replay {
        steps: v.len(),
        max_abs_diff_v: worst,
        faulted_steps: faulted,
    }
}
