//! Taking a controller designed on the host to a firmware or a C host.
//!
//! A [`Deployment`] is a controller with its loop ([`LoopSpec`]: sample period, sensor
//! sensitivity, limits, operating point, reference wave generator). [`Deployment::to_bytes`]
//! writes it as an export image and [`Deployment::from_bytes`] reads one back with no
//! allocation, running the same validation as on the host ([`image`] has the byte layout:
//! versioned, little-endian, length and CRC-32 checked). Stepping it with sensor volts is the
//! same code, to the last bit, as the host's closed-loop simulation (both take their
//! references from [`crate::reference::ReferenceClock`]). A [`LearnedDeployment`] adds a
//! learned feedforward ([`crate::learn::Learned`]) on top of the controller; its image
//! (format version 2) carries the learner as a section ([`learner_section`]).

mod crc32;
mod deployable;
mod deployment;
pub mod image;
pub mod learner_section;
mod loop_spec;

pub use crate::codec::{EncodeError, LoadError};
pub use crc32::crc32;
pub use deployable::Deployable;
pub use deployment::{DeployedLoop, Deployment, LearnedDeployment, Signal, StepOutcome};
pub use loop_spec::LoopSpec;

#[cfg(test)]
mod tests;
