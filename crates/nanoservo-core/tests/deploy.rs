//! The deployment and its export image: the documented byte layout written out here, every
//! controller through bytes and back stepping bit-identically with the controller stepped by
//! hand on the triangle, corrupted images and inconsistent loops refused, the signals.

mod common;

use common::{
    OP, SENSOR_V_PER_M, T, controller, controllers, loop_spec, pid_params, triangle_at, wobble,
};
use nanoservo_core::AnyController;
use nanoservo_core::any_controller::Kind;
use nanoservo_core::controller::{Controller, Fault, OperatingPoint, StepInput};
use nanoservo_core::deploy::{Deployment, LoadError, LoopSpec, Signal, crc32};
use nanoservo_core::linear::Pid;
use nanoservo_core::recorder::Recorder;
use nanoservo_core::reference::{AnyReference, Cycles, REFERENCE_DERIVATIVES, Reference};

fn derivatives(k: usize) -> [f64; 3] {
    [wobble(k), 1e-4 * (0.2 * k as f64).cos(), 0.3]
}

/// The reference derivatives a loop hands over at sample `k` and one sample ahead: the
/// triangle at `k/400` and `(k + 1)/400` of its period exactly (50 Hz at 20 kHz: 400 samples a
/// period; the clock's exact phase, to the bit), checked against the triangle written out.
fn reference(k: usize) -> [[f64; REFERENCE_DERIVATIVES]; 2] {
    let AnyReference::Triangle(tri) = loop_spec().reference else {
        unreachable!()
    };
    assert_eq!(T * 50.0, 1.0 / 400.0);
    let mut out = [[0.0; REFERENCE_DERIVATIVES]; 2];
    for (j, o) in out.iter_mut().enumerate() {
        let num = ((k + j) % 400) as u32;
        tri.eval_cycles(Cycles::Exact { num, den: 400 }, o);
    }
    for (j, r) in out.iter().enumerate() {
        let want = triangle_at(k + j);
        assert!((r[0] - want[0]).abs() < 1e-15 * want[0] && (r[1] - want[1]).abs() < 1e-15);
        assert!(r[2..].iter().all(|&v| v == 0.0));
    }
    out
}

/// The PID image of the module docs' table, written out field by field.
#[test]
fn a_pid_image_is_the_documented_layout_byte_for_byte() {
    let spec = loop_spec();
    let d = Deployment::new(AnyController::Pid(Pid::new(pid_params())), spec).unwrap();
    let mut payload = Vec::new();
    for v in [T, SENSOR_V_PER_M, 0.0, 10.0, OP.y, OP.u] {
        payload.extend_from_slice(&v.to_le_bytes());
    }
    payload.push(1); // ahead
    payload.push(0); // triangle
    for v in [OP.y, 2e-6, 50.0] {
        payload.extend_from_slice(&f64::to_le_bytes(v));
    }
    payload.push(1); // pid
    for v in [1.5, 6500.0, 5e-4, 5000.0] {
        payload.extend_from_slice(&f64::to_le_bytes(v));
    }
    let mut want = b"NSVC".to_vec();
    want.extend_from_slice(&1u16.to_le_bytes());
    want.extend_from_slice(&0u16.to_le_bytes());
    want.extend_from_slice(&(payload.len() as u32).to_le_bytes());
    want.extend_from_slice(&payload);
    let crc = crc32(&want);
    want.extend_from_slice(&crc.to_le_bytes());

    let mut out = [0u8; 512];
    let n = d.to_bytes(&mut out).unwrap();
    assert_eq!(&out[..n], &want[..]);
    assert_eq!(d.encoded_len(), want.len());
    assert!(matches!(
        d.to_bytes(&mut out[..n - 1]),
        Err(nanoservo_core::deploy::EncodeError::BufferTooSmall { .. })
    ));
}

/// Each controller: `from_bytes(to_bytes)` re-encodes to the same bytes, has the same loop,
/// and steps bit for bit like the controller stepped by hand with the triangle written out
/// (the reference now and one sample ahead, the reading over the sensitivity).
#[test]
fn every_controller_round_trips_and_steps_as_the_controller_by_hand() {
    for (name, c) in controllers() {
        let spec = loop_spec();
        let mut by_hand = c.clone();
        by_hand.reset(OP).unwrap();
        let d = Deployment::new(c, spec).unwrap();
        let mut image = [0u8; 2048];
        let n = d.to_bytes(&mut image).unwrap();
        assert_eq!(n, d.encoded_len(), "{name}");
        let mut loaded = Deployment::from_bytes(&image[..n]).unwrap();
        let mut again = [0u8; 2048];
        assert_eq!(loaded.to_bytes(&mut again), Ok(n), "{name}");
        assert_eq!(&image[..n], &again[..n], "{name}");
        assert_eq!(loaded.loop_spec(), &spec, "{name}");
        assert_eq!(
            loaded.derivative_order(),
            by_hand.derivative_order(),
            "{name}"
        );
        let ideal = loaded.derivative_order().is_some();
        let mut moved = false;
        for k in 0..80 {
            let y_v = wobble(k) * SENSOR_V_PER_M;
            let dv = derivatives(k);
            let dv = ideal.then_some(&dv[..]);
            let got = loaded.step(y_v, dv);
            let [now, ahead] = reference(k);
            let want = by_hand.step(&StepInput {
                reference: &now,
                y: y_v / SENSOR_V_PER_M,
                reference_ahead: Some(&ahead),
                derivatives: dv,
            });
            assert_eq!(got.u_v.to_bits(), want.to_bits(), "{name} k = {k}");
            assert_eq!(got.fault, None, "{name} k = {k}");
            moved |= got.u_v != OP.u;
        }
        assert!(moved, "{name}: the command never moved");
        assert_eq!(loaded.steps(), 80, "{name}");
        assert_eq!(loaded.fault(), None, "{name}");
        // reset: time 0 again, the first step as from the image
        loaded.reset().unwrap();
        assert_eq!(loaded.steps(), 0, "{name}");
        let mut fresh = Deployment::from_bytes(&image[..n]).unwrap();
        let dv = derivatives(0);
        let dv = ideal.then_some(&dv[..]);
        assert_eq!(loaded.step(2.8, dv), fresh.step(2.8, dv), "{name}");
    }
}

#[test]
fn corrupted_and_truncated_images_are_refused() {
    let d = Deployment::new(controller("fotsmc"), loop_spec()).unwrap();
    let mut image = [0u8; 2048];
    let n = d.to_bytes(&mut image).unwrap();
    let image = &image[..n];
    for i in 0..n {
        let mut bad = image.to_vec();
        bad[i] ^= 0x10;
        assert!(Deployment::from_bytes(&bad).is_err(), "byte {i} flipped");
    }
    for len in 0..n {
        assert!(
            Deployment::from_bytes(&image[..len]).is_err(),
            "{len} bytes"
        );
    }
    assert!(matches!(
        Deployment::from_bytes(&image[..11]),
        Err(LoadError::TooShort { len: 11 })
    ));
    let mut bad = image.to_vec();
    bad[0] = b'X';
    assert!(matches!(
        Deployment::from_bytes(&bad),
        Err(LoadError::BadMagic)
    ));
    let mut bad = image.to_vec();
    bad[4] = 3;
    assert!(matches!(
        Deployment::from_bytes(&bad),
        Err(LoadError::UnsupportedVersion {
            found: 3,
            supported: 2
        })
    ));
    let mut padded = image.to_vec();
    padded.push(0);
    assert!(matches!(
        Deployment::from_bytes(&padded),
        Err(LoadError::LengthMismatch { .. })
    ));
    let mut bad = image.to_vec();
    bad[n - 10] ^= 1;
    assert!(matches!(
        Deployment::from_bytes(&bad),
        Err(LoadError::BadChecksum { .. })
    ));
}

/// A controller designed for another loop (period, limits, sensitivity) or a loop the format
/// cannot hold is refused, each with its reason.
#[test]
fn a_controller_from_another_loop_is_refused() {
    let other = |f: &dyn Fn(&mut LoopSpec)| {
        let mut s = loop_spec();
        f(&mut s);
        s
    };
    for (name, c) in controllers() {
        let smc = c.sensor_v_per_m().is_none();
        let cases: [(LoopSpec, bool); 6] = [
            (other(&|s| s.sample_period_s = 2.0 * T), true),
            (
                other(&|s| s.limits = nanoservo_core::OutputLimits::new(0.0, 9.0).unwrap()),
                true,
            ),
            // the sliding-mode controllers work in metres: any sensitivity
            (other(&|s| s.sensor_v_per_m = 1e5), !smc),
            (other(&|s| s.ahead_samples = 4), true),
            (other(&|s| s.sensor_v_per_m = 0.0), true),
            (other(&|s| s.sample_period_s = -T), true),
        ];
        for (i, (spec, refused)) in cases.into_iter().enumerate() {
            let r = Deployment::new(c.clone(), spec);
            assert_eq!(r.is_err(), refused, "{name}, case {i}");
        }
        assert!(Deployment::new(c, loop_spec()).is_ok(), "{name}");
    }
}

#[test]
fn an_operating_point_the_controller_refuses_is_a_reset_error() {
    let mut spec = loop_spec();
    spec.operating_point = OperatingPoint {
        y: f64::NAN,
        u: 5.0,
    };
    let c = controller("pid");
    assert!(matches!(
        Deployment::new(c, spec),
        Err(LoadError::Reset(Fault::BadInput))
    ));
}

/// The signals: the operating point at the reset, then the last step's reading, command,
/// reference and error.
#[test]
fn the_signals_are_those_of_the_last_step() {
    let mut d = Deployment::new(controller("pid"), loop_spec()).unwrap();
    let at_rest = [OP.y * SENSOR_V_PER_M, OP.u, OP.y, OP.y, 0.0];
    let signals = [
        Signal::SensorV,
        Signal::CommandV,
        Signal::ReferenceM,
        Signal::PositionM,
        Signal::ErrorM,
    ];
    let read = |d: &Deployment| signals.map(|s| d.signal(s));
    assert_eq!(read(&d), at_rest);
    d.step(2.0, None);
    let out = d.step(3.0, None);
    let (y, r) = (3.0 / SENSOR_V_PER_M, triangle_at(1)[0]);
    let got = read(&d);
    let want = [3.0, out.u_v, r, y, y - r];
    for i in 0..5 {
        assert!(
            (got[i] - want[i]).abs() <= 1e-15 * want[i].abs(),
            "{:?}",
            signals[i]
        );
    }
    d.reset().unwrap();
    assert_eq!(read(&d), at_rest);
    // a reading the controller refuses is held and reported
    let held = d.step(f64::NAN, None);
    assert_eq!(held.fault, Some(Fault::BadInput));
    assert_eq!(held.u_v, OP.u);
    assert_eq!(d.fault(), Some(Fault::BadInput));
}

/// Each refusal says what is wrong in words (what the firmware logs and the C ABI returns).
#[test]
fn refusals_explain_themselves() {
    let d = Deployment::new(controller("pid"), loop_spec()).unwrap();
    let mut image = [0u8; 512];
    let n = d.to_bytes(&mut image).unwrap();
    let err = |bytes: &[u8]| Deployment::from_bytes(bytes).unwrap_err().to_string();
    assert!(err(&image[..5]).starts_with("5 bytes: too short"));
    let mut bad = image[..n].to_vec();
    bad[0] = b'X';
    assert!(err(&bad).contains("magic `NSVC` missing"));
    let mut bad = image[..n].to_vec();
    bad[4] = 7;
    assert!(err(&bad).starts_with("export format version 7; this build reads versions 1 to 2"));
    assert!(err(&image[..n - 1]).starts_with(&format!(
        "the header announces {n} bytes but {} were given",
        n - 1
    )));
    let mut bad = image[..n].to_vec();
    bad[20] ^= 1;
    assert!(err(&bad).contains("the file is corrupted"));
    let mut spec = loop_spec();
    spec.sample_period_s = 1e-4;
    let e = Deployment::new(controller("pid"), spec).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("inconsistent export: the controller is discretised")
    );
    let e = d.to_bytes(&mut image[..10]).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!("the export needs a buffer of {n} bytes")
    );
}

/// A field count the format bounds is checked before the constructors see it: the FOTSMC's
/// exponent count (n - 1 = 1 here, at byte 149: header 12, loop 49, reference 25, kind 1,
/// SMC core 46, alpha and beta 16) set to 10, the checksum made good again.
#[test]
fn a_count_beyond_the_format_is_refused_by_name() {
    let d = Deployment::new(controller("fotsmc"), loop_spec()).unwrap();
    let mut image = [0u8; 2048];
    let n = d.to_bytes(&mut image).unwrap();
    let mut bad = image[..n].to_vec();
    assert_eq!(bad[149], 1);
    bad[149] = 10;
    let crc = crc32(&bad[..n - 4]);
    bad[n - 4..].copy_from_slice(&crc.to_le_bytes());
    assert!(matches!(
        Deployment::from_bytes(&bad),
        Err(LoadError::BadValue {
            field: "manifold.exponents",
            value: 10
        })
    ));
}

/// A recorder sampling every third step keeps the reading and the command of steps 0, 3, 6, 9
/// (the first call records), as the steps returned them.
#[test]
fn a_recorder_samples_every_nth_step() {
    let mut d = Deployment::new(controller("pid"), loop_spec()).unwrap();
    let mut rec = Recorder::<2, 8>::new([Signal::SensorV, Signal::CommandV], 3).unwrap();
    let mut want = Vec::new();
    for k in 0..10 {
        let y_v = wobble(k) * SENSOR_V_PER_M;
        let out = d.step(y_v, None);
        if k % 3 == 0 {
            want.push([y_v, out.u_v]);
        }
        rec.sample(&d);
    }
    let got: Vec<[f64; 2]> = rec.iter().copied().collect();
    assert_eq!(got, want);
    assert_eq!(rec.capacity(), 8);
}

/// A byte changed behind a checksum made good again (a writer's bug, not a transmission
/// error) is refused or read as another valid image, never a panic: every byte of a FOTSMC
/// image (the richest layout: counts, kinds, exponents, the reaching law) set in turn to each
/// of the values at and around the format's bounds.
#[test]
fn any_byte_behind_a_good_checksum_is_refused_or_read_never_a_panic() {
    let d = Deployment::new(controller("fotsmc"), loop_spec()).unwrap();
    let mut image = [0u8; 2048];
    let n = d.to_bytes(&mut image).unwrap();
    let mut refused = 0;
    for i in 0..n - 4 {
        for v in [0u8, 1, 2, 3, 4, 5, 6, 9, 10, 11, 0x7f, 0x80, 0xfe, 0xff] {
            let mut bad = image[..n].to_vec();
            if bad[i] == v {
                continue;
            }
            bad[i] = v;
            let crc = crc32(&bad[..n - 4]);
            bad[n - 4..].copy_from_slice(&crc.to_le_bytes());
            if Deployment::from_bytes(&bad).is_err() {
                refused += 1;
            }
        }
    }
    // most such changes are caught by the fields' own checks
    assert!(refused > 0);
}

/// The reaching law's kind is checked against the kinds the format has: one past the last
/// is refused by name (the reaching-law tag sits right after the manifold's `p` and `q`).
#[test]
fn a_reaching_kind_beyond_the_format_is_refused_by_name() {
    let d = Deployment::new(controller("fotsmc"), loop_spec()).unwrap();
    let mut image = [0u8; 2048];
    let n = d.to_bytes(&mut image).unwrap();
    // byte 149 is the exponent count (see above), then count u32s of p and of q
    let count = image[149] as usize;
    let at = 150 + 8 * count;
    let mut found = false;
    for kinds in 5u8..=6 {
        let mut bad = image[..n].to_vec();
        assert!(bad[at] < 5, "reaching kind byte {at} = {}", bad[at]);
        bad[at] = kinds;
        let crc = crc32(&bad[..n - 4]);
        bad[n - 4..].copy_from_slice(&crc.to_le_bytes());
        match Deployment::from_bytes(&bad) {
            Err(LoadError::BadValue {
                field: "reaching.kind",
                value,
            }) => {
                assert_eq!(value, u32::from(kinds));
                found = true;
            }
            other => panic!("kind {kinds}: {other:?}"),
        }
    }
    assert!(found);
}

/// The largest observer the format holds (14 states on an order-10 design: an 11 x 14 `deriv`
/// matrix) through bytes and back, stepping as the controller by hand.
#[test]
fn the_largest_observer_round_trips() {
    use nanoservo_core::smc::design_model::DesignModel;
    use nanoservo_core::smc::observer::MAX_OBSERVER_DIM;
    use nanoservo_core::smc::{Lsmc, LsmcParams, MAX_ORDER, Sensing, SmcCoreParams};
    let a = [1.0, 3.0, 5.0, 6.0, 5.0, 4.0, 3.0, 2.0, 1.0, 0.5];
    let design = DesignModel::new(MAX_ORDER, 4500.0, &a, 2.8e-6, &[], T).unwrap();
    let sensing = Sensing::Measured {
        observer: common::observer_of(MAX_ORDER, MAX_OBSERVER_DIM),
        predict_steps: 1,
    };
    let core = SmcCoreParams::new(design, common::limits(), sensing, 1, None)
        .unwrap()
        .with_position_unit(1e-6)
        .unwrap();
    let c = AnyController::Lsmc(Lsmc::new(LsmcParams::new(core, 2e-4, 2.0, 0.05).unwrap()));
    let mut by_hand = c.clone();
    by_hand.reset(OP).unwrap();
    let d = Deployment::new(c, loop_spec()).unwrap();
    let mut image = vec![0u8; d.encoded_len()];
    let n = d.to_bytes(&mut image).unwrap();
    let mut loaded = Deployment::from_bytes(&image[..n]).unwrap();
    let mut again = vec![0u8; n];
    assert_eq!(loaded.to_bytes(&mut again), Ok(n));
    assert_eq!(again, image);
    for k in 0..20 {
        let y_v = wobble(k) * SENSOR_V_PER_M;
        let got = loaded.step(y_v, None);
        let [now, ahead] = reference(k);
        let want = by_hand.step(&StepInput {
            reference: &now,
            y: y_v / SENSOR_V_PER_M,
            reference_ahead: Some(&ahead),
            derivatives: None,
        });
        assert_eq!(got.u_v.to_bits(), want.to_bits(), "k = {k}");
        assert_eq!(got.fault, None, "k = {k}");
    }
}

/// The registry of kinds is whole: the test controllers cover every variant (an exhaustive
/// match: a new variant is a compile error here until it is listed), and each one's kind is
/// in `Kind::ALL` with a tag of its own that reads back to it (a kind left out of `ALL` fails
/// here, and its images would not load).
#[test]
fn every_kind_is_in_the_registry_with_a_tag_of_its_own() {
    let mut seen = [false; Kind::ALL.len()];
    for (name, c) in controllers() {
        let variant = match c {
            AnyController::Pid(_) => 0,
            AnyController::PpfI(_) => 1,
            AnyController::Lsmc(_) => 2,
            AnyController::Fotsmc(_) => 3,
            AnyController::NotchPid(_) => 4,
            AnyController::Irc(_) => 5,
        };
        seen[variant] = true;
        let kind = c.kind();
        assert!(
            Kind::ALL.contains(&kind),
            "{name}: {kind:?} is not in Kind::ALL"
        );
        assert_eq!(Kind::from_tag(kind.tag()), Some(kind), "{name}");
    }
    assert!(
        seen.iter().all(|s| *s),
        "tests/common controllers() misses a variant: {seen:?}"
    );
    for (i, a) in Kind::ALL.iter().enumerate() {
        for b in &Kind::ALL[i + 1..] {
            assert_ne!(a.tag(), b.tag(), "{a:?} and {b:?} share a tag");
        }
    }
    assert_eq!(Kind::from_tag(0), None);
    assert_eq!(Kind::from_tag(Kind::ALL.len() as u8 + 1), None);
}
