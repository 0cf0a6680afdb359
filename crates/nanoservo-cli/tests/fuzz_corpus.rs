//! The fuzz targets' seed corpus (`fuzz/corpus/<target>/`), replayed through the targets' own
//! checks (`nanoservo::fuzz_checks`), so that `cargo test` keeps what fuzzing established
//! without the nightly toolchain. A long fuzzing run: `cargo +nightly fuzz run <target> --
//! -max_total_time=3600` from `fuzz/` (README, "Guarantees").

use nanoservo::fuzz_checks;
use std::path::PathBuf;

/// A target's check.
type Check = fn(&[u8]);

/// Each target and its check.
const TARGETS: [(&str, Check); 7] = [
    ("stage_toml", fuzz_checks::stage_toml),
    ("params_toml", fuzz_checks::params_toml),
    ("model_toml", fuzz_checks::model_toml),
    ("hysteresis_toml", fuzz_checks::hysteresis_toml),
    ("export_image", fuzz_checks::export_image),
    ("record_csv", fuzz_checks::record_csv),
    ("core_step", fuzz_checks::core_step),
];

fn corpus(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/corpus")
        .join(target);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let data = std::fs::read(&p).unwrap();
            (p, data)
        })
        .collect()
}

#[test]
fn every_fuzz_target_passes_its_seed_corpus() {
    for (target, check) in TARGETS {
        let files = corpus(target);
        // each target has seeds that are accepted and seeds that are refused
        assert!(files.len() >= 3, "{target}: {} seeds", files.len());
        for (path, data) in files {
            let r = std::panic::catch_unwind(|| check(&data));
            assert!(r.is_ok(), "{target}: {} broke its check", path.display());
        }
    }
}

/// The checks are sharp: a controller that changes its state on a held step, or returns a
/// command past its limits, is caught by the same check the fuzz target and the property
/// tests use.
#[test]
fn the_step_check_catches_a_broken_contract() {
    use nanoservo_core::{Controller, Fault, OperatingPoint, OutputLimits, StepInput};
    #[derive(Clone, Debug)]
    struct Bad {
        x: f64,
        held: bool,
    }
    impl Controller for Bad {
        fn step(&mut self, input: &StepInput<'_>) -> f64 {
            self.x += 1.0;
            self.held = !input.y.is_finite();
            if self.held { 0.0 } else { 20.0 }
        }
        fn reset(&mut self, _: OperatingPoint) -> Result<(), Fault> {
            Ok(())
        }
        fn fault(&self) -> Option<Fault> {
            self.held.then_some(Fault::BadInput)
        }
        fn last_step_fault(&self) -> Option<Fault> {
            self.fault()
        }
    }
    let limits = OutputLimits::new(0.0, 10.0).unwrap();
    let r = [0.0];
    let mut last = 0.0;
    let mut c = Bad {
        x: 0.0,
        held: false,
    };
    let e = fuzz_checks::check_step(&mut c, limits, &StepInput::new(&r, 0.0), &mut last);
    assert!(e.unwrap_err().contains("outside"));
    let e = fuzz_checks::check_step(&mut c, limits, &StepInput::new(&r, f64::NAN), &mut last);
    assert!(e.unwrap_err().contains("changed the state"));
}
