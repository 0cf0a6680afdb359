//! The export image, format versions 1 and 2: what
//! [`DeployedLoop::to_bytes`](super::DeployedLoop::to_bytes) writes and
//! [`DeployedLoop::from_bytes`](super::DeployedLoop::from_bytes) reads. Every number is
//! little-endian; `f64` is IEEE 754 binary64 (its bits, so a value round-trips exactly); counts
//! and tags are `u8`. Version 1 is a controller in its loop; version 2 appends optional
//! sections (a learned feedforward, [`super::learner_section`]). A controller without sections
//! is still written as version 1, byte for byte what earlier builds wrote and read.
//!
//! ```text
//! header    magic "NSVC" (4 bytes) | version u16 (1, 2) | reserved u16 = 0 | payload length u32
//! payload   loop | reference | controller                  (the payload length in bytes)
//!           [version 2: | sections u8 | sections x (tag u8 | length u32 | body)]
//! checksum  CRC-32/ISO-HDLC (zlib's) of every byte before it, u32
//!
//! sections  each tag at most once; tag 1 learner (body: see `learner_section`); no other tag
//!           is defined (a reader refuses one rather than run without what it says)
//!
//! loop        sample_period_s f64 | sensor_v_per_m f64 | u_min f64 | u_max f64
//!             | operating point y_m f64, u_v f64 | reference ahead (samples) u8 (0..=3)
//! reference   shape u8 (0 triangle, 1 sine, 2 rounded) | offset_m f64 | amplitude_m f64
//!             | freq_hz f64 | [rounded: rounding f64]
//! controller  kind u8 (`Kind::tag`) | body
//! ```
//!
//! This file frames the image; the controller's body is not defined here but in the
//! controller's own file, beside its parameters (`write_image` and `read_image`, e.g. on
//! [`PidParams`](crate::linear::PidParams) in `linear/pid.rs`, on
//! [`SmcCoreParams`](crate::smc::SmcCoreParams) in `smc/core.rs` for the part the sliding-mode
//! controllers share), and dispatched on the kind by `AnyController::write_body` and
//! `AnyController::read_body` in `any_controller.rs`. [`Kind`]
//! lists each kind's tag, the layout of its body and the file that defines it.
//!
//! Every controller is stored as the values its constructors take, and loading runs those
//! constructors (with the loop's sample period, sensitivity and limits), so an image passes
//! the same validation as a controller designed on the host and loads bit-identical to it.

use super::crc32::crc32;
use super::learner_section;
use super::loop_spec::LoopSpec;
use crate::any_controller::{AnyController, Kind};
use crate::codec::{EncodeError, LoadError, LoopContext, Reader, Writer};
use crate::controller::{OperatingPoint, OutputLimits};
use crate::learn::LearnerParams;
use crate::reference::{AnyReference, RoundedTriangle, Sine, Triangle};
use crate::smc::MAX_DELAY;

/// The first four bytes of an export.
pub const MAGIC: [u8; 4] = *b"NSVC";
/// The highest format version this build reads (it reads 1 and 2), and the one it writes for
/// an image with sections.
pub const FORMAT_VERSION: u16 = 2;
/// The version of an image without sections.
pub const PLAIN_FORMAT_VERSION: u16 = 1;
/// Header (magic, version, reserved, payload length) and checksum bytes around the payload.
pub const FRAME_LEN: usize = HEADER_LEN + 4;
const HEADER_LEN: usize = 12;

/// Section tag of a learned feedforward.
const SECTION_LEARNER: u8 = 1;

/// The format version of an image (its bytes 4 and 5), if it has a header.
pub fn version_of(bytes: &[u8]) -> Option<u16> {
    Some(u16::from_le_bytes([*bytes.get(4)?, *bytes.get(5)?]))
}

/// Writes `controller` in its loop `spec` (with a learner section if `learner`) into `out`;
/// the bytes written.
pub(crate) fn encode<const CAP: usize>(
    controller: &AnyController,
    spec: &LoopSpec,
    learner: Option<&LearnerParams<CAP>>,
    out: &mut [u8],
) -> Result<usize, EncodeError> {
    let needed = encoded_len(controller, spec, learner);
    if out.len() < needed {
        return Err(EncodeError::BufferTooSmall { needed });
    }
    let mut w = Writer::new(&mut out[..needed]);
    w.bytes(&MAGIC);
    w.u16(if learner.is_some() {
        FORMAT_VERSION
    } else {
        PLAIN_FORMAT_VERSION
    });
    w.u16(0);
    w.u32((needed - FRAME_LEN) as u32);
    payload(&mut w, controller, spec);
    sections(&mut w, learner);
    debug_assert!(w.fits() && w.len() == needed - 4);
    let crc = crc32(w.written());
    w.u32(crc);
    Ok(needed)
}

/// Bytes [`encode`] writes.
pub(crate) fn encoded_len<const CAP: usize>(
    controller: &AnyController,
    spec: &LoopSpec,
    learner: Option<&LearnerParams<CAP>>,
) -> usize {
    let mut w = Writer::new(&mut []);
    payload(&mut w, controller, spec);
    sections(&mut w, learner);
    w.len() + FRAME_LEN
}

/// Version 2's sections (none for version 1).
fn sections<const CAP: usize>(w: &mut Writer<'_>, learner: Option<&LearnerParams<CAP>>) {
    if let Some(p) = learner {
        w.u8(1);
        w.u8(SECTION_LEARNER);
        let mut measure = Writer::new(&mut []);
        learner_section::write(&mut measure, p);
        w.u32(measure.len() as u32);
        learner_section::write(w, p);
    }
}

/// What an image holds, the sections still as bytes (their readers depend on the build's
/// capacities).
pub(crate) struct Decoded<'a> {
    pub(crate) controller: AnyController,
    pub(crate) spec: LoopSpec,
    /// The learner section's body, if present.
    pub(crate) learner: Option<&'a [u8]>,
}

/// Reads an image: frame checks first (length, magic, version, length, checksum), then the
/// payload through the constructors, then the sections' frames.
pub(crate) fn decode(bytes: &[u8]) -> Result<Decoded<'_>, LoadError> {
    let len = bytes.len();
    if len < FRAME_LEN {
        return Err(LoadError::TooShort { len });
    }
    if bytes[..4] != MAGIC {
        return Err(LoadError::BadMagic);
    }
    let version = u16::from_le_bytes([bytes[4], bytes[5]]);
    if !(PLAIN_FORMAT_VERSION..=FORMAT_VERSION).contains(&version) {
        return Err(LoadError::UnsupportedVersion {
            found: version,
            supported: FORMAT_VERSION,
        });
    }
    let reserved = u16::from_le_bytes([bytes[6], bytes[7]]);
    if reserved != 0 {
        return Err(LoadError::BadValue {
            field: "reserved",
            value: reserved as u32,
        });
    }
    let declared =
        u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as u64 + FRAME_LEN as u64;
    if declared != len as u64 {
        return Err(LoadError::LengthMismatch {
            declared,
            actual: len,
        });
    }
    let body = &bytes[..len - 4];
    let stored = u32::from_le_bytes([
        bytes[len - 4],
        bytes[len - 3],
        bytes[len - 2],
        bytes[len - 1],
    ]);
    let computed = crc32(body);
    if stored != computed {
        return Err(LoadError::BadChecksum { stored, computed });
    }
    let mut r = Reader::new(&body[HEADER_LEN..]);
    let (controller, spec) = read_payload(&mut r)?;
    let mut learner = None;
    if version >= 2 {
        let count = r.u8("sections")?;
        for _ in 0..count {
            let tag = r.u8("section.tag")?;
            let n = r.u32("section.length")? as usize;
            let section = r.slice("section", n)?;
            match tag {
                SECTION_LEARNER if learner.is_none() => learner = Some(section),
                other => {
                    return Err(LoadError::BadValue {
                        field: "section.tag",
                        value: u32::from(other),
                    });
                }
            }
        }
    }
    match r.remaining() {
        0 => Ok(Decoded {
            controller,
            spec,
            learner,
        }),
        count => Err(LoadError::TrailingBytes { count }),
    }
}

fn payload(w: &mut Writer<'_>, controller: &AnyController, spec: &LoopSpec) {
    w.f64(spec.sample_period_s);
    w.f64(spec.sensor_v_per_m);
    w.f64(spec.limits.min());
    w.f64(spec.limits.max());
    w.f64(spec.operating_point.y);
    w.f64(spec.operating_point.u);
    w.count(spec.ahead_samples);
    write_reference(w, &spec.reference);
    w.u8(controller.kind().tag());
    controller.write_body(w);
}

fn read_payload(r: &mut Reader<'_>) -> Result<(AnyController, LoopSpec), LoadError> {
    let t = r.f64("sample_period_s")?;
    let s = r.f64("sensor_v_per_m")?;
    let limits = OutputLimits::new(r.f64("u_min")?, r.f64("u_max")?)?;
    let operating_point = OperatingPoint {
        y: r.f64("operating_point.y_m")?,
        u: r.f64("operating_point.u_v")?,
    };
    let ahead_samples = r.count("reference_ahead_samples", 0, MAX_DELAY)?;
    let reference = read_reference(r)?;
    let tag = r.u8("controller")?;
    let kind = Kind::from_tag(tag).ok_or(LoadError::BadValue {
        field: "controller",
        value: tag as u32,
    })?;
    let cx = LoopContext {
        sample_period_s: t,
        sensor_v_per_m: s,
        limits,
    };
    let controller = AnyController::read_body(kind, r, &cx)?;
    let spec = LoopSpec {
        sample_period_s: t,
        sensor_v_per_m: s,
        limits,
        operating_point,
        reference,
        ahead_samples,
    };
    Ok((controller, spec))
}

fn write_reference(w: &mut Writer<'_>, reference: &AnyReference) {
    let shape = reference.shape();
    let (tag, rounding) = match reference {
        AnyReference::Triangle(_) => (0, None),
        AnyReference::Sine(_) => (1, None),
        AnyReference::Rounded(r) => (2, Some(r.rounding())),
    };
    w.u8(tag);
    w.f64s(&[shape.offset, shape.amplitude, shape.freq_hz]);
    if let Some(x) = rounding {
        w.f64(x);
    }
}

fn read_reference(r: &mut Reader<'_>) -> Result<AnyReference, LoadError> {
    let tag = r.u8("reference.shape")?;
    let offset = r.f64("reference.offset_m")?;
    let amplitude = r.f64("reference.amplitude_m")?;
    let freq = r.f64("reference.freq_hz")?;
    Ok(match tag {
        0 => AnyReference::Triangle(Triangle::new(offset, amplitude, freq)?),
        1 => AnyReference::Sine(Sine::new(offset, amplitude, freq)?),
        2 => {
            let rounding = r.f64("reference.rounding")?;
            AnyReference::Rounded(RoundedTriangle::new(offset, amplitude, freq, rounding)?)
        }
        other => {
            return Err(LoadError::BadValue {
                field: "reference.shape",
                value: other as u32,
            });
        }
    })
}
