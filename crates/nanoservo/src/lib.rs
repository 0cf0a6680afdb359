//! # nanoservo
//!
//! Standard-library side of nanoservo: the virtual piezo stage, the closed-loop simulator, the
//! controllers' designs, analysis, tuning and identification, and the paper's evaluation. The
//! real-time parts (everything inside the 20 kHz loop) live in [`nanoservo_core`].
//!
//! Layers run one way; a module uses only those on its left:
//!
//! ```text
//! lti, optimize, model ─▶ stage ─▶ sim ─▶ control ─▶ analysis, tune, ident, bench, export ─▶ learn ─▶ track, paper ─▶ json
//! ```
//!
//! (`json` builds the documents of `--json` for the CLI and the Python package; the
//! `nanoservo` binary's `cli` sits on top and is the only place that knows flag names).
//!
//! ```
//! use nanoservo::{ControllerKind, LoopBuilder, Params, RunSpec, StageConfig};
//!
//! // the paper's PID on the reference stage, tracking the paper's 50 Hz triangle
//! let params = Params::paper();
//! let stage = StageConfig::reference();
//! let lp = LoopBuilder::new(ControllerKind::Pid, &params, &stage).build()?;
//! let out = lp.run(&RunSpec::triangle(&params.reference, 50.0))?;
//! println!("MAX {:.2} %, RMS {:.2} %", out.metrics.max_pct, out.metrics.rms_pct);
//! assert!(out.metrics.rms_pct < out.metrics.max_pct);
//!
//! // and its linearised loop's margins
//! let margins = nanoservo::analysis::controller_margins(ControllerKind::Pid, &params, &stage)?;
//! assert!(margins.unwrap().iter().all(|m| m.stable()));
//! # Ok::<(), nanoservo::Error>(())
//! ```
#![warn(missing_docs)]
// Index loops read like the equations in the numerical kernels; iterator rewrites would not.
#![allow(clippy::needless_range_loop)]

pub mod analysis;
pub mod control;
pub mod error;
pub mod export;
pub mod front;
#[cfg(feature = "fuzz-checks")]
pub mod fuzz_checks;
pub mod ident;
pub mod learn;
pub mod lti;
pub mod model;
pub mod optimize;
pub mod sim;
pub mod stage;
pub mod tune;
mod util;

/// Reading, writing and parsing files with errors that name the file.
pub use util::file_io as io;

pub use control::{
    ClosedLoop, ControllerKind, ControllerSpec, DesignSource, LoopBuilder, Params, SensingMode,
};
pub use error::{Error, Result, Setting};
pub use sim::{Plant, RunOutcome, RunSpec, Shape};
pub use stage::{StageConfig, VirtualStage};
