//! A data recorder beside the loop, in the style of a digital servo controller's (the PI
//! E-727's "data recorder"): a fixed-capacity ring buffer of `LEN` records of `CH` chosen
//! signals, one record every `every`-th sample; when full it overwrites the oldest record and
//! counts what it dropped. Allocation-free: the storage is an array inside the value.

use crate::deploy::{Deployable, DeployedLoop, Signal};
use crate::error::ParamError;

/// `LEN` records of `CH` signals.
#[derive(Clone, Debug)]
pub struct Recorder<const CH: usize, const LEN: usize> {
    signals: [Signal; CH],
    data: [[f64; CH]; LEN],
    head: usize,
    len: usize,
    every: u32,
    phase: u32,
    overwritten: u64,
}

impl<const CH: usize, const LEN: usize> Recorder<CH, LEN> {
    /// Records `signals` every `every`-th sample (`every >= 1`).
    ///
    /// # Errors
    /// `every == 0`, or no room (`LEN == 0`).
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::ParamError;
    /// use nanoservo_core::deploy::Signal;
    /// use nanoservo_core::recorder::Recorder;
    ///
    /// let mut rec = Recorder::<2, 3>::new([Signal::ReferenceM, Signal::ErrorM], 1)?;
    /// for k in 0..4 {
    ///     rec.push([k as f64, -(k as f64)]);
    /// }
    /// // full: the oldest record went to make room
    /// assert_eq!((rec.len(), rec.overwritten()), (3, 1));
    /// assert_eq!(rec.get(0), Some(&[1.0, -1.0]));
    /// assert!(matches!(
    ///     Recorder::<2, 3>::new([Signal::ReferenceM, Signal::ErrorM], 0),
    ///     Err(ParamError::OutOfRange { name: "every", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(signals: [Signal; CH], every: u32) -> Result<Self, ParamError> {
        if every == 0 {
            return Err(ParamError::OutOfRange {
                name: "every",
                value: 0.0,
                min: 1.0,
                max: u32::MAX as f64,
            });
        }
        if LEN == 0 {
            return Err(ParamError::Constraint {
                name: "LEN",
                requirement: "a recorder needs room for one record",
            });
        }
        Ok(Self {
            signals,
            data: [[0.0; CH]; LEN],
            head: 0,
            len: 0,
            every,
            phase: 0,
            overwritten: 0,
        })
    }

    /// The signals, in channel order.
    pub fn signals(&self) -> &[Signal; CH] {
        &self.signals
    }

    /// Called once per sample after the step: records the signals of `d` on every
    /// `every`-th call (the first call records).
    #[inline]
    pub fn sample<C: Deployable>(&mut self, d: &DeployedLoop<C>) {
        if self.phase == 0 {
            let mut rec = [0.0; CH];
            for (r, s) in rec.iter_mut().zip(&self.signals) {
                *r = d.signal(*s);
            }
            self.push(rec);
        }
        self.phase += 1;
        if self.phase == self.every {
            self.phase = 0;
        }
    }

    /// Stores one record (the oldest goes when full).
    #[inline]
    pub fn push(&mut self, record: [f64; CH]) {
        self.data[self.head] = record;
        self.head = if self.head + 1 == LEN {
            0
        } else {
            self.head + 1
        };
        if self.len < LEN {
            self.len += 1;
        } else {
            self.overwritten += 1;
        }
    }

    /// Records held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// No record held.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Room (records).
    pub fn capacity(&self) -> usize {
        LEN
    }

    /// Records dropped to make room since the last [`Recorder::clear`].
    pub fn overwritten(&self) -> u64 {
        self.overwritten
    }

    /// Record `i`, oldest first.
    pub fn get(&self, i: usize) -> Option<&[f64; CH]> {
        if i >= self.len {
            return None;
        }
        let start = (self.head + LEN - self.len) % LEN;
        Some(&self.data[(start + i) % LEN])
    }

    /// The records, oldest first.
    pub fn iter(&self) -> impl Iterator<Item = &[f64; CH]> + '_ {
        (0..self.len).filter_map(move |i| self.get(i))
    }

    /// Forget every record (the decimation restarts with the next sample).
    pub fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
        self.phase = 0;
        self.overwritten = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_keeps_the_newest_records_in_order() {
        let mut r = Recorder::<2, 5>::new([Signal::SensorV, Signal::CommandV], 1).unwrap();
        assert!(r.is_empty() && r.get(0).is_none());
        assert_eq!(r.capacity(), 5);
        for k in 0..3 {
            r.push([k as f64, -(k as f64)]);
        }
        assert_eq!(r.len(), 3);
        assert!(!r.is_empty());
        assert_eq!(
            r.iter().map(|x| x[0]).collect::<std::vec::Vec<_>>(),
            [0.0, 1.0, 2.0]
        );
        for k in 3..12 {
            r.push([k as f64, -(k as f64)]);
        }
        // 12 pushed into 5 slots: 7..=11 remain, 7 overwritten
        assert_eq!(r.len(), 5);
        assert_eq!(r.overwritten(), 7);
        let kept: std::vec::Vec<_> = r.iter().map(|x| x[0]).collect();
        assert_eq!(kept, [7.0, 8.0, 9.0, 10.0, 11.0]);
        assert_eq!(r.get(4), Some(&[11.0, -11.0]));
        assert_eq!(r.get(5), None);
        r.clear();
        assert!(r.is_empty() && r.overwritten() == 0);
    }

    #[test]
    fn decimation_and_refusals() {
        assert!(Recorder::<1, 4>::new([Signal::CommandV], 0).is_err());
        assert!(Recorder::<1, 0>::new([Signal::CommandV], 1).is_err());
    }
}
