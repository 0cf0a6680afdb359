//! Closed-loop sampled-data simulation.
//!
//! Per sample `k` (`t = kT`): the ADC reads the sensor; the reading becomes a position through
//! the nominal sensitivity; the controller gets it with the reference and its derivatives and
//! returns a command; the command goes through the computational delay and the DAC, and the
//! plant is integrated over `[t, t+T)`. A run is a pure function of the plant, the controller,
//! the run specification and the seed: repeating it gives bit-identical results.
//!
//! - [`Plant`]: what the simulator drives ([`VirtualStage`](crate::stage::VirtualStage) is
//!   one); [`StagePlant`] builds a fresh one per run from a stage description.
//! - [`simulate`]: one run of a plant and a controller; [`RunSpec`] says what to track.
//! - [`Shape`] and [`ReferenceConfig`]: the waveforms.
//!
//! Controllers are built and paired with their plant one layer up (the controllers' module,
//! which builds closed loops).

mod plant;
pub(crate) mod reference;
mod run;

pub use plant::{Plant, StagePlant};
pub use reference::{REFERENCE_DERIVATIVES, ReferenceConfig, Shape};
pub use run::{RunOutcome, RunSpec, Trace, check_run, run_samples, simulate};
pub(crate) use run::{check_batch, operating_point, reference_clock};
