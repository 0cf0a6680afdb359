//! [`Deployable`]: what a [`super::DeployedLoop`] steps and an export image holds: a feedback
//! controller alone, or with a learned feedforward on top of it.

use super::image;
use super::learner_section;
use super::loop_spec::LoopSpec;
use crate::any_controller::AnyController;
use crate::codec::{EncodeError, LoadError};
use crate::controller::{Controller, OutputLimits};
use crate::learn::{Learned, LearnerParams};

mod sealed {
    pub trait Sealed {}
    impl Sealed for crate::AnyController {}
    impl<const CAP: usize> Sealed for crate::learn::Learned<crate::AnyController, CAP> {}
}

/// A controller an export image can hold: [`AnyController`] (format version 1) or
/// [`Learned<AnyController, CAP>`] (version 2, with a learner section; `CAP` the build's
/// learner capacity). Sealed: the image format defines what it holds.
pub trait Deployable: Controller + Clone + sealed::Sealed {
    /// The feedback controller.
    fn feedback(&self) -> &AnyController;

    /// The limits of the command the whole returns (V).
    fn command_limits(&self) -> OutputLimits;

    /// Writes the image of `self` in `spec` into `out`; the bytes written.
    ///
    /// # Errors
    /// [`EncodeError::BufferTooSmall`] with the length needed.
    fn write_image(&self, spec: &LoopSpec, out: &mut [u8]) -> Result<usize, EncodeError>;

    /// Length of the image (bytes).
    fn image_len(&self, spec: &LoopSpec) -> usize;

    /// Reads an image into a controller at rest and its loop.
    ///
    /// # Errors
    /// Any [`LoadError`]; [`LoadError::LearnerMismatch`] for an image with a learner read as
    /// a plain controller or the other way round.
    fn read_image(bytes: &[u8]) -> Result<(Self, LoopSpec), LoadError>;
}

impl Deployable for AnyController {
    fn feedback(&self) -> &AnyController {
        self
    }
    fn command_limits(&self) -> OutputLimits {
        self.limits()
    }
    fn write_image(&self, spec: &LoopSpec, out: &mut [u8]) -> Result<usize, EncodeError> {
        image::encode::<1>(self, spec, None, out)
    }
    fn image_len(&self, spec: &LoopSpec) -> usize {
        image::encoded_len::<1>(self, spec, None)
    }
    fn read_image(bytes: &[u8]) -> Result<(Self, LoopSpec), LoadError> {
        let d = image::decode(bytes)?;
        if d.learner.is_some() {
            return Err(LoadError::LearnerMismatch {
                image_has_learner: true,
            });
        }
        Ok((d.controller, d.spec))
    }
}

impl<const CAP: usize> Deployable for Learned<AnyController, CAP> {
    fn feedback(&self) -> &AnyController {
        self.controller()
    }
    fn command_limits(&self) -> OutputLimits {
        self.limits()
    }
    fn write_image(&self, spec: &LoopSpec, out: &mut [u8]) -> Result<usize, EncodeError> {
        image::encode(self.controller(), spec, Some(self.learner().params()), out)
    }
    fn image_len(&self, spec: &LoopSpec) -> usize {
        image::encoded_len(self.controller(), spec, Some(self.learner().params()))
    }
    fn read_image(bytes: &[u8]) -> Result<(Self, LoopSpec), LoadError> {
        let d = image::decode(bytes)?;
        let Some(section) = d.learner else {
            return Err(LoadError::LearnerMismatch {
                image_has_learner: false,
            });
        };
        let p: LearnerParams<CAP> = learner_section::read(section)?;
        // the sum is clamped to the loop's limits, as on the host
        let limits = d.spec.limits;
        Ok((Learned::new(d.controller, p, limits), d.spec))
    }
}
