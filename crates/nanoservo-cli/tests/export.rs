//! Export images and vectors: a loaded image is the host's controller to the bit and replays
//! the host's closed loop exactly; every corruption, truncation and random byte string is
//! refused with a typed error, never a panic; the CLI writes both files. A learned export
//! (`export --learn`) carries every field of the learner and replays `track --learn`'s run to
//! the bit.

use nanoservo::control::{ControllerKind, DesignSource, LoopBuilder, Params, SensingMode};
use nanoservo::export;
use nanoservo::learn::{self, LearnKind, LearnSpec};
use nanoservo::sim::{RunSpec, Shape};
use nanoservo::stage::StageConfig;
use nanoservo_core::Controller;
use nanoservo_core::deploy::{Deployment, LearnedDeployment, LoadError, Signal, image};
use nanoservo_core::recorder::Recorder;

fn deployments() -> Vec<(ControllerKind, SensingMode, Deployment, export::Vectors)> {
    let params = Params::paper();
    let stage = StageConfig::reference();
    let mut out = Vec::new();
    for kind in ControllerKind::ALL {
        for mode in SensingMode::ALL {
            let lp = LoopBuilder::new(kind, &params, &stage)
                .sensing(mode)
                .build()
                .unwrap();
            let spec = RunSpec {
                shape: Shape::Rounded,
                ..RunSpec::triangle(&params.reference, 100.0)
            };
            let d = export::deployment(&lp, &spec).unwrap();
            let v = export::vectors(&lp, &spec, 2000).unwrap();
            out.push((kind, mode, d, v));
        }
    }
    out
}

#[test]
fn a_loaded_image_is_the_hosts_controller_and_replays_its_run_exactly() {
    for (kind, mode, d, v) in deployments() {
        let image = export::image(&d);
        let mut loaded = Deployment::from_bytes(&image).unwrap();
        // the same controller, field by field, at rest (Debug prints every value exactly)
        assert_eq!(
            format!("{:?}", loaded.controller()),
            format!("{:?}", d.controller()),
            "{kind:?} {mode:?}"
        );
        assert_eq!(loaded.loop_spec(), d.loop_spec());
        // writing it again gives the same bytes
        assert_eq!(export::image(&loaded), image, "{kind:?} {mode:?}");
        // and the host's closed loop (simulate) replays to the bit, twice (reset in between)
        for _ in 0..2 {
            let r = export::replay(&mut loaded, &v);
            assert_eq!((r.steps, r.faulted_steps), (2000, 0), "{kind:?} {mode:?}");
            assert_eq!(r.max_abs_diff_v, 0.0, "{kind:?} {mode:?}");
        }
        assert_eq!(
            v.derivatives.is_empty(),
            loaded.derivative_order().is_none(),
            "{kind:?} {mode:?}"
        );
    }
}

#[test]
fn every_corruption_and_truncation_is_refused_and_random_bytes_never_panic() {
    let (_, _, d, _) = deployments()
        .into_iter()
        .find(|(k, m, _, _)| *k == ControllerKind::Fotsmc && *m == SensingMode::Measured)
        .unwrap();
    let image = export::image(&d);
    // every bit of every byte flipped: refused (the checksum, or a header check before it)
    for i in 0..image.len() {
        for bit in 0..8 {
            let mut b = image.clone();
            b[i] ^= 1 << bit;
            assert!(Deployment::from_bytes(&b).is_err(), "byte {i} bit {bit}");
        }
    }
    // every truncation and a padded copy: refused on length (or too short)
    for n in 0..image.len() {
        assert!(matches!(
            Deployment::from_bytes(&image[..n]),
            Err(LoadError::TooShort { .. } | LoadError::LengthMismatch { .. })
        ));
    }
    let mut padded = image.clone();
    padded.push(0);
    assert!(matches!(
        Deployment::from_bytes(&padded),
        Err(LoadError::LengthMismatch { .. })
    ));
    // another version, with a valid checksum: refused by version; version 2 on a version 1
    // payload lacks its sections count
    let with_version = |v: u8| {
        let mut b = image.clone();
        b[4] = v;
        let n = b.len();
        let crc = nanoservo_core::deploy::crc32(&b[..n - 4]);
        b[n - 4..].copy_from_slice(&crc.to_le_bytes());
        Deployment::from_bytes(&b).unwrap_err()
    };
    assert_eq!(
        with_version(3),
        LoadError::UnsupportedVersion {
            found: 3,
            supported: 2
        }
    );
    assert_eq!(with_version(2), LoadError::Truncated { field: "sections" });
    // payload changes behind a fixed checksum: whatever the value, an error or a controller,
    // never a panic (a cheap fuzz of the parser and the constructors behind it)
    let mut x = 0x1234_5678_9abc_def0u64;
    for _ in 0..20_000 {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut b = image.clone();
        let n = b.len();
        for _ in 0..1 + (x >> 60) {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
            let i = 12 + (x >> 33) as usize % (n - 16);
            b[i] = (x >> 24) as u8;
        }
        let crc = nanoservo_core::deploy::crc32(&b[..n - 4]);
        b[n - 4..].copy_from_slice(&crc.to_le_bytes());
        if let Ok(mut d) = Deployment::from_bytes(&b) {
            // a loadable mutant still keeps the contract on a step
            let out = d.step(2.75, None);
            assert!(out.u_v.is_finite());
        }
        // and random lengths of random bytes
        let len = (x >> 50) as usize % 64;
        let junk: Vec<u8> = (0..len).map(|i| (x >> (i % 56)) as u8).collect();
        assert!(Deployment::from_bytes(&junk).is_err());
    }
}

#[test]
fn the_recorder_samples_the_deployed_loop() {
    let (_, _, mut d, v) = deployments()
        .into_iter()
        .find(|(k, m, _, _)| *k == ControllerKind::Pid && *m == SensingMode::Measured)
        .unwrap();
    let mut rec =
        Recorder::<3, 100>::new([Signal::SensorV, Signal::CommandV, Signal::ErrorM], 4).unwrap();
    d.reset().unwrap();
    for k in 0..1000 {
        d.step(v.y_v[k], None);
        rec.sample(&d);
    }
    // every 4th of 1000 samples is 250 records; the newest 100 are kept
    assert_eq!((rec.len(), rec.overwritten()), (100, 150));
    for (i, r) in rec.iter().enumerate() {
        let k = 600 + 4 * i; // the oldest kept is the 151st record, sample 600
        assert_eq!(r[0], v.y_v[k]);
        assert_eq!(r[1], v.u_v[k]);
        assert!(r[2].abs() < 1e-6, "error {} m", r[2]);
    }
    assert_eq!(d.fault(), None);
    assert_eq!(d.controller().fault(), None);
}

#[test]
fn the_cores_chirp_is_the_experiments_chirp() {
    use nanoservo::ident::{Chirp, Sweep};
    for sweep in Sweep::ALL {
        let host = Chirp {
            sweep,
            duration_s: 0.5,
            ..Chirp::paper()
        };
        let cmds = host.commands(5.0, 20_000.0);
        let target = nanoservo_core::chirp::Chirp::new(
            sweep,
            host.fmin_hz,
            host.fmax_hz,
            host.duration_s,
            host.amplitude_v,
            5.0,
            5e-5,
        )
        .unwrap();
        assert_eq!(target.len() as usize, cmds.len());
        // t = k/fs on the host, k T on the target, std's sin against libm's: equal to rounding
        for (k, (a, b)) in cmds.iter().zip(target).enumerate() {
            assert!((a - b).abs() < 1e-12, "{sweep:?} sample {k}: {a} vs {b}");
        }
    }
}

#[test]
fn export_cli_writes_the_image_and_the_vectors() {
    let dir = super::scratch_dir();
    let image = dir.join("export-fotsmc.nsv");
    let vectors = dir.join("export-fotsmc.csv");
    let (code, out, err) = super::run_cli(&[
        "export",
        "--controller",
        "fotsmc",
        "--out",
        image.to_str().unwrap(),
        "--vectors",
        vectors.to_str().unwrap(),
        "--steps",
        "2500",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["steps"], 2500);
    assert_eq!(j["host_replay_max_abs_diff_v"], 0.0);
    assert_eq!(j["bytes"], std::fs::metadata(&image).unwrap().len());
    let v = export::read_vectors(&vectors).unwrap();
    assert_eq!(v.len(), 2500);
    let text = std::fs::read_to_string(&vectors).unwrap();
    assert!(text.starts_with("k,y_v,u_v\n0,"));
    let mut d = export::load(&image).unwrap();
    assert_eq!(export::replay(&mut d, &v).max_abs_diff_v, 0.0);
    // bad arguments are named
    for (args, flag) in [
        (vec!["--steps", "0"], "--steps"),
        (vec!["--freq", "-3"], "--freq"),
    ] {
        let mut a = vec!["export", "--controller", "pid", "--out", "/tmp/x.nsv"];
        a.extend(args);
        let (code, _, err) = super::run_cli(&a);
        assert_ne!(code, 0);
        assert!(err.contains(flag), "{err}");
    }
    // a vectors file with a bad row is refused with its line
    let bad = super::scratch_file("bad-vectors.csv", "k,y_v,u_v\n0,1.0,2.0\n1,x,2.0\n");
    let e = export::read_vectors(&bad).unwrap_err().to_string();
    assert!(e.contains("line 3") && e.contains("y_v"), "{e}");
}

/// A learned image at the host's capacity.
fn from_bytes(b: &[u8]) -> Result<LearnedDeployment, LoadError> {
    LearnedDeployment::from_bytes(b)
}

#[test]
fn a_learned_export_carries_every_field_and_replays_the_track_learn_run_to_the_bit() {
    let params = Params::paper();
    let stage = StageConfig::reference();
    let spec = RunSpec {
        record: true,
        ..RunSpec::triangle(&params.reference, 50.0)
    };
    let source = DesignSource::default();
    for (kind, form) in [
        (ControllerKind::Pid, LearnKind::Ilc),
        (ControllerKind::Fotsmc, LearnKind::Rc),
    ] {
        let ls = LearnSpec::new(form);
        let (sensing, what) = (SensingMode::Measured, format!("{kind:?} {form:?}"));
        let ll = learn::design_loop(kind, &params, &stage, &stage, &source, sensing, &spec, &ls)
            .unwrap();
        let d = export::learned_deployment(&ll, &spec).unwrap();
        let bytes = export::image(d.as_ref());
        assert_eq!(image::version_of(&bytes), Some(2), "{what}");
        let mut loaded: Box<LearnedDeployment> = Box::new(from_bytes(&bytes).unwrap());
        // every field: the learner's parameters, the controller, the loop, the bytes again
        assert_eq!(
            loaded.controller().learner().params(),
            &ll.design.params,
            "{what}"
        );
        assert_eq!(
            format!("{:?}", loaded.feedback()),
            format!("{:?}", d.feedback())
        );
        assert_eq!(loaded.loop_spec(), d.loop_spec());
        assert_eq!(export::image(loaded.as_ref()), bytes, "{what}");
        // the run `track --learn` simulates: its commands are the vectors' and the image's
        let o = learn::run(kind, &params, &stage, &stage, &source, sensing, &spec, &ls).unwrap();
        let trace = o.run.trace.unwrap();
        let steps = export::learned_run_steps(&ll, &spec);
        assert_eq!((trace.u.len(), steps), (40 * 400, 40 * 400), "{what}");
        let v = export::learned_vectors(&ll, &spec, steps).unwrap();
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&v.u_v), bits(&trace.u), "{what}");
        assert_eq!(bits(&v.y_v), bits(&trace.y_v), "{what}");
        for _ in 0..2 {
            let r = export::replay(loaded.as_mut(), &v);
            assert_eq!((r.steps, r.faulted_steps), (steps, 0), "{what}");
            assert_eq!(r.max_abs_diff_v, 0.0, "{what}");
        }
        // and the run did learn (so the replay exercised the learner)
        let its = &o.iterations;
        assert!(
            its.last().unwrap().max_pct < 0.3 * its[0].max_pct,
            "{what}: {its:?}"
        );
        // a plain loader refuses it by kind
        assert_eq!(
            Deployment::from_bytes(&bytes).unwrap_err(),
            LoadError::LearnerMismatch {
                image_has_learner: true
            }
        );
        // every truncation, and one flipped bit in every byte of the learner section
        let section =
            d.encoded_len() - export::image(&export::deployment(&ll.lp, &spec).unwrap()).len();
        for n in 0..bytes.len() {
            assert!(from_bytes(&bytes[..n]).is_err(), "{what} cut at {n}");
        }
        for i in bytes.len() - 4 - section..bytes.len() {
            let mut b = bytes.clone();
            b[i] ^= 1 << (i % 8);
            assert!(
                matches!(from_bytes(&b), Err(LoadError::BadChecksum { .. })),
                "{what} byte {i}"
            );
        }
    }
}

#[test]
fn export_cli_carries_the_learner() {
    let dir = super::scratch_dir();
    let image = dir.join("export-pid-ilc.nsv");
    let vectors = dir.join("export-pid-ilc.csv");
    let (code, out, err) = super::run_cli(&[
        "export",
        "--controller",
        "pid",
        "--learn",
        "ilc",
        "--iterations",
        "10",
        "--out",
        image.to_str().unwrap(),
        "--vectors",
        vectors.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["format_version"], 2);
    assert_eq!(j["learning"]["form"], "ilc");
    assert_eq!(j["learning"]["period_samples"], 400);
    assert_eq!(j["learning"]["iterations"], 10);
    assert_eq!(j["learning"]["start_period"], 6);
    // 6 periods without, trial 0 and 10 iterations, the window of 4: 20 periods of 400
    assert_eq!(j["steps"], 8000);
    assert_eq!(j["host_replay_max_abs_diff_v"], 0.0);
    assert_eq!(j["warnings"], serde_json::json!([]));
    let mut d = export::load_learned(&image).unwrap();
    let v = export::read_vectors(&vectors).unwrap();
    assert_eq!(export::replay(d.as_mut(), &v).max_abs_diff_v, 0.0);
    let e = export::load(&image).unwrap_err().to_string();
    assert!(e.contains("learned feedforward"), "{e}");
    // vectors that stop before the feedforward freezes are said to
    let (code, out, err) = super::run_cli(&[
        "export",
        "--controller",
        "pid",
        "--learn",
        "ilc",
        "--iterations",
        "10",
        "--out",
        image.to_str().unwrap(),
        "--vectors",
        vectors.to_str().unwrap(),
        "--steps",
        "5000",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(
        j["warnings"][0].as_str().unwrap().contains("frozen phase"),
        "{j}"
    );
    // what cannot be learned is refused by flag
    for (args, flag) in [
        (vec!["--learn", "ilc", "--sensing", "ideal"], "--sensing"),
        (vec!["--learn", "rc", "--freq", "30.7"], "--freq"),
        (vec!["--learn", "ilc", "--learn-gain", "3"], "--learn-gain"),
        (vec!["--iterations", "5"], "--learn"),
    ] {
        let mut a = vec!["export", "--controller", "pid", "--out", "/tmp/x.nsv"];
        a.extend(args);
        let (code, _, err) = super::run_cli(&a);
        assert_ne!(code, 0);
        assert!(err.contains(flag), "{err}");
    }
}
