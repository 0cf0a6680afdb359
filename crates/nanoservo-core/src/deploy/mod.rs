//! Taking a controller designed on the host to a firmware or a C host.
//!
//! A [`Deployment`] is a controller with its loop ([`LoopSpec`]: sample period, sensor
//! sensitivity, limits, operating point, reference wave generator). [`Deployment::to_bytes`]
//! writes it as an export image and [`Deployment::from_bytes`] reads one back with no
//! allocation, running the same validation as on the host ([`image`] has the byte layout:
//! versioned, little-endian, length and CRC-32 checked). Stepping it with sensor volts is the
//! same code, to the last bit, as the host's closed-loop simulation (both take their
//! references from [`crate::reference::ReferenceClock`]).

mod codec;
mod crc32;
mod deployment;
pub mod image;
mod loop_spec;

pub use codec::{EncodeError, LoadError};
pub use crc32::crc32;
pub use deployment::{Deployment, Signal, StepOutcome};
pub use loop_spec::LoopSpec;
