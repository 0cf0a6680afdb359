//! # nanoservo-core
//!
//! The real-time part of nanoservo: everything that runs inside the 20 kHz control loop.
//! `#![no_std]`, no `alloc`; every `step` is allocation-free and never panics on finite input.
//!
//! Each element is split into immutable, validated *parameters* (constructors return
//! [`ParamError`] naming the offending field) and small mutable *state*, in the style of
//! QUARTIQ's `idsp`.
//!
//! Units are SI unless a name says otherwise: positions in metres, time in seconds, the
//! controller output in volts at the amplifier input.
//!
//! | module | paper |
//! |---|---|
//! | [`controller`] | the loop's interface: [`Controller`], faults, limits |
//! | [`bouc_wen`] | eq. (2), Fig. 3 (inverse compensation) |
//! | [`reference`](mod@reference) | section 5.3 (triangle), plus sine and rounded triangle |
//! | [`filter`] | biquads; Oustaloup / Grünwald-Letnikov `D^-μ` (eq. 23-25) |
//! | [`linear`] | section 5.3 benchmarks (PID, PPF+I); beyond it, the notch-PID and IRC (integral resonant control) |
//! | [`smc`] | eq. (12), (19)-(33), (49)-(56): the proposed controller and the LSMC |
//! | [`metrics`] | eq. (57), (58) |
//! | [`any_controller`], [`deploy`] | any controller by value; the export image and the loop around a deployed controller |
//! | [`recorder`], [`chirp`] | on-target tools: a ring-buffer data recorder, a swept-sine generator |
//! | [`learn`] | beyond the paper: learned feedforward (ILC, repetitive control) on any controller |
//! | [`limits`] | every capacity (`MAX_ORDER`, ...): what it bounds, why, its memory |
//!
//! Modules depend one way: `error`, `limits` → `controller`, `filter`, `bouc_wen`, `reference`,
//! `chirp` → `codec` (the export image's byte reader and writer, private) → `linear`, `smc`,
//! `learn` → `any_controller` → `deploy` → `recorder`.
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]
// Index loops read like the equations in the numerical kernels; iterator rewrites would not.
#![allow(clippy::needless_range_loop)]

#[cfg(any(feature = "std", test))]
extern crate std;

pub mod any_controller;
pub mod bouc_wen;
pub mod chirp;
mod codec;
pub mod controller;
pub mod deploy;
pub mod error;
pub mod filter;
pub mod learn;
pub mod limits;
pub mod linear;
pub mod metrics;
pub mod recorder;
pub mod reference;
pub mod smc;

pub use any_controller::AnyController;
pub use controller::{Controller, Fault, OperatingPoint, OutputLimits, StepInput};
pub use error::ParamError;
