//! Learner tests against exact recurrences of simple plants.

use super::*;
use crate::controller::{Controller, Fault, OperatingPoint, OutputLimits, StepInput};

const CAP: usize = 64;

fn params(
    n: usize,
    start: u32,
    form: LearnForm,
    q: Fir<MAX_Q_TAPS>,
    l: Fir<CAP>,
) -> LearnerParams<CAP> {
    LearnerParams::new(n, start, form, q, &l, 100.0).unwrap()
}

fn reference(k: usize, n: usize) -> f64 {
    let x = (k % n) as f64 / n as f64;
    // libm, as on the target, so that the bit-exact digest below means the same there
    libm::sin(2.0 * core::f64::consts::PI * x) + 0.3 * libm::cos(6.0 * core::f64::consts::PI * x)
}

/// Runs a learner on `y_k = b u_{k-d}` tracking `reference` for `periods`; the errors.
fn run_delay_plant(l: &mut Learner<CAP>, b: f64, d: usize, periods: usize) -> std::vec::Vec<f64> {
    let n = l.params().period();
    let mut u_hist = std::vec![0.0; d];
    let mut errors = std::vec::Vec::new();
    for k in 0..periods * n {
        let y = b * u_hist[0];
        let e = y - reference(k, n);
        errors.push(e);
        let f = l.step(e);
        u_hist.rotate_left(1);
        u_hist[d - 1] = f;
    }
    errors
}

/// ILC, P-type with the lead equal to the delay, on `y_k = b u_{k-1}`: every sample but the
/// first of a trial contracts by exactly `1 - b γ` per trial; the first one, whose command
/// sits at the end of the previous trial, follows `x_{j+1} = x_j - b γ x_{j-1}`.
#[test]
fn ilc_contracts_at_the_analytic_rate() {
    let (n, b, gamma) = (16, 2.0, 0.3);
    let g = b * gamma;
    let p = params(
        n,
        1,
        LearnForm::Ilc { iterations: 0 },
        Fir::identity(),
        Fir::p_type(gamma, 1).unwrap(),
    );
    let mut l = Learner::new(p);
    let e = run_delay_plant(&mut l, b, 1, 12);
    let trial = |j: usize| &e[(1 + j) * n..(2 + j) * n];
    for j in 1..10 {
        for k in 1..n {
            let want = (1.0 - g) * trial(j - 1)[k];
            assert!(
                (trial(j)[k] - want).abs() <= 1e-12 * want.abs().max(1e-9),
                "j {j} k {k}"
            );
        }
        if j >= 2 {
            let want = trial(j - 1)[0] - g * trial(j - 2)[0];
            assert!((trial(j)[0] - want).abs() < 1e-12, "first sample, j {j}");
        }
    }
    assert!(trial(10).iter().all(|v| v.abs() < 1e-2 * 1.3));
}

/// Repetitive control with the lead equal to the delay: `e_k = (1 - b γ) e_{k-N}` exactly,
/// once the internal model has a full period of history.
#[test]
fn rc_contracts_at_the_analytic_rate() {
    let (n, b, gamma, d) = (20, 0.5, 1.2, 3);
    let g = b * gamma;
    let p = params(
        n,
        0,
        LearnForm::Rc,
        Fir::identity(),
        Fir::p_type(gamma, d as i32).unwrap(),
    );
    let mut l = Learner::new(p);
    let e = run_delay_plant(&mut l, b, d, 8);
    for k in 2 * n..8 * n {
        let want = (1.0 - g) * e[k - n];
        assert!(
            (e[k] - want).abs() <= 1e-12 * want.abs().max(1e-12),
            "k {k}"
        );
    }
}

/// A zero-phase Q-filter and a look-ahead that does not match the delay: at each bin `m` of
/// the period the repetitive loop's error settles to the ratio
/// `(1 - Q) / (1 - Q + Q L P)` of the error without learning, `P = b e^{-jωd}`.
#[test]
fn rc_fixed_point_is_the_analytic_one() {
    let (n, b, d) = (32, 1.0, 2usize);
    let q = Fir::zero_phase(&[0.5, 0.25]).unwrap();
    let lf = Fir::p_type(0.6, 3).unwrap();
    let p = params(n, 0, LearnForm::Rc, q, lf);
    let mut l = Learner::new(p);
    let e = run_delay_plant(&mut l, b, d, 200);
    let last = &e[199 * n..];
    for m in [1usize, 3] {
        let w = 2.0 * core::f64::consts::PI * m as f64 / n as f64;
        let dft = |x: &[f64]| {
            x.iter().enumerate().fold((0.0, 0.0), |(re, im), (k, v)| {
                (
                    re + v * libm::cos(w * k as f64),
                    im - v * libm::sin(w * k as f64),
                )
            })
        };
        let (er, ei) = dft(last);
        let r0: std::vec::Vec<f64> = (0..n).map(|k| -reference(k, n)).collect();
        let (rr, ri) = dft(&r0);
        // ratio = (1 - Q) / (1 - Q + Q L P): Q real, L P = 0.6 b e^{jω(3 - d)}
        let qv = 0.5 + 0.5 * libm::cos(w);
        let (lr, li) = (0.6 * b * libm::cos(w), 0.6 * b * libm::sin(w));
        let (den_r, den_i) = (1.0 - qv + qv * lr, qv * li);
        let den2 = den_r * den_r + den_i * den_i;
        let (want_r, want_i) = ((1.0 - qv) * den_r / den2, -(1.0 - qv) * den_i / den2);
        let (got_r, got_i) = {
            let r2 = rr * rr + ri * ri;
            ((er * rr + ei * ri) / r2, (ei * rr - er * ri) / r2)
        };
        assert!(
            (got_r - want_r).abs() < 1e-9 && (got_i - want_i).abs() < 1e-9,
            "bin {m}: {got_r} {got_i} vs {want_r} {want_i}"
        );
    }
}

/// After `iterations` updates the feedforward is replayed unchanged.
#[test]
fn ilc_freezes_after_its_iterations() {
    let n = 10;
    let p = params(
        n,
        0,
        LearnForm::Ilc { iterations: 3 },
        Fir::identity(),
        Fir::p_type(0.4, 1).unwrap(),
    );
    let mut l = Learner::new(p);
    let e = run_delay_plant(&mut l, 1.0, 1, 8);
    // trials 0..=3 differ; trial 4 replays trial 3's feedforward (its first sample still
    // carries trial 2's last command), and every later trial repeats trial 4
    for j in 1..=3 {
        for i in 0..j {
            let (now, before) = (e[j * n + 5], e[i * n + 5]);
            assert!((now - before).abs() > 1e-3, "trial {j} repeats trial {i}");
        }
    }
    for k in 1..n {
        assert_eq!(e[4 * n + k], e[3 * n + k], "k {k}");
    }
    for j in 5..8 {
        assert_eq!(e[j * n..(j + 1) * n], e[4 * n..5 * n], "j {j}");
    }
    assert_eq!(l.iteration(), Some(8));
    let s = l.last_period().unwrap();
    assert_eq!(s.period, 7);
    let want = e[7 * n..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert_eq!(s.max_abs_error_m, want);
    let ms = e[7 * n..].iter().map(|v| v * v).sum::<f64>() / n as f64;
    assert!(
        ms > 0.0 && want > ms.sqrt(),
        "a period with an error that varies"
    );
    assert!((s.rms_error_m - ms.sqrt()).abs() <= 1e-15 * ms.sqrt());
}

/// A non-finite error holds the feedforward, latches, and leaves the state exactly as it
/// was: the learner then continues as one that never saw the bad sample.
#[test]
fn bad_samples_leave_the_state_untouched() {
    for form in [LearnForm::Ilc { iterations: 0 }, LearnForm::Rc] {
        let p = params(
            8,
            0,
            form,
            Fir::zero_phase(&[0.5, 0.25]).unwrap(),
            Fir::p_type(0.5, 1).unwrap(),
        );
        let (mut a, mut b) = (Learner::new(p), Learner::new(p));
        let seq: std::vec::Vec<f64> = (0..60).map(|k| reference(k, 8) * 0.1).collect();
        let mut out_a = std::vec::Vec::new();
        let mut out_b = std::vec::Vec::new();
        for (k, &e) in seq.iter().enumerate() {
            if k == 30 {
                let held = b.step(f64::NAN);
                assert_eq!(held, *out_b.last().unwrap());
                assert_eq!(b.fault(), Some(Fault::BadInput));
            }
            out_a.push(a.step(e));
            out_b.push(b.step(e));
        }
        assert_eq!(out_a, out_b, "{form:?}");
        assert_eq!(a.fault(), None);
    }
}

#[test]
fn overflow_is_a_fault_and_the_bound_holds() {
    // f_k = f_{k-4} - 1e300 e_k: the tap at offset N reads the error measured now
    let l = Fir::p_type(1e300, 4).unwrap();
    let p = LearnerParams::<CAP>::new(4, 0, LearnForm::Rc, Fir::identity(), &l, 2.0).unwrap();
    let mut l = Learner::new(p);
    assert_eq!(l.step(3e-300), -2.0, "-3 V clipped to the 2 V bound");
    assert_eq!(l.step(1e10), -2.0, "overflow: the last feedforward held");
    assert_eq!(l.fault(), Some(Fault::NonFiniteLaw));
    assert_eq!(l.step(0.0), 0.0, "the bad step left the state as it was");
}

#[test]
fn parameters_are_checked() {
    let q = Fir::identity();
    let l = Fir::<CAP>::p_type(1.0, 1).unwrap();
    let ilc = LearnForm::Ilc { iterations: 0 };
    assert!(
        LearnerParams::<CAP>::new(1, 0, ilc, q, &l, 1.0).is_err(),
        "period 1"
    );
    assert!(
        LearnerParams::<CAP>::new(CAP + 1, 0, ilc, q, &l, 1.0).is_err(),
        "beyond capacity"
    );
    assert!(
        LearnerParams::<CAP>::new(8, 0, ilc, q, &l, 0.0).is_err(),
        "bound"
    );
    let far = Fir::<CAP>::p_type(1.0, 9).unwrap();
    assert!(
        LearnerParams::<CAP>::new(8, 0, LearnForm::Rc, q, &far, 1.0).is_err(),
        "RC lead > N"
    );
    assert!(
        LearnerParams::<CAP>::new(8, 0, ilc, q, &far, 1.0).is_ok(),
        "ILC wraps"
    );
    let back = Fir::<CAP>::p_type(1.0, -(CAP as i32)).unwrap();
    assert!(
        LearnerParams::<CAP>::new(CAP, 0, LearnForm::Rc, q, &back, 1.0).is_err(),
        "RC history"
    );
}

/// A controller that adds nothing: `u = u_op`, faulting on a non-finite measurement.
#[derive(Clone, Debug)]
struct Hold(f64, Option<Fault>, u32, Option<Fault>);

impl Controller for Hold {
    fn step(&mut self, input: &StepInput<'_>) -> f64 {
        if !input.y.is_finite() {
            self.1.get_or_insert(Fault::BadInput);
            self.3 = Some(Fault::BadInput);
        } else {
            self.2 += 1;
            self.3 = None;
        }
        self.0
    }
    fn reset(&mut self, op: OperatingPoint) -> Result<(), Fault> {
        *self = Hold(op.u, None, 0, None);
        Ok(())
    }
    fn fault(&self) -> Option<Fault> {
        self.1
    }
    fn last_step_fault(&self) -> Option<Fault> {
        self.3
    }
}

#[test]
fn composition_adds_clamps_and_latches() {
    let limits = OutputLimits::new(0.0, 10.0).unwrap();
    let p = params(
        4,
        0,
        LearnForm::Rc,
        Fir::identity(),
        Fir::p_type(-100.0, 4).unwrap(),
    );
    let mut c = Learned::new(Hold(0.0, None, 0, None), p, limits);
    c.reset(OperatingPoint { y: 0.0, u: 5.0 }).unwrap();
    let step = |c: &mut Learned<Hold, CAP>, r: f64, y: f64| c.step(&StepInput::new(&[r], y));
    for _ in 0..4 {
        assert_eq!(step(&mut c, 0.0, 0.0), 5.0);
    }
    // f = +100 e (L = -100 with e = y - r = 0.01): 5 + 1 = 6
    assert_eq!(step(&mut c, 0.0, 0.01), 6.0);
    // the error is y - r, eq. (16): a reference of 0.02 with y = 0.03 gives the same e
    let mut twin = Learned::new(Hold(0.0, None, 0, None), p, limits);
    twin.reset(OperatingPoint { y: 0.0, u: 5.0 }).unwrap();
    for _ in 0..4 {
        assert_eq!(step(&mut twin, 0.02, 0.02), 5.0);
    }
    assert_eq!(step(&mut twin, 0.02, 0.03), 6.0);
    assert_eq!(c.command(), 6.0, "the last command");
    assert_eq!(step(&mut c, 0.0, 1.0), 10.0, "clamped to the limits");
    let before = c.learner().clone();
    assert_eq!(c.last_step_fault(), None);
    assert_eq!(step(&mut c, 0.0, f64::NAN), 10.0, "held");
    assert_eq!(c.fault(), Some(Fault::BadInput));
    assert_eq!(
        c.last_step_fault(),
        Some(Fault::BadInput),
        "this step's fault"
    );
    assert_eq!(c.learner().iteration(), before.iteration());
    assert_eq!(step(&mut c, 0.0, 0.0), 10.0, "latched until reset");
    assert_eq!(
        c.last_step_fault(),
        Some(Fault::BadInput),
        "a latched step is held, with the fault"
    );
    assert_eq!(
        c.controller().2,
        6,
        "the controller is not stepped while latched"
    );
    assert!(
        c.learner().last_period().is_some(),
        "a period was completed"
    );
    c.reset(OperatingPoint { y: 0.0, u: 5.0 }).unwrap();
    // everything learned is forgotten: the learner is a fresh one
    let fresh = Learner::new(p);
    assert_eq!(c.learner().last_period(), None);
    assert_eq!(c.learner().iteration(), fresh.iteration());
    assert_eq!((c.fault(), step(&mut c, 0.0, 0.0)), (None, 5.0));
    assert_eq!(c.last_step_fault(), None);
}

/// What a byte format stores (period, start, form, the Q-filter's and the update filter's
/// taps and offsets, the bound) rebuilds the parameters exactly.
#[test]
fn parameters_rebuild_from_their_plain_fields() {
    let q = Fir::zero_phase(&[0.5, 0.2, 0.05]).unwrap();
    let l = Fir::<CAP>::new(&[0.1, -0.7, 1.3, 0.2], -1).unwrap();
    for form in [LearnForm::Ilc { iterations: 7 }, LearnForm::Rc] {
        let p = LearnerParams::<CAP>::new(24, 3, form, q, &l, 4.5).unwrap();
        let (qf, hf) = (p.q_filter(), p.update_filter());
        let back = LearnerParams::<CAP>::with_update_filter(
            p.period(),
            p.start_period(),
            p.form(),
            Fir::new(qf.taps(), qf.first()).unwrap(),
            Fir::new(hf.taps(), hf.first()).unwrap(),
            p.f_max(),
        )
        .unwrap();
        assert_eq!(back, p, "{form:?}");
    }
}

/// A fixed learner on a fixed plant gives a fixed bit pattern: the reference value a target
/// build (the QEMU Cortex-M7 replay) must reproduce bit for bit. `libm` only, no fused
/// multiply-add, sums in a fixed order.
#[test]
fn learner_output_is_bit_exact() {
    let q = Fir::zero_phase(&[0.5, 0.2, 0.05]).unwrap();
    let l = Fir::<CAP>::new(&[0.1, -0.7, 1.3, 0.2], -1).unwrap();
    let mut digest = 0u64;
    for form in [LearnForm::Ilc { iterations: 0 }, LearnForm::Rc] {
        let p = LearnerParams::<CAP>::new(24, 1, form, q, &l, 4.5).unwrap();
        let mut lr = Learner::new(p);
        for e in run_delay_plant(&mut lr, 0.8, 2, 20) {
            digest = digest.rotate_left(7) ^ e.to_bits();
        }
    }
    assert_eq!(digest, 0x55d0_4224_6b9c_91e3, "digest {digest:#x}");
}

/// A period's account of its feedforward: the peak `|f|` and the samples at the bound
/// `f_max` (counted, not only flagged), against the commands the learner returned in it.
#[test]
fn a_period_counts_its_clipped_samples_and_its_peak() {
    let (n, b, f_max) = (16, 2.0, 0.4);
    let p = LearnerParams::new(
        n,
        0,
        LearnForm::Ilc { iterations: 0 },
        Fir::identity(),
        &Fir::<CAP>::p_type(0.3, 1).unwrap(),
        f_max,
    )
    .unwrap();
    let mut l = Learner::new(p);
    let mut u_prev = 0.0;
    let mut f_period = std::vec::Vec::new();
    for k in 0..6 * n {
        let e = b * u_prev - reference(k, n);
        let f = l.step(e);
        u_prev = f;
        if k % n == 0 {
            f_period.clear();
        }
        f_period.push(f);
    }
    let s = l.last_period().unwrap();
    assert_eq!(s.period, 5);
    let clipped = f_period.iter().filter(|f| f.abs() >= f_max).count() as u32;
    assert!(
        clipped >= 2 && (clipped as usize) < n,
        "{clipped} of {n} at the bound"
    );
    assert_eq!(s.clipped_samples, clipped);
    let peak = f_period.iter().fold(0.0f64, |m, f| m.max(f.abs()));
    assert_eq!(s.peak_feedforward_v, peak);
}

/// Repetitive control looks ahead at most one period: an update filter whose last tap is at
/// `+N` is accepted, one at `N + 1` refused by name; and its ring holds what it looks back.
#[test]
fn repetitive_control_looks_ahead_one_period_at_most() {
    let n = 12;
    let with_lead = |lead: i32| {
        let l = Fir::<CAP>::p_type(0.3, lead).unwrap();
        LearnerParams::new(n, 0, LearnForm::Rc, Fir::identity(), &l, 1.0)
    };
    assert!(with_lead(n as i32).is_ok());
    // ... and back at most one period before the last: a period of the whole capacity with a
    // 5-tap zero-phase Q (two samples back) fits the ring of 2 CAP; so does a filter reaching
    // CAP - 1 samples back (a ring of exactly 2 CAP); one reaching CAP back does not
    let q = Fir::zero_phase(&[0.5, 0.2, 0.05]).unwrap();
    let l = Fir::<CAP>::p_type(0.3, 1).unwrap();
    assert!(LearnerParams::new(CAP, 0, LearnForm::Rc, q, &l, 1.0).is_ok());
    let back = |lead: i32| {
        let h = Fir::<CAP>::p_type(0.3, lead).unwrap();
        LearnerParams::new(CAP, 0, LearnForm::Rc, Fir::identity(), &h, 1.0)
    };
    assert!(back(-(CAP as i32) + 1).is_ok());
    assert!(back(-(CAP as i32)).is_err());
    assert!(matches!(
        with_lead(n as i32 + 1),
        Err(crate::ParamError::Constraint {
            name: "learning_filter",
            ..
        })
    ));
}

/// Repetitive control whose update filter reaches exactly one period ahead (a tap at `+N`
/// reads the error of this very sample): `f_k = f_{k-N} - γ e_k`, written out over four
/// periods of an arbitrary error sequence.
#[test]
fn repetitive_control_with_a_full_period_lead_uses_this_sample_s_error() {
    let (n, gamma) = (8, 0.3);
    let l = Fir::<CAP>::p_type(gamma, n as i32).unwrap();
    let p = LearnerParams::new(n, 0, LearnForm::Rc, Fir::identity(), &l, 100.0).unwrap();
    let mut learner = Learner::new(p);
    let e: std::vec::Vec<f64> = (0..4 * n)
        .map(|k| libm::sin(1.3 * k as f64) + 0.1)
        .collect();
    let mut f = std::vec::Vec::new();
    for &ek in &e {
        f.push(learner.step(ek));
    }
    for k in 0..4 * n {
        let before = if k >= n { f[k - n] } else { 0.0 };
        let want = before - gamma * e[k];
        assert!(
            (f[k] - want).abs() < 1e-15,
            "k {k}: {} against {want}",
            f[k]
        );
    }
}
