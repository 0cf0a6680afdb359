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
//! controller  kind u8 (`Kind::tag`: 1 pid, 2 ppfi, 3 lsmc, 4 fotsmc, 5 notch-pid, 6 irc) | body
//!   pid        kp f64 | ki f64 | kd f64 | derivative_cutoff_hz f64
//!   ppfi       ppf_num [f64; 3] | ppf_den [f64; 3] | ki f64
//!   notch-pid  pid body | count u8 (0..=2) | count x (freq_hz f64, zeta_zero f64, zeta_pole f64)
//!   irc        damping_gain f64 | feedthrough f64 | kp f64 | ki f64
//!   lsmc       smc core | beta f64 | k_linear f64 | k_switch f64
//!   fotsmc     smc core | alpha f64 | beta f64 | count u8 (n - 1) | p [u32; count]
//!              | q [u32; count] | reaching kind u8 (0 eq. 23, 1 eq. 26, 2 eq. 27, 3 eq. 28,
//!              4 as proved) | phi1 f64 | phi2 f64 | phi3 f64 | mu1 [u32; 2] | mu2 [u32; 2]
//!              | lambda [u32; 4] | 2 x (order f64 | band_lo_hz f64 | band_hi_hz f64 | N u8)
//!   smc core   n u8 (2..=10) | time_scale f64 | a_bar [f64; n] | b0_bar f64
//!              | zeros u8 (0..=8) | zeros x (re f64, im f64) | delay u8 (0..=3)
//!              | position_unit_m f64 | inverse u8 (0, 1) | [1: d f64 | alpha1 f64
//!              | alpha2 f64 | alpha3 f64 | amp_gain f64] | sensing u8 (0 ideal, 1 measured)
//!              | [measured: predict_steps u8 (0..=3) | dim u8 (1..=14) | phi [f64; dim^2]
//!              (row-major) | gamma | c | gain [f64; dim each] | deriv [f64; (n+1) dim]
//!              | rest_per_input | rest_per_disturbance | disturbance [f64; dim each]]
//!              | disturbance estimate u8 (0 TDE eq. 12, 1 observer, 2 none)
//! ```
//!
//! Every controller is stored as the values its constructors take, and loading runs those
//! constructors (with the loop's sample period, sensitivity and limits), so an image passes
//! the same validation as a controller designed on the host and loads bit-identical to it.

use crate::codec::{EncodeError, LoadError, Reader, Writer};
use super::crc32::crc32;
use super::learner_section;
use super::loop_spec::LoopSpec;
use crate::any_controller::{AnyController, Kind};
use crate::bouc_wen::BoucWenParams;
use crate::controller::{OperatingPoint, OutputLimits};
use crate::filter::fractional::{MAX_OUSTALOUP_N, OustaloupParams};
use crate::learn::LearnerParams;
use crate::linear::notch_pid::MAX_NOTCHES;
use crate::linear::{
    Irc, IrcParams, Notch, NotchPid, NotchPidParams, Pid, PidParams, PpfI, PpfIParams,
};
use crate::reference::{AnyReference, RoundedTriangle, Sine, Triangle};
use crate::smc::design_model::{DesignModel, MAX_B_ZEROS};
use crate::smc::manifold::ManifoldParams;
use crate::smc::observer::{MAX_OBSERVER_DIM, Matrix, ObserverParams};
use crate::smc::reaching::{ReachingKind, ReachingLaw, ReachingParams};
use crate::smc::{
    DisturbanceEstimate, Fotsmc, FotsmcParams, InverseHysteresis, Lsmc, LsmcParams, MAX_DELAY,
    MAX_ORDER, Sensing, SmcCoreParams,
};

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
    match controller {
        AnyController::Pid(c) => {
            write_pid(w, c.params());
        }
        AnyController::PpfI(c) => {
            let p = c.params();
            w.f64s(&p.ppf_num());
            w.f64s(&p.ppf_den());
            w.f64(p.ki());
        }
        AnyController::NotchPid(c) => {
            let p = c.params();
            write_pid(w, p.pid());
            w.count(p.notches().len());
            for n in p.notches() {
                w.f64s(&[n.freq_hz, n.zeta_zero, n.zeta_pole]);
            }
        }
        AnyController::Irc(c) => {
            let p = c.params();
            w.f64s(&[p.damping_gain(), p.feedthrough(), p.kp(), p.ki()]);
        }
        AnyController::Lsmc(c) => {
            write_core(w, c.core().params());
            let law = c.law();
            w.f64s(&[law.beta(), law.k_linear(), law.k_switch()]);
        }
        AnyController::Fotsmc(c) => {
            write_core(w, c.core().params());
            let m = c.manifold();
            w.f64(m.alpha());
            w.f64(m.beta());
            w.count(m.exponent_ratios().len());
            for pq in m.exponent_ratios() {
                w.u32(pq[0]);
            }
            for pq in m.exponent_ratios() {
                w.u32(pq[1]);
            }
            write_reaching(w, c.reaching());
        }
    }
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
    let controller = match kind {
        Kind::Pid => AnyController::Pid(Pid::new(read_pid(r, t, s, limits)?)),
        Kind::PpfI => {
            let mut num = [0.0; 3];
            let mut den = [0.0; 3];
            r.f64s("ppfi.ppf_num", &mut num)?;
            r.f64s("ppfi.ppf_den", &mut den)?;
            let ki = r.f64("ppfi.ki")?;
            AnyController::PpfI(PpfI::new(PpfIParams::new(num, den, ki, t, s, limits)?))
        }
        Kind::NotchPid => {
            let pid = read_pid(r, t, s, limits)?;
            let count = r.count("notch_pid.notches", 0, MAX_NOTCHES)?;
            let mut notches = [Notch {
                freq_hz: 0.0,
                zeta_zero: 0.0,
                zeta_pole: 0.0,
            }; MAX_NOTCHES];
            for n in notches.iter_mut().take(count) {
                n.freq_hz = r.f64("notch.freq_hz")?;
                n.zeta_zero = r.f64("notch.zeta_zero")?;
                n.zeta_pole = r.f64("notch.zeta_pole")?;
            }
            AnyController::NotchPid(NotchPid::new(NotchPidParams::new(
                pid,
                &notches[..count],
                t,
            )?))
        }
        Kind::Irc => {
            let mut v = [0.0; 4];
            r.f64s("irc", &mut v)?;
            AnyController::Irc(Irc::new(IrcParams::new(
                v[0], v[1], v[2], v[3], t, s, limits,
            )?))
        }
        Kind::Lsmc => {
            let core = read_core(r, t, limits)?;
            let beta = r.f64("lsmc.beta")?;
            let k_linear = r.f64("lsmc.k_linear")?;
            let k_switch = r.f64("lsmc.k_switch")?;
            AnyController::Lsmc(Lsmc::new(LsmcParams::new(core, beta, k_linear, k_switch)?))
        }
        Kind::Fotsmc => {
            let core = read_core(r, t, limits)?;
            let alpha = r.f64("manifold.alpha")?;
            let beta = r.f64("manifold.beta")?;
            let count = r.count("manifold.exponents", 1, MAX_ORDER - 1)?;
            let mut p = [0u32; MAX_ORDER - 1];
            let mut q = [0u32; MAX_ORDER - 1];
            for v in p.iter_mut().take(count) {
                *v = r.u32("manifold.p")?;
            }
            for v in q.iter_mut().take(count) {
                *v = r.u32("manifold.q")?;
            }
            let n = core.design().order();
            let manifold = ManifoldParams::new(n, alpha, beta, &p[..count], &q[..count])?;
            let law = read_reaching(r, t)?;
            AnyController::Fotsmc(Fotsmc::new(FotsmcParams::new(core, manifold, law)?))
        }
    };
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

fn write_pid(w: &mut Writer<'_>, p: &PidParams) {
    w.f64s(&[p.kp(), p.ki(), p.kd(), p.derivative_cutoff_hz()]);
}

fn read_pid(
    r: &mut Reader<'_>,
    t: f64,
    s: f64,
    limits: OutputLimits,
) -> Result<PidParams, LoadError> {
    let kp = r.f64("pid.kp")?;
    let ki = r.f64("pid.ki")?;
    let kd = r.f64("pid.kd")?;
    let fc = r.f64("pid.derivative_cutoff_hz")?;
    Ok(PidParams::new(kp, ki, kd, fc, t, s, limits)?)
}

fn write_core(w: &mut Writer<'_>, p: &SmcCoreParams) {
    let m = p.design();
    w.count(m.order());
    w.f64(m.time_scale());
    w.f64s(m.a_bar());
    w.f64(m.b0_bar());
    w.count(m.zeros_bar().len());
    for &(re, im) in m.zeros_bar() {
        w.f64s(&[re, im]);
    }
    w.count(p.delay());
    w.f64(p.position_unit());
    match p.inverse() {
        None => w.u8(0),
        Some(inv) => {
            w.u8(1);
            let e = &inv.element;
            w.f64s(&[e.d(), e.alpha1(), e.alpha2(), e.alpha3(), inv.amp_gain]);
        }
    }
    match p.sensing() {
        Sensing::Ideal => w.u8(0),
        Sensing::Measured {
            observer: o,
            predict_steps,
        } => {
            w.u8(1);
            w.count(*predict_steps);
            w.count(o.dim);
            for row in &o.phi[..o.dim] {
                w.f64s(&row[..o.dim]);
            }
            for v in [&o.gamma, &o.c, &o.gain] {
                w.f64s(&v[..o.dim]);
            }
            for row in &o.deriv[..=o.n] {
                w.f64s(&row[..o.dim]);
            }
            for v in [&o.rest_per_input, &o.rest_per_disturbance, &o.disturbance] {
                w.f64s(&v[..o.dim]);
            }
        }
    }
    w.u8(match p.disturbance_estimate() {
        DisturbanceEstimate::Tde => 0,
        DisturbanceEstimate::Observer => 1,
        DisturbanceEstimate::Off => 2,
    });
}

fn read_core(r: &mut Reader<'_>, t: f64, limits: OutputLimits) -> Result<SmcCoreParams, LoadError> {
    let n = r.count("design.n", 2, MAX_ORDER)?;
    let ws = r.f64("design.time_scale")?;
    let mut a = [0.0; MAX_ORDER];
    r.f64s("design.a_bar", &mut a[..n])?;
    let b0 = r.f64("design.b0_bar")?;
    let m = r.count("design.zeros", 0, MAX_B_ZEROS)?;
    let mut zeros = [(0.0, 0.0); MAX_B_ZEROS];
    for z in zeros.iter_mut().take(m) {
        *z = (r.f64("design.zeros")?, r.f64("design.zeros")?);
    }
    let design = DesignModel::new(n, ws, &a[..n], b0, &zeros[..m], t)?;
    let delay = r.count("delay", 0, MAX_DELAY)?;
    let unit = r.f64("position_unit_m")?;
    let inverse = match r.u8("inverse")? {
        0 => None,
        1 => {
            let mut v = [0.0; 5];
            r.f64s("inverse", &mut v)?;
            Some(InverseHysteresis {
                element: BoucWenParams::new(v[0], v[1], v[2], v[3])?,
                amp_gain: v[4],
            })
        }
        other => {
            return Err(LoadError::BadValue {
                field: "inverse",
                value: other as u32,
            });
        }
    };
    let sensing = match r.u8("sensing")? {
        0 => Sensing::Ideal,
        1 => {
            let predict_steps = r.count("observer.predict_steps", 0, MAX_DELAY)?;
            let dim = r.count("observer.dim", 1, MAX_OBSERVER_DIM)?;
            let mut phi = [0.0; MAX_OBSERVER_DIM * MAX_OBSERVER_DIM];
            r.f64s("observer.phi", &mut phi[..dim * dim])?;
            let mut vectors = [[0.0; MAX_OBSERVER_DIM]; 3];
            for v in &mut vectors {
                r.f64s("observer.gamma_c_gain", &mut v[..dim])?;
            }
            let mut deriv = [0.0; (MAX_ORDER + 1) * MAX_OBSERVER_DIM];
            r.f64s("observer.deriv", &mut deriv[..(n + 1) * dim])?;
            let mut rest = [[0.0; MAX_OBSERVER_DIM]; 3];
            for v in &mut rest {
                r.f64s("observer.rest", &mut v[..dim])?;
            }
            let [gamma, c, gain] = &vectors;
            let [rest_in, rest_d, disturbance] = &rest;
            let observer = ObserverParams::new(
                n,
                Matrix {
                    rows: dim,
                    cols: dim,
                    data: &phi[..dim * dim],
                },
                &gamma[..dim],
                &c[..dim],
                &gain[..dim],
                Matrix {
                    rows: n + 1,
                    cols: dim,
                    data: &deriv[..(n + 1) * dim],
                },
                &rest_in[..dim],
                &rest_d[..dim],
                &disturbance[..dim],
            )?;
            Sensing::Measured {
                observer,
                predict_steps,
            }
        }
        other => {
            return Err(LoadError::BadValue {
                field: "sensing",
                value: other as u32,
            });
        }
    };
    let disturbance = match r.u8("disturbance_estimate")? {
        0 => DisturbanceEstimate::Tde,
        1 => DisturbanceEstimate::Observer,
        2 => DisturbanceEstimate::Off,
        other => {
            return Err(LoadError::BadValue {
                field: "disturbance_estimate",
                value: other as u32,
            });
        }
    };
    Ok(SmcCoreParams::new(design, limits, sensing, delay, inverse)?
        .with_position_unit(unit)?
        .with_disturbance_estimate(disturbance)?)
}

const REACHING_KINDS: [ReachingKind; 5] = [
    ReachingKind::FractionalFastFixedTime,
    ReachingKind::FiniteTime,
    ReachingKind::FixedTime,
    ReachingKind::FastFixedTime,
    ReachingKind::FractionalAsProved,
];

fn write_reaching(w: &mut Writer<'_>, law: &ReachingLaw) {
    let tag = REACHING_KINDS
        .iter()
        .position(|k| *k == law.kind())
        .unwrap_or(0);
    w.count(tag);
    let p = law.params();
    w.f64s(&[p.phi1(), p.phi2(), p.phi3()]);
    for mu in p.mu_ratios() {
        w.u32(mu[0]);
        w.u32(mu[1]);
    }
    for l in p.lambda() {
        w.u32(l);
    }
    for op in law.operators() {
        let o = op.params();
        let [lo, hi] = o.band_hz();
        w.f64s(&[o.order(), lo, hi]);
        w.count(o.n());
    }
}

fn read_reaching(r: &mut Reader<'_>, t: f64) -> Result<ReachingLaw, LoadError> {
    let kind = REACHING_KINDS[r.count("reaching.kind", 0, REACHING_KINDS.len() - 1)?];
    let phi1 = r.f64("reaching.phi1")?;
    let phi2 = r.f64("reaching.phi2")?;
    let phi3 = r.f64("reaching.phi3")?;
    let mut ints = [0u32; 8];
    for v in &mut ints {
        *v = r.u32("reaching.mu_lambda")?;
    }
    let p = ReachingParams::new(
        phi1,
        phi2,
        phi3,
        [ints[0], ints[1]],
        [ints[2], ints[3]],
        [ints[4], ints[5], ints[6], ints[7]],
    )?;
    let d1 = read_oustaloup(r, t)?;
    let d2 = read_oustaloup(r, t)?;
    Ok(ReachingLaw::new(kind, p, d1, d2)?)
}

fn read_oustaloup(r: &mut Reader<'_>, t: f64) -> Result<OustaloupParams, LoadError> {
    let order = r.f64("oustaloup.order")?;
    let lo = r.f64("oustaloup.band_lo_hz")?;
    let hi = r.f64("oustaloup.band_hi_hz")?;
    let n = r.count("oustaloup.n", 1, MAX_OUSTALOUP_N)?;
    Ok(OustaloupParams::new(order, lo, hi, n, t)?)
}
