//! The periodic feedforward learner: iterative learning (trial by trial) or repetitive
//! control (an internal model of the period), one sample per call.

use super::fir::{Fir, convolve, convolve_circular, count_error};
use super::{MAX_PERIOD, MAX_Q_TAPS};
use crate::controller::Fault;
use crate::error::{ParamError, positive};

/// How the learned feedforward is updated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LearnForm {
    /// Iterative learning control: the feedforward of trial `j + 1` (one period) is
    /// `f_{j+1} = Q (f_j - L e_j)`, both filters applied circularly to trial `j`'s stored
    /// feedforward and error (so zero-phase and look-ahead taps are exact). After
    /// `iterations` updates the last feedforward is frozen and replayed (`0`: never frozen).
    Ilc {
        /// Updates before the feedforward is frozen (`0`: learn for ever).
        iterations: u32,
    },
    /// Repetitive control: the internal model of the period, sample by sample,
    /// `f_k = Q f_{k-N} - Q L e_{k-N}` with the filters' taps reaching into the stored
    /// history (a tap at offset `n` reads index `k - N + n`), for references that never stop.
    Rc,
}

/// Statistics of one completed period.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrialStats {
    /// Index of the period since the last reset (0-based).
    pub period: u32,
    /// Largest `|e|` in the period (m).
    pub max_abs_error_m: f64,
    /// RMS of `e` over the period (m).
    pub rms_error_m: f64,
    /// Largest `|f|` of the feedforward in the period (V).
    pub peak_feedforward_v: f64,
    /// Samples where the feedforward was clipped to its bound.
    pub clipped_samples: u32,
}

/// Validated learner parameters: plain fixed-size data (no references, no trait objects), so
/// that a versioned byte format can hold them: the period, the start, the form, the Q-filter
/// and the update filter `Q L` actually applied, and the feedforward bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LearnerParams<const CAP: usize = MAX_PERIOD> {
    period: usize,
    start_period: u32,
    form: LearnForm,
    q: Fir<MAX_Q_TAPS>,
    h: Fir<CAP>,
    f_max: f64,
}

impl<const CAP: usize> LearnerParams<CAP> {
    /// A learner for a reference of `period` samples: the feedforward stays 0 for the first
    /// `start_period` periods (the feedback loop settles), then trial 0 records the error and
    /// learning starts. `q`: the Q-filter (zero-phase: symmetric about offset 0, `|Q| <= 1`
    /// is the designer's duty); `l`: the learning filter (V/m, from the error `e = y - y_d` in
    /// metres to volts of command, approximately the inverse of the closed loop's process
    /// sensitivity, look-ahead taps covering its delay); `f_max`: bound on `|f|` (V).
    ///
    /// # Errors
    /// A period outside `2..=CAP`, a non-positive bound, or (repetitive control) filters that
    /// reach beyond the stored history: the update `Q L` must fit `CAP` taps, look ahead at
    /// most one period (`last <= N` for `QL`, `< N` for `Q`) and look back at most `N` more.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::ParamError;
    /// use nanoservo_core::learn::{Fir, LearnForm, LearnerParams};
    ///
    /// // ILC applies Q and L circularly over the period: the update filter is Q L (taps at
    /// // offsets -1..=1 shifted one ahead), over the period's 8 samples
    /// let (q, l) = (Fir::zero_phase(&[0.5, 0.25])?, Fir::<16>::p_type(2.0, 1)?);
    /// let p = LearnerParams::<16>::new(8, 1, LearnForm::Ilc { iterations: 3 }, q, &l, 1.0)?;
    /// let h = p.update_filter();
    /// assert_eq!((h.taps(), h.first()), (&[0.5, 1.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0][..], 0));
    /// assert_eq!((p.period(), p.start_period(), p.f_max()), (8, 1, 1.0));
    /// // a period beyond the capacity, a bound that is not positive: refused by name
    /// let form = LearnForm::Rc;
    /// assert!(matches!(
    ///     LearnerParams::<16>::new(17, 0, form, q, &l, 1.0),
    ///     Err(ParamError::OutOfRange { name: "period_samples", .. })
    /// ));
    /// assert!(matches!(
    ///     LearnerParams::<16>::new(8, 0, form, q, &l, 0.0),
    ///     Err(ParamError::NonPositive { name: "f_max", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(
        period: usize,
        start_period: u32,
        form: LearnForm,
        q: Fir<MAX_Q_TAPS>,
        l: &Fir<CAP>,
        f_max: f64,
    ) -> Result<Self, ParamError> {
        check_period::<CAP>(period)?;
        let h = match form {
            LearnForm::Ilc { .. } => convolve_circular(&q, l, period)?,
            LearnForm::Rc => convolve(&q, l)?,
        };
        Self::with_update_filter(period, start_period, form, q, h, f_max)
    }

    /// As [`LearnerParams::new`] from the update filter `h = Q L` itself (what a byte format
    /// stores; [`LearnerParams::update_filter`] gives it back).
    ///
    /// # Errors
    /// As [`LearnerParams::new`].
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::ParamError;
    /// use nanoservo_core::learn::{Fir, LearnForm, LearnerParams};
    ///
    /// // what LearnerParams::new computes, given directly: the same parameters
    /// let (q, l) = (Fir::zero_phase(&[0.5, 0.25])?, Fir::<16>::p_type(0.5, 1)?);
    /// let form = LearnForm::Ilc { iterations: 0 };
    /// let p = LearnerParams::<16>::new(8, 0, form, q, &l, 1.0)?;
    /// let same = LearnerParams::<16>::with_update_filter(8, 0, form, q, *p.update_filter(), 1.0)?;
    /// assert_eq!(same, p);
    /// // repetitive control looks ahead at most one period: QL reaching 9 samples ahead of 8 is
    /// // refused
    /// let ahead = Fir::<16>::p_type(0.5, 9)?;
    /// assert!(matches!(
    ///     LearnerParams::<16>::with_update_filter(8, 0, LearnForm::Rc, q, ahead, 1.0),
    ///     Err(ParamError::Constraint { name: "learning_filter", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn with_update_filter(
        period: usize,
        start_period: u32,
        form: LearnForm,
        q: Fir<MAX_Q_TAPS>,
        h: Fir<CAP>,
        f_max: f64,
    ) -> Result<Self, ParamError> {
        check_period::<CAP>(period)?;
        positive("f_max", f_max)?;
        if form == LearnForm::Rc {
            let n = period as i64;
            if i64::from(q.last()) >= n || i64::from(h.last()) > n {
                return Err(ParamError::Constraint {
                    name: "learning_filter",
                    requirement: "repetitive control looks ahead at most one period (Q: < N, QL: <= N)",
                });
            }
            if ring_len(period, &q, &h) > 2 * CAP {
                return Err(ParamError::Constraint {
                    name: "learning_filter",
                    requirement: "repetitive control looks back at most one period before the last",
                });
            }
        }
        Ok(Self {
            period,
            start_period,
            form,
            q,
            h,
            f_max,
        })
    }

    /// Samples per period.
    pub fn period(&self) -> usize {
        self.period
    }
    /// Periods before trial 0.
    pub fn start_period(&self) -> u32 {
        self.start_period
    }
    /// Iterative learning or repetitive control.
    pub fn form(&self) -> LearnForm {
        self.form
    }
    /// The Q-filter.
    pub fn q_filter(&self) -> &Fir<MAX_Q_TAPS> {
        &self.q
    }
    /// The update filter `Q L` (circular over the period for iterative learning).
    pub fn update_filter(&self) -> &Fir<CAP> {
        &self.h
    }
    /// Bound on `|f|` (V).
    pub fn f_max(&self) -> f64 {
        self.f_max
    }
}

fn check_period<const CAP: usize>(period: usize) -> Result<(), ParamError> {
    if (2..=CAP).contains(&period) {
        Ok(())
    } else {
        Err(count_error("period_samples", period, 2, CAP))
    }
}

/// History a repetitive controller keeps: from `k - N + min(first)` to `k`.
fn ring_len<const A: usize, const B: usize>(period: usize, q: &Fir<A>, h: &Fir<B>) -> usize {
    let back = (-i64::from(q.first().min(h.first()))).max(0) as usize;
    period + back + 1
}

/// The learner's state: the stored feedforward and error (two banks of `CAP` samples each:
/// the previous and the current trial, or one ring for repetitive control), the position in
/// the period, the fault latch and the statistics of the last period. Plain data.
#[derive(Clone, Debug)]
pub struct Learner<const CAP: usize = MAX_PERIOD> {
    p: LearnerParams<CAP>,
    f: [[f64; CAP]; 2],
    e: [[f64; CAP]; 2],
    /// Sample within the period.
    k: usize,
    /// Periods completed since reset (saturating).
    period: u32,
    /// Iterative learning: the bank being written (the other holds the previous trial).
    cur: usize,
    /// Repetitive control: ring write position and length.
    pos: usize,
    ring: usize,
    fault: Option<Fault>,
    last_f: f64,
    acc: Acc,
    last: Option<TrialStats>,
}

#[derive(Clone, Copy, Debug, Default)]
struct Acc {
    max_abs: f64,
    sum_sq: f64,
    peak_f: f64,
    clipped: u32,
}

impl<const CAP: usize> Learner<CAP> {
    /// At rest: no feedforward learned, period 0 about to start.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::learn::{Fir, LearnForm, Learner, LearnerParams};
    ///
    /// // P-type ILC, f_{j+1} = f_j - 0.5 e_j, a period of 4 samples, learning from the start
    /// let l = Fir::<8>::p_type(0.5, 0)?;
    /// let ilc = LearnForm::Ilc { iterations: 0 };
    /// let p = LearnerParams::<8>::new(4, 0, ilc, Fir::identity(), &l, 10.0)?;
    /// let mut learner = Learner::new(p);
    /// assert_eq!(learner.iteration(), Some(0));
    /// // trial 0 only records the error; trial 1 applies -0.5 of it, sample by sample
    /// let trial0: Vec<f64> = (0..4).map(|_| learner.step(1.0)).collect();
    /// let trial1: Vec<f64> = (0..4).map(|_| learner.step(1.0)).collect();
    /// assert_eq!((trial0, trial1), (vec![0.0; 4], vec![-0.5; 4]));
    /// assert_eq!((learner.iteration(), learner.fault()), (Some(2), None));
    /// # Ok::<(), nanoservo_core::ParamError>(())
    /// ```
    pub fn new(p: LearnerParams<CAP>) -> Self {
        Self {
            ring: ring_len(p.period, &p.q, &p.h),
            p,
            f: [[0.0; CAP]; 2],
            e: [[0.0; CAP]; 2],
            k: 0,
            period: 0,
            cur: 0,
            pos: 0,
            fault: None,
            last_f: 0.0,
            acc: Acc::default(),
            last: None,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &LearnerParams<CAP> {
        &self.p
    }

    /// Forget everything learned and clear the fault.
    pub fn reset(&mut self) {
        *self = Self::new(self.p);
    }

    /// Learning iteration of the current period (`None` before trial 0): for iterative
    /// learning, the number of updates behind the feedforward now applied.
    pub fn iteration(&self) -> Option<u32> {
        self.period.checked_sub(self.p.start_period)
    }

    /// Statistics of the last completed period.
    pub fn last_period(&self) -> Option<TrialStats> {
        self.last
    }

    /// The first fault since reset.
    pub fn fault(&self) -> Option<Fault> {
        self.fault
    }

    /// One sample: `e = y - y_d` (m) measured now in; the feedforward (V) to add to the
    /// command now out. On a non-finite error or update it holds the last feedforward,
    /// leaves its state untouched and latches the fault.
    pub fn step(&mut self, e: f64) -> f64 {
        match self.propose(e) {
            Ok(f) => {
                self.commit(e, f);
                f
            }
            Err(fault) => {
                self.fault.get_or_insert(fault);
                self.last_f
            }
        }
    }

    /// The feedforward for this sample given the error measured now, without changing any
    /// state (the first half of [`Learner::step`], for composition: see
    /// [`super::Learned`]).
    ///
    /// # Errors
    /// [`Fault::BadInput`] for a non-finite error, [`Fault::NonFiniteLaw`] if the update
    /// overflows.
    pub fn propose(&self, e: f64) -> Result<f64, Fault> {
        if !e.is_finite() {
            return Err(Fault::BadInput);
        }
        let Some(j) = self.iteration() else {
            return Ok(0.0);
        };
        let n = self.p.period;
        let raw = match self.p.form {
            LearnForm::Ilc { iterations } => {
                if j == 0 {
                    0.0
                } else if iterations != 0 && j > iterations {
                    // frozen: replay the last learned trial (kept in bank `cur`)
                    self.f[self.cur][self.k]
                } else {
                    let prev = 1 - self.cur;
                    let start = |first: i32| {
                        (self.k as i64 + i64::from(first)).rem_euclid(n as i64) as usize
                    };
                    let fq = self
                        .p
                        .q
                        .dot_circular(&self.f[prev][..n], start(self.p.q.first()));
                    let he = self
                        .p
                        .h
                        .dot_circular(&self.e[prev][..n], start(self.p.h.first()));
                    fq - he
                }
            }
            LearnForm::Rc => {
                let r = self.ring;
                let start = |first: i32| {
                    (self.pos as i64 - n as i64 + i64::from(first)).rem_euclid(r as i64) as usize
                };
                let f = &self.f.as_flattened()[..r];
                let eb = &self.e.as_flattened()[..r];
                let fq = self.p.q.dot_circular(f, start(self.p.q.first()));
                let mut he = self.p.h.dot_circular(eb, start(self.p.h.first()));
                if self.p.h.last() as usize == n {
                    // the tap on `e_k` reads the slot about to be written: use the new value
                    let c = self.p.h.taps()[self.p.h.taps().len() - 1];
                    he += c * (e - eb[self.pos]);
                }
                fq - he
            }
        };
        if raw.is_finite() {
            Ok(raw.clamp(-self.p.f_max, self.p.f_max))
        } else {
            Err(Fault::NonFiniteLaw)
        }
    }

    /// Store this sample's error and feedforward (as [`Learner::propose`] gave it) and
    /// advance (the second half of [`Learner::step`]).
    pub fn commit(&mut self, e: f64, f: f64) {
        let n = self.p.period;
        if let Some(j) = self.iteration() {
            match self.p.form {
                LearnForm::Ilc { iterations } => {
                    let frozen = iterations != 0 && j > iterations;
                    if !frozen {
                        self.f[self.cur][self.k] = f;
                        self.e[self.cur][self.k] = e;
                    }
                }
                LearnForm::Rc => {
                    let pos = self.pos;
                    self.f.as_flattened_mut()[pos] = f;
                    self.e.as_flattened_mut()[pos] = e;
                    self.pos = if pos + 1 == self.ring { 0 } else { pos + 1 };
                }
            }
        }
        self.last_f = f;
        let a = &mut self.acc;
        a.max_abs = a.max_abs.max(libm::fabs(e));
        a.sum_sq += e * e;
        a.peak_f = a.peak_f.max(libm::fabs(f));
        a.clipped += u32::from(libm::fabs(f) >= self.p.f_max);
        self.k += 1;
        if self.k == n {
            self.end_period();
        }
    }

    fn end_period(&mut self) {
        let a = core::mem::take(&mut self.acc);
        self.last = Some(TrialStats {
            period: self.period,
            max_abs_error_m: a.max_abs,
            rms_error_m: libm::sqrt(a.sum_sq / self.p.period as f64),
            peak_feedforward_v: a.peak_f,
            clipped_samples: a.clipped,
        });
        if let (Some(j), LearnForm::Ilc { iterations }) = (self.iteration(), self.p.form) {
            // the trial just written becomes the previous one, unless it is the last learned
            if iterations == 0 || j < iterations {
                self.cur = 1 - self.cur;
            }
        }
        self.k = 0;
        self.period = self.period.saturating_add(1);
    }
}
