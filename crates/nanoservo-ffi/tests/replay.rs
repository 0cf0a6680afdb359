//! The C ABI against the host: an exported fotsmc (and a PID) replay the host's closed-loop
//! commands exactly through `nsv_load`/`nsv_step`; corrupted and truncated files are refused
//! with a message.

use nanoservo::control::{ControllerKind, LoopBuilder, Params, SensingMode};
use nanoservo::export;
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
