//! Little-endian primitives of the export format and its errors.
//!
//! Below the controllers in the crate's layering, so that each controller reads and writes its
//! own image body next to its parameters ([`crate::deploy::image`] frames them). The errors are
//! public at [`crate::deploy::LoadError`] and [`crate::deploy::EncodeError`].

use crate::controller::{Fault, OutputLimits};
use crate::error::ParamError;
use core::fmt;

/// Why an export image was refused. Every byte slice gives either a controller or one of
/// these; none panics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LoadError {
    /// Fewer bytes than a header and a checksum.
    TooShort {
        /// Bytes given.
        len: usize,
    },
    /// The first four bytes are not `NSVC`: not a nanoservo export.
    BadMagic,
    /// A format version this build does not read.
    UnsupportedVersion {
        /// Version in the file.
        found: u16,
        /// The version this build reads.
        supported: u16,
    },
    /// The payload length in the header does not match the bytes given (a truncated or
    /// padded file).
    LengthMismatch {
        /// Total length the header announces (bytes).
        declared: u64,
        /// Bytes given.
        actual: usize,
    },
    /// The CRC-32 does not match: the file was corrupted.
    BadChecksum {
        /// CRC-32 in the file.
        stored: u32,
        /// CRC-32 of the bytes.
        computed: u32,
    },
    /// The payload ended inside a field.
    Truncated {
        /// The field being read.
        field: &'static str,
    },
    /// A tag, count or flag has a value the format does not define.
    BadValue {
        /// The field.
        field: &'static str,
        /// Its value.
        value: u32,
    },
    /// Bytes left over after the last field.
    TrailingBytes {
        /// How many.
        count: usize,
    },
    /// A value the controller's own validation refuses (the same checks as on the host).
    Param(ParamError),
    /// The parts do not fit together (e.g. a controller discretised at another period than
    /// the loop's).
    Inconsistent {
        /// What does not match.
        what: &'static str,
    },
    /// The operating point is refused by the controller's reset.
    Reset(Fault),
    /// The image holds more than this build has room for (a learner's period or filter
    /// longer than the capacity the target was built with).
    Capacity {
        /// The field.
        field: &'static str,
        /// What the image needs.
        needed: u32,
        /// What this build holds.
        capacity: usize,
    },
    /// The image carries a learned feedforward and was loaded as a plain
    /// [`crate::deploy::Deployment`] (`image_has_learner`), or carries none and was loaded as a
    /// [`crate::deploy::LearnedDeployment`].
    LearnerMismatch {
        /// Does the image carry a learner section?
        image_has_learner: bool,
    },
}

impl From<ParamError> for LoadError {
    fn from(e: ParamError) -> Self {
        LoadError::Param(e)
    }
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            LoadError::TooShort { len } => write!(
                f,
                "{len} bytes: too short for a nanoservo export (16 bytes of header and checksum at least)"
            ),
            LoadError::BadMagic => f.write_str("not a nanoservo export (magic `NSVC` missing)"),
            LoadError::UnsupportedVersion { found, supported } => write!(
                f,
                "export format version {found}; this build reads versions 1 to {supported} (re-export with this version of nanoservo)"
            ),
            LoadError::LengthMismatch { declared, actual } => write!(
                f,
                "the header announces {declared} bytes but {actual} were given (truncated or padded file)"
            ),
            LoadError::BadChecksum { stored, computed } => write!(
                f,
                "checksum mismatch (stored CRC-32 {stored:#010x}, computed {computed:#010x}): the file is corrupted"
            ),
            LoadError::Truncated { field } => {
                write!(f, "the payload ends inside `{field}`")
            }
            LoadError::BadValue { field, value } => {
                write!(f, "`{field}` = {value} is not defined by the format")
            }
            LoadError::TrailingBytes { count } => {
                write!(f, "{count} bytes left after the last field")
            }
            LoadError::Param(e) => write!(f, "invalid controller: {e}"),
            LoadError::Inconsistent { what } => write!(f, "inconsistent export: {what}"),
            LoadError::Reset(e) => write!(f, "the operating point is refused: {e}"),
            LoadError::Capacity {
                field,
                needed,
                capacity,
            } => write!(
                f,
                "`{field}` needs {needed}; this build holds {capacity} (rebuild the target with a larger learner capacity, or export a faster reference)"
            ),
            LoadError::LearnerMismatch {
                image_has_learner: true,
            } => f.write_str(
                "the image carries a learned feedforward: load it as a LearnedDeployment",
            ),
            LoadError::LearnerMismatch {
                image_has_learner: false,
            } => f.write_str("the image carries no learned feedforward: load it as a Deployment"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for LoadError {}

/// Why a controller could not be written.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EncodeError {
    /// The buffer is too small; `needed` bytes are ([`crate::deploy::Deployment::encoded_len`]).
    BufferTooSmall {
        /// Bytes needed.
        needed: usize,
    },
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            EncodeError::BufferTooSmall { needed } => {
                write!(f, "the export needs a buffer of {needed} bytes")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for EncodeError {}

/// The loop's values a controller's image body is read against: stored once, in the image's
/// loop section, not in each body, and handed to the controller's constructors on loading.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LoopContext {
    /// Sample period (s).
    pub(crate) sample_period_s: f64,
    /// Sensor sensitivity (V/m).
    pub(crate) sensor_v_per_m: f64,
    /// Command limits (V).
    pub(crate) limits: OutputLimits,
}

/// Writes little-endian values into a buffer, counting past its end (so an empty buffer
/// measures the length).
pub(crate) struct Writer<'a> {
    buf: &'a mut [u8],
    pos: usize,
}

impl<'a> Writer<'a> {
    pub(crate) fn new(buf: &'a mut [u8]) -> Self {
        Self { buf, pos: 0 }
    }
    pub(crate) fn bytes(&mut self, b: &[u8]) {
        if let Some(dst) = self.buf.get_mut(self.pos..self.pos + b.len()) {
            dst.copy_from_slice(b);
        }
        self.pos += b.len();
    }
    pub(crate) fn u8(&mut self, v: u8) {
        self.bytes(&[v]);
    }
    pub(crate) fn u16(&mut self, v: u16) {
        self.bytes(&v.to_le_bytes());
    }
    pub(crate) fn u32(&mut self, v: u32) {
        self.bytes(&v.to_le_bytes());
    }
    pub(crate) fn i32(&mut self, v: i32) {
        self.bytes(&v.to_le_bytes());
    }
    pub(crate) fn f64(&mut self, v: f64) {
        self.bytes(&v.to_le_bytes());
    }
    pub(crate) fn f64s(&mut self, v: &[f64]) {
        for &x in v {
            self.f64(x);
        }
    }
    /// A count that the caller knows fits a byte (array capacities are at most 196).
    pub(crate) fn count(&mut self, n: usize) {
        self.u8(n as u8);
    }
    /// Bytes written (or that would have been).
    pub(crate) fn len(&self) -> usize {
        self.pos
    }
    /// Did everything fit?
    pub(crate) fn fits(&self) -> bool {
        self.pos <= self.buf.len()
    }
    /// The bytes written so far (all of them if everything fits).
    pub(crate) fn written(&self) -> &[u8] {
        &self.buf[..self.pos.min(self.buf.len())]
    }
}

/// Reads little-endian values, naming the field when the bytes run out.
pub(crate) struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    pub(crate) fn new(buf: &'a [u8]) -> Self {
        Self { buf, pos: 0 }
    }
    fn take<const N: usize>(&mut self, field: &'static str) -> Result<[u8; N], LoadError> {
        let b = self.slice(field, N)?;
        let mut out = [0u8; N];
        out.copy_from_slice(b);
        Ok(out)
    }
    pub(crate) fn u8(&mut self, field: &'static str) -> Result<u8, LoadError> {
        Ok(self.take::<1>(field)?[0])
    }
    pub(crate) fn u32(&mut self, field: &'static str) -> Result<u32, LoadError> {
        Ok(u32::from_le_bytes(self.take(field)?))
    }
    pub(crate) fn i32(&mut self, field: &'static str) -> Result<i32, LoadError> {
        Ok(i32::from_le_bytes(self.take(field)?))
    }
    /// The next `len` bytes as a slice.
    pub(crate) fn slice(&mut self, field: &'static str, len: usize) -> Result<&'a [u8], LoadError> {
        let end = self
            .pos
            .checked_add(len)
            .ok_or(LoadError::Truncated { field })?;
        let b = self
            .buf
            .get(self.pos..end)
            .ok_or(LoadError::Truncated { field })?;
        self.pos = end;
        Ok(b)
    }
    pub(crate) fn f64(&mut self, field: &'static str) -> Result<f64, LoadError> {
        Ok(f64::from_le_bytes(self.take(field)?))
    }
    pub(crate) fn f64s(&mut self, field: &'static str, out: &mut [f64]) -> Result<(), LoadError> {
        for o in out {
            *o = self.f64(field)?;
        }
        Ok(())
    }
    /// A count in `lo..=hi`.
    pub(crate) fn count(
        &mut self,
        field: &'static str,
        lo: usize,
        hi: usize,
    ) -> Result<usize, LoadError> {
        let v = self.u8(field)? as usize;
        if (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            Err(LoadError::BadValue {
                field,
                value: v as u32,
            })
        }
    }
    /// Bytes not read yet.
    pub(crate) fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }
}
