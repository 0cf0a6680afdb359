//! The C ABI against the host: an exported fotsmc (and a PID, and a PID with a learned
//! feedforward) replay the host's closed-loop commands exactly through `nsv_load`/`nsv_step`;
//! corrupted and truncated files are refused with a message.

use nanoservo::control::{ControllerKind, DesignSource, LoopBuilder, Params, SensingMode};
use nanoservo::export;
use nanoservo::learn::{self, LearnKind, LearnSpec};
use nanoservo::sim::RunSpec;
use nanoservo::stage::StageConfig;
use nanoservo_ffi::*;
use std::ffi::{CStr, CString};

fn error() -> String {
    // SAFETY: nsv_last_error returns a valid NUL-terminated string.
    unsafe { CStr::from_ptr(nsv_last_error()) }
        .to_string_lossy()
        .into_owned()
}

fn exported(kind: ControllerKind, sensing: SensingMode) -> (Vec<u8>, export::Vectors) {
    let params = Params::paper();
    let stage = StageConfig::reference();
    let lp = LoopBuilder::new(kind, &params, &stage)
        .sensing(sensing)
        .build()
        .unwrap();
    let spec = RunSpec::triangle(&params.reference, 50.0);
    let d = export::deployment(&lp, &spec).unwrap();
    (
        export::image(&d),
        export::vectors(&lp, &spec, 2500).unwrap(),
    )
}

/// The PID at 50 Hz with iterative learning, as `export --learn ilc` writes it.
fn exported_learned() -> (Vec<u8>, export::Vectors, usize) {
    let params = Params::paper();
    let stage = StageConfig::reference();
    let spec = RunSpec::triangle(&params.reference, 50.0);
    let ll = learn::design_loop(
        ControllerKind::Pid,
        &params,
        &stage,
        &stage,
        &DesignSource::default(),
        SensingMode::Measured,
        &spec,
        &LearnSpec::new(LearnKind::Ilc),
    )
    .unwrap();
    let d = export::learned_deployment(&ll, &spec).unwrap();
    let steps = export::learned_run_steps(&ll, &spec);
    (
        export::image(d.as_ref()),
        export::learned_vectors(&ll, &spec, steps).unwrap(),
        ll.design.params.period(),
    )
}

fn scratch(name: &str, bytes: &[u8]) -> CString {
    let dir = std::env::temp_dir().join(format!("nanoservo-ffi-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    CString::new(path.to_str().unwrap()).unwrap()
}

#[test]
fn an_exported_controller_replays_the_host_exactly_through_the_abi() {
    for (kind, sensing) in [
        (ControllerKind::Fotsmc, SensingMode::Measured),
        (ControllerKind::Pid, SensingMode::Measured),
        (ControllerKind::Fotsmc, SensingMode::Ideal),
    ] {
        let (image, v) = exported(kind, sensing);
        let path = scratch(&format!("{}-{}.nsv", kind.name(), sensing.name()), &image);
        // SAFETY: a valid path; the controller is used, then freed once.
        unsafe {
            let c = nsv_load(path.as_ptr());
            assert!(!c.is_null(), "{}", error());
            let needed = nsv_derivatives_needed(c);
            assert_eq!(needed > 0, sensing == SensingMode::Ideal);
            for pass in 0..2 {
                let mut worst = 0.0f64;
                for k in 0..v.len() {
                    let mut u = f64::NAN;
                    let code = if needed > 0 {
                        let d = &v.derivatives[k];
                        nsv_step_derivatives(c, v.y_v[k], d.as_ptr(), d.len(), &mut u)
                    } else {
                        nsv_step(c, v.y_v[k], &mut u)
                    };
                    assert_eq!(code, NSV_OK, "{kind:?} step {k}");
                    worst = worst.max((u - v.u_v[k]).abs());
                }
                assert_eq!(worst, 0.0, "{kind:?} {sensing:?} pass {pass}");
                assert_eq!(nsv_reset(c), NSV_OK); // the second pass starts from the reset
            }
            // a NaN reading is held with a fault code, the command finite
            let mut u = f64::NAN;
            assert_eq!(nsv_step(c, f64::NAN, &mut u), NSV_FAULT_BAD_INPUT);
            assert!(u.is_finite());
            assert_eq!(nsv_fault(c), NSV_FAULT_BAD_INPUT);
            nsv_free(c);
        }
    }
}

#[test]
fn corrupted_and_truncated_exports_are_refused_with_a_message() {
    let (image, _) = exported(ControllerKind::Fotsmc, SensingMode::Measured);
    let mut flipped = image.clone();
    flipped[image.len() / 2] ^= 0x10;
    let cases: [(&str, Vec<u8>, &str); 5] = [
        ("flipped.nsv", flipped, "checksum"),
        (
            "truncated.nsv",
            image[..image.len() - 9].to_vec(),
            "truncated",
        ),
        ("header.nsv", image[..10].to_vec(), "too short"),
        ("empty.nsv", Vec::new(), "too short"),
        (
            "version.nsv",
            {
                let mut v = image.clone();
                v[4] = 9;
                v
            },
            "version 9",
        ),
    ];
    for (name, bytes, expect) in cases {
        let path = scratch(name, &bytes);
        // SAFETY: a valid path.
        let c = unsafe { nsv_load(path.as_ptr()) };
        assert!(c.is_null(), "{name} accepted");
        assert!(error().contains(expect), "{name}: {}", error());
    }
}

#[test]
fn a_learned_export_replays_the_host_exactly_through_the_abi() {
    let (image, v, n) = exported_learned();
    assert_eq!(n, 400);
    let path = scratch("pid-ilc.nsv", &image);
    // SAFETY: a valid path; the controller is used, then freed once.
    unsafe {
        let c = nsv_load(path.as_ptr());
        assert!(!c.is_null(), "{}", error());
        assert_eq!(nsv_learner_period(c), 400);
        assert_eq!(nsv_learner_iteration(c), NSV_NOT_LEARNING);
        let mut worst = 0.0f64;
        for k in 0..v.len() {
            let mut u = f64::NAN;
            assert_eq!(nsv_step(c, v.y_v[k], &mut u), NSV_OK, "step {k}");
            worst = worst.max((u - v.u_v[k]).abs());
        }
        assert_eq!(worst, 0.0);
        // 40 periods stepped, the learner started after 6: the 41st period is iteration 34
        assert_eq!(v.len(), 40 * 400);
        assert_eq!(nsv_learner_iteration(c), 34);
        assert_eq!(nsv_reset(c), NSV_OK);
        assert_eq!(nsv_learner_iteration(c), NSV_NOT_LEARNING);
        nsv_free(c);
    }
    // a plain export has no learner
    let (plain, _) = exported(ControllerKind::Pid, SensingMode::Measured);
    let path = scratch("pid-plain.nsv", &plain);
    // SAFETY: a valid path.
    unsafe {
        let c = nsv_load(path.as_ptr());
        assert_eq!(nsv_learner_period(c), 0);
        assert_eq!(nsv_learner_iteration(c), NSV_NOT_LEARNING);
        assert_eq!(nsv_learner_period(std::ptr::null()), NSV_ERR_NULL);
        nsv_free(c);
    }
    // the learner section corrupted or cut: refused with a message
    let mut flipped = image.clone();
    let at = image.len() - 100; // inside the update filter's taps
    flipped[at] ^= 0x01;
    for (name, bytes, expect) in [
        ("learned-flipped.nsv", flipped, "checksum"),
        (
            "learned-cut.nsv",
            image[..image.len() - 1].to_vec(),
            "truncated",
        ),
    ] {
        let path = scratch(name, &bytes);
        // SAFETY: a valid path.
        let c = unsafe { nsv_load(path.as_ptr()) };
        assert!(c.is_null(), "{name} accepted");
        assert!(error().contains(expect), "{name}: {}", error());
    }
}
