//! Learned images: every field round-trips, the learned loop steps the same after loading,
//! a v1 image still loads, and every corruption, truncation and undefined value of the
//! learner section is refused with a typed error, never a panic.

use super::*;
use crate::learn::{Fir, LearnForm, Learned, LearnerParams};
use crate::linear::{Pid, PidParams};
use crate::reference::{AnyReference, Triangle};
use crate::{AnyController, OperatingPoint, OutputLimits};
use std::boxed::Box;
use std::vec::Vec;

/// A capacity small enough for the tests' stacks.
const CAP: usize = 64;
/// 500 Hz at 20 kHz.
const PERIOD: usize = 40;

fn spec() -> LoopSpec {
    LoopSpec {
        sample_period_s: 5e-5,
        sensor_v_per_m: 2e5,
        limits: OutputLimits::new(0.0, 10.0).unwrap(),
        operating_point: OperatingPoint { y: 1.4e-5, u: 5.0 },
        reference: AnyReference::Triangle(Triangle::new(1.4e-5, 2e-6, 500.0).unwrap()),
        ahead_samples: 1,
    }
}

fn pid() -> AnyController {
    let p = PidParams::new(1.5, 6500.0, 5e-4, 5000.0, 5e-5, 2e5, spec().limits).unwrap();
    AnyController::Pid(Pid::new(p))
}

fn learner(form: LearnForm) -> LearnerParams<CAP> {
    let q = Fir::zero_phase(&[0.5, 0.25]).unwrap();
    let l = Fir::<CAP>::pd_type(2e5, -3e4, 2).unwrap();
    LearnerParams::new(PERIOD, 2, form, q, &l, 1.5).unwrap()
}

fn learned(form: LearnForm) -> Box<LearnedDeployment<CAP>> {
    let c = Learned::new(pid(), learner(form), spec().limits);
    Box::new(LearnedDeployment::new(c, spec()).unwrap())
}

fn bytes<C: Deployable>(d: &DeployedLoop<C>) -> Vec<u8> {
    let mut b = std::vec![0u8; d.encoded_len()];
    assert_eq!(d.to_bytes(&mut b), Ok(b.len()));
    b
}

/// Steps `d` for `steps` samples on a first-order stage (`y` follows `u` with a pole at
/// 0.9 and 1.4 µm/V); the commands.
fn run<C: Deployable>(d: &mut DeployedLoop<C>, steps: usize) -> Vec<f64> {
    d.reset().unwrap();
    let (mut y, mut out) = (1.4e-5, Vec::new());
    for _ in 0..steps {
        let u = d.step(y * 2e5, None).u_v;
        y = 0.9 * y + 0.1 * (1.4e-5 + 1.4e-6 * (u - 5.0));
        out.push(u);
    }
    out
}

/// Rewrites the length header and the checksum after an edit.
fn refit(b: &mut [u8]) {
    let n = b.len();
    b[8..12].copy_from_slice(&((n - image::FRAME_LEN) as u32).to_le_bytes());
    let crc = crc32(&b[..n - 4]);
    b[n - 4..].copy_from_slice(&crc.to_le_bytes());
}

/// Offset of the learner section's body in a learned image of [`pid`].
fn body_offset() -> usize {
    let plain = Deployment::new(pid(), spec()).unwrap();
    // the v1 payload, then sections count, tag, length
    plain.encoded_len() - 4 + 1 + 1 + 4
}

#[test]
fn a_learned_image_round_trips_every_field_and_steps_the_same() {
    for form in [LearnForm::Ilc { iterations: 5 }, LearnForm::Rc] {
        let d = learned(form);
        let b = bytes(d.as_ref());
        assert_eq!(image::version_of(&b), Some(2));
        let mut loaded = Box::new(LearnedDeployment::<CAP>::from_bytes(&b).unwrap());
        let (p, q) = (loaded.controller().learner().params(), &learner(form));
        assert_eq!(p, q, "{form:?}");
        // the filters bit for bit (== would let -0.0 pass for 0.0)
        let bits = |f: &[f64]| f.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(p.q_filter().taps()), bits(q.q_filter().taps()));
        assert_eq!(
            bits(p.update_filter().taps()),
            bits(q.update_filter().taps())
        );
        assert_eq!(
            (p.period(), p.start_period(), p.form(), p.f_max()),
            (PERIOD, 2, form, 1.5)
        );
        assert_eq!(
            (p.q_filter().first(), p.update_filter().first()),
            (q.q_filter().first(), q.update_filter().first())
        );
        assert_eq!(loaded.loop_spec(), d.loop_spec());
        assert_eq!(loaded.controller().limits(), spec().limits);
        assert_eq!(
            bytes(loaded.as_ref()),
            b,
            "re-encoding gives the same bytes"
        );
        // stepped through learning (and, for ILC, the frozen periods): the same commands
        let mut original = learned(form);
        let steps = 12 * PERIOD;
        let a = run(original.as_mut(), steps);
        assert_eq!(run(loaded.as_mut(), steps), a, "{form:?}");
        // and the learner did act: the plain controller commands otherwise
        let mut plain = Deployment::new(pid(), spec()).unwrap();
        let c = run(&mut plain, steps);
        assert_eq!(
            a[..2 * PERIOD],
            c[..2 * PERIOD],
            "no feedforward before the start"
        );
        assert_ne!(a[3 * PERIOD..], c[3 * PERIOD..]);
        assert!(loaded.controller().learner().iteration() == Some(10));
    }
}

/// The shortest period the format holds, 2 samples, and the longest the build holds, its
/// capacity, are written and read back (1 and `CAP + 1` are refused by name below).
#[test]
fn learners_of_the_shortest_and_the_longest_period_round_trip() {
    let l = Fir::<CAP>::p_type(0.3, 1).unwrap();
    for period in [2, CAP] {
        let p = LearnerParams::new(period, 0, LearnForm::Rc, Fir::identity(), &l, 1.5).unwrap();
        let d = LearnedDeployment::new(Learned::new(pid(), p, spec().limits), spec()).unwrap();
        let b = bytes(&d);
        let loaded = LearnedDeployment::<CAP>::from_bytes(&b).unwrap();
        assert_eq!(loaded.controller().learner().params(), &p);
        assert_eq!(loaded.controller().learner().params().period(), period);
    }
}

/// An update filter of exactly the build's capacity (`CAP` taps) is written and read back.
#[test]
fn an_update_filter_of_the_capacity_round_trips() {
    let l = Fir::<CAP>::new(&[0.01; CAP], 0).unwrap();
    let form = LearnForm::Ilc { iterations: 0 };
    let p = LearnerParams::new(CAP, 0, form, Fir::identity(), &l, 1.5).unwrap();
    assert_eq!(p.update_filter().taps().len(), CAP);
    let d = LearnedDeployment::new(Learned::new(pid(), p, spec().limits), spec()).unwrap();
    let loaded = LearnedDeployment::<CAP>::from_bytes(&bytes(&d)).unwrap();
    assert_eq!(loaded.controller().learner().params(), &p);
}

/// A Q-filter of the most taps the format holds (`MAX_Q_TAPS` = 255) is written and read
/// back, in a build whose capacity holds its update filter.
#[test]
fn a_q_filter_of_the_most_taps_round_trips() {
    const BIG: usize = 512;
    let q = Fir::zero_phase(&[1.0 / 255.0; 128]).unwrap();
    assert_eq!(q.taps().len(), crate::learn::MAX_Q_TAPS);
    let l = Fir::<BIG>::p_type(0.3, 1).unwrap();
    let form = LearnForm::Ilc { iterations: 0 };
    let p = LearnerParams::<BIG>::new(300, 0, form, q, &l, 1.5).unwrap();
    let c = Learned::new(pid(), p, spec().limits);
    let d = Box::new(LearnedDeployment::<BIG>::new(c, spec()).unwrap());
    let b = bytes(d.as_ref());
    let loaded = LearnedDeployment::<BIG>::from_bytes(&b).unwrap();
    assert_eq!(loaded.controller().learner().params(), &p);
}

#[test]
fn plain_images_stay_version_1_and_the_kinds_are_not_confused() {
    let plain = Deployment::new(pid(), spec()).unwrap();
    let p = bytes(&plain);
    assert_eq!(image::version_of(&p), Some(1));
    assert!(Deployment::from_bytes(&p).is_ok());
    let l = bytes(learned(LearnForm::Rc).as_ref());
    assert_eq!(
        Deployment::from_bytes(&l).unwrap_err(),
        LoadError::LearnerMismatch {
            image_has_learner: true
        }
    );
    assert_eq!(
        LearnedDeployment::<CAP>::from_bytes(&p).unwrap_err(),
        LoadError::LearnerMismatch {
            image_has_learner: false
        }
    );
    // a version 2 image without sections is a plain controller
    let mut v2 = p.clone();
    v2[4] = 2;
    v2.insert(v2.len() - 4, 0);
    refit(&mut v2);
    assert!(Deployment::from_bytes(&v2).is_ok());
    // a build of a smaller capacity refuses the period by name
    assert_eq!(
        LearnedDeployment::<32>::from_bytes(&l).unwrap_err(),
        LoadError::Capacity {
            field: "learner.period_samples",
            needed: PERIOD as u32,
            capacity: 32
        }
    );
}

#[test]
fn every_corruption_of_a_learned_image_is_refused() {
    let good = bytes(learned(LearnForm::Ilc { iterations: 5 }).as_ref());
    every_bit_flip_is_refused(&good);
    every_truncation_is_refused(&good);
    // undefined or invalid values behind a valid checksum, each named
    bad_section_frames_are_refused(&good);
    bad_learner_fields_are_refused_by_name(&good);
    bad_section_lengths_are_refused(&good);
    random_section_bytes_keep_the_contract(&good);
}

/// `good` with `v` written at `at`, re-framed: the error loading it.
fn edited(good: &[u8], at: usize, v: &[u8]) -> LoadError {
    let mut b = good.to_vec();
    b[at..at + v.len()].copy_from_slice(v);
    refit(&mut b);
    LearnedDeployment::<CAP>::from_bytes(&b).unwrap_err()
}

fn bad(field: &'static str, value: u32) -> LoadError {
    LoadError::BadValue { field, value }
}

fn every_bit_flip_is_refused(good: &[u8]) {
    for i in 0..good.len() {
        for bit in 0..8 {
            let mut b = good.to_vec();
            b[i] ^= 1 << bit;
            assert!(
                LearnedDeployment::<CAP>::from_bytes(&b).is_err(),
                "byte {i} bit {bit}"
            );
        }
    }
}

fn every_truncation_is_refused(good: &[u8]) {
    for n in 0..good.len() {
        assert!(LearnedDeployment::<CAP>::from_bytes(&good[..n]).is_err());
        // cut inside the section and re-framed: the field it ends in is named
        let mut b = good[..n].to_vec();
        if n >= body_offset() - 6 && n < good.len() - 4 {
            b.extend_from_slice(&[0; 4]);
            refit(&mut b);
            assert!(matches!(
                LearnedDeployment::<CAP>::from_bytes(&b),
                Err(LoadError::Truncated { .. })
            ));
        }
    }
}

fn bad_section_frames_are_refused(good: &[u8]) {
    let o = body_offset();
    let edit = |at: usize, v: &[u8]| edited(good, at, v);
    // two sections announced, one present; none announced, one present
    assert_eq!(
        edit(o - 6, &[2]),
        LoadError::Truncated {
            field: "section.tag"
        }
    );
    assert!(matches!(edit(o - 6, &[0]), LoadError::TrailingBytes { .. }));
    // the learner section twice, both complete: the second is refused by its tag
    let n = u32::from_le_bytes(good[o - 4..o].try_into().unwrap()) as usize;
    let section = &good[o - 5..o + n];
    let mut twice = good[..o - 6].to_vec();
    twice.push(2);
    twice.extend_from_slice(section);
    twice.extend_from_slice(section);
    twice.extend_from_slice(&[0; 4]);
    refit(&mut twice);
    assert_eq!(
        LearnedDeployment::<CAP>::from_bytes(&twice).unwrap_err(),
        bad("section.tag", 1)
    );
    assert_eq!(edit(o - 5, &[7]), bad("section.tag", 7));
}

fn bad_learner_fields_are_refused_by_name(good: &[u8]) {
    let o = body_offset();
    let edit = |at: usize, v: &[u8]| edited(good, at, v);
    assert_eq!(
        edit(o, &1u32.to_le_bytes()),
        bad("learner.period_samples", 1)
    );
    assert_eq!(
        edit(o, &65u32.to_le_bytes()),
        LoadError::Capacity {
            field: "learner.period_samples",
            needed: 65,
            capacity: CAP
        }
    );
    assert_eq!(edit(o + 8, &[9]), bad("learner.form", 9));
    // RC with iterations
    let mut rc = good.to_vec();
    rc[o + 8] = 1;
    refit(&mut rc);
    assert_eq!(
        LearnedDeployment::<CAP>::from_bytes(&rc).unwrap_err(),
        bad("learner.iterations", 5)
    );
    assert_eq!(
        edit(o + 13, &0u32.to_le_bytes()),
        bad("learner.q_filter", 0)
    );
    assert_eq!(
        edit(o + 13, &256u32.to_le_bytes()),
        bad("learner.q_filter", 256)
    );
    let h = o + 13 + 8 + 3 * 8; // the update filter's length
    assert_eq!(
        edit(h, &65u32.to_le_bytes()),
        LoadError::Capacity {
            field: "learner.update_filter",
            needed: 65,
            capacity: CAP
        }
    );
    // a NaN tap, a non-positive bound: the learner's own validation
    assert!(matches!(
        edit(o + 21, &f64::NAN.to_le_bytes()),
        LoadError::Param(_)
    ));
    let f_max = good.len() - 4 - 8;
    assert!(matches!(
        edit(f_max, &(-1.0f64).to_le_bytes()),
        LoadError::Param(_)
    ));
}

/// The section's length: longer than the payload, or shorter than its body.
fn bad_section_lengths_are_refused(good: &[u8]) {
    let o = body_offset();
    let edit = |at: usize, v: &[u8]| edited(good, at, v);
    let len_at = o - 4;
    let body = (good.len() - 4 - o) as u32;
    assert_eq!(
        edit(len_at, &(body + 1).to_le_bytes()),
        LoadError::Truncated { field: "section" }
    );
    assert_eq!(
        edit(len_at, &(body - 8).to_le_bytes()),
        LoadError::TrailingBytes { count: 8 }
    );
}

/// Random bytes in the section behind a valid checksum: an error or a learner that keeps
/// the contract, never a panic.
fn random_section_bytes_keep_the_contract(good: &[u8]) {
    let o = body_offset();
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    for _ in 0..3000 {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut b = good.to_vec();
        let i = o - 6 + (x >> 33) as usize % (good.len() - 4 - (o - 6));
        b[i] = (x >> 24) as u8;
        refit(&mut b);
        if let Ok(d) = LearnedDeployment::<CAP>::from_bytes(&b) {
            let mut d = Box::new(d);
            for u in run(d.as_mut(), 4 * PERIOD) {
                assert!(u.is_finite() && (0.0..=10.0).contains(&u));
            }
        }
    }
}
