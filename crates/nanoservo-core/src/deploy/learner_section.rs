//! The learner section of an export image (format version 2, section tag 1): a learned
//! feedforward's [`LearnerParams`], stored as the values
//! [`LearnerParams::with_update_filter`] takes, so that loading rebuilds them exactly.
//!
//! ```text
//! learner  period_samples u32 (2..=CAP) | start_period u32 | form u8 (0 ILC, 1 RC)
//!          | iterations u32 (ILC: updates before freezing, 0 never; RC: 0)
//!          | Q-filter: taps u32 (1..=255) | first i32 | taps [f64; taps]
//!          | update filter QL: taps u32 (1..=CAP) | first i32 | taps [f64; taps]
//!          | f_max_v f64
//! ```
//!
//! `CAP` is the capacity of the build that loads it (a const generic: the host's 4096, a
//! firmware's own); a period or filter beyond it is [`LoadError::Capacity`], not a panic.

use crate::codec::{LoadError, Reader, Writer};
use crate::learn::{Fir, LearnForm, LearnerParams, MAX_Q_TAPS};

const FORM_ILC: u8 = 0;
const FORM_RC: u8 = 1;

/// Writes the section's body.
pub(crate) fn write<const CAP: usize>(w: &mut Writer<'_>, p: &LearnerParams<CAP>) {
    w.u32(p.period() as u32);
    w.u32(p.start_period());
    match p.form() {
        LearnForm::Ilc { iterations } => {
            w.u8(FORM_ILC);
            w.u32(iterations);
        }
        LearnForm::Rc => {
            w.u8(FORM_RC);
            w.u32(0);
        }
    }
    write_fir(w, p.q_filter());
    write_fir(w, p.update_filter());
    w.f64(p.f_max());
}

fn write_fir<const N: usize>(w: &mut Writer<'_>, f: &Fir<N>) {
    w.u32(f.taps().len() as u32);
    w.i32(f.first());
    w.f64s(f.taps());
}

/// Reads a section's body (all of `body`, nothing left over) through the learner's own
/// validation.
pub(crate) fn read<const CAP: usize>(body: &[u8]) -> Result<LearnerParams<CAP>, LoadError> {
    let mut r = Reader::new(body);
    let period = r.u32("learner.period_samples")?;
    if period < 2 {
        return Err(LoadError::BadValue {
            field: "learner.period_samples",
            value: period,
        });
    }
    if period as usize > CAP {
        return Err(LoadError::Capacity {
            field: "learner.period_samples",
            needed: period,
            capacity: CAP,
        });
    }
    let start_period = r.u32("learner.start_period")?;
    let form = match r.u8("learner.form")? {
        FORM_ILC => LearnForm::Ilc {
            iterations: r.u32("learner.iterations")?,
        },
        FORM_RC => match r.u32("learner.iterations")? {
            0 => LearnForm::Rc,
            other => {
                return Err(LoadError::BadValue {
                    field: "learner.iterations",
                    value: other,
                });
            }
        },
        other => {
            return Err(LoadError::BadValue {
                field: "learner.form",
                value: u32::from(other),
            });
        }
    };
    let q = read_fir::<MAX_Q_TAPS>(&mut r, "learner.q_filter", false)?;
    let h = read_fir::<CAP>(&mut r, "learner.update_filter", true)?;
    let f_max = r.f64("learner.f_max_v")?;
    if r.remaining() != 0 {
        return Err(LoadError::TrailingBytes {
            count: r.remaining(),
        });
    }
    Ok(LearnerParams::with_update_filter(
        period as usize,
        start_period,
        form,
        q,
        h,
        f_max,
    )?)
}

/// A filter of at most `N` taps; beyond it a [`LoadError::Capacity`] if `N` is the build's
/// capacity (`capacity`), else a value the format does not define.
fn read_fir<const N: usize>(
    r: &mut Reader<'_>,
    field: &'static str,
    capacity: bool,
) -> Result<Fir<N>, LoadError> {
    let len = r.u32(field)?;
    if len == 0 || (len as usize > N && !capacity) {
        return Err(LoadError::BadValue { field, value: len });
    }
    if len as usize > N {
        return Err(LoadError::Capacity {
            field,
            needed: len,
            capacity: N,
        });
    }
    let first = r.i32(field)?;
    let mut taps = [0.0; N];
    r.f64s(field, &mut taps[..len as usize])?;
    Ok(Fir::new(&taps[..len as usize], first)?)
}
