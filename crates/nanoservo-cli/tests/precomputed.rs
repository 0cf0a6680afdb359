//! The shipped results (`data/tuned/*.toml`): current for this code and its inputs, and
//! reproducing their own figures; the claims the README draws from them.

use nanoservo::control::{ControllerKind, Params};
use nanoservo::stage::StageConfig;
use nanoservo::tune::{RobustSpec, RobustStatistic};
use nanoservo_paper::precomputed::{Precomputed, RetuneSettings, SetKind, recheck, regenerate};

const REGENERATE: &str = "regenerate them with `cargo run --release -- reproduce --retune` \
                          (minutes) and commit crates/nanoservo-paper/data/tuned/";

/// Fails when the code or the inputs changed since the shipped results were computed.
#[test]
fn shipped_results_are_current() {
    let p = Precomputed::shipped().unwrap();
    let stale = p.stale(
        &Params::paper(),
        &StageConfig::reference(),
        &RetuneSettings::default(),
    );
    assert!(
        stale.is_empty(),
        "stale shipped results: {stale:?}; {REGENERATE}"
    );
}

/// Each tuned set run again on the stage, and the recorded stages of every ensemble, give the
/// recorded figures: the simulator and the controllers still compute what the files say.
#[test]
fn shipped_results_reproduce_their_figures() {
    let p = Precomputed::shipped().unwrap();
    let diffs = recheck(
        &p,
        &Params::paper(),
        &StageConfig::reference(),
        &RetuneSettings::default(),
        1e-9,
    )
    .unwrap();
    assert!(diffs.is_empty(), "{diffs:?}; {REGENERATE}");
    assert_eq!(p.tuned.set.len(), ControllerKind::ALL.len());
    assert_eq!(p.robust.set.len(), ControllerKind::ALL.len());
}

/// Acceptance (issue 11): robust tuning lowers the proposed controller's 95th-percentile MAX
/// over the evaluation ensemble (seed 1, not the tuning's 1001) against the paper's parameters
/// and against tuning on the one stage, and it holds on at least 95 % of the stages.
#[test]
fn robust_tuning_lowers_the_proposed_controllers_ensemble_p95() {
    let p = Precomputed::shipped().unwrap();
    let spread = nanoservo_paper::protocol::ENSEMBLE_SPREAD_PCT;
    assert_ne!(
        p.ensemble.seed,
        p.robust.robust.as_ref().unwrap().seed,
        "evaluated on other stages than it was tuned on"
    );
    let p95 = |set| {
        p.summary(set, ControllerKind::Fotsmc, spread)
            .unwrap()
            .max_pct_p95
            .unwrap()
    };
    let (paper, tuned, robust) = (
        p95(SetKind::Paper),
        p95(SetKind::Tuned),
        p95(SetKind::Robust),
    );
    assert!(
        robust < paper && robust < tuned,
        "{robust} vs {paper}, {tuned}"
    );
    let r = p
        .summary(SetKind::Robust, ControllerKind::Fotsmc, spread)
        .unwrap();
    assert!(r.fraction_stable >= 0.95, "{r:?}");
}

/// `--retune`'s machinery on a small protocol: the written files load back unchanged, are
/// current for their settings and reproduce their figures; changing an input makes them stale.
#[test]
fn retuned_results_load_back_current_and_detect_a_changed_input() {
    let base = Params::paper();
    let stage = StageConfig::reference();
    let settings = RetuneSettings {
        controllers: vec![ControllerKind::Pid, ControllerKind::Fotsmc],
        budget: 16,
        freqs_hz: vec![50.0],
        robust: RobustSpec {
            ensemble: nanoservo::analysis::EnsembleSpec::new(3, 10.0, 1001),
            statistic: RobustStatistic::Worst,
        },
        ensemble_samples: 4,
        ensemble_spreads_pct: vec![10.0],
        ..RetuneSettings::default()
    };
    let pre = regenerate(&base, &stage, &settings, &|_, _, _| {}).unwrap();
    let dir = crate::scratch_dir().join("retuned");
    let files = pre.write(&dir).unwrap();
    assert_eq!(files.len(), 4);
    let read = |i: usize| std::fs::read_to_string(&files[i]).unwrap();
    let back = Precomputed {
        tuned: toml::from_str(&read(0)).unwrap(),
        robust: toml::from_str(&read(1)).unwrap(),
        ensemble: toml::from_str(&read(2)).unwrap(),
        ablations: toml::from_str(&read(3)).unwrap(),
    };
    assert_eq!(back, pre, "the files round-trip exactly");
    assert!(back.stale(&base, &stage, &settings).is_empty());
    assert!(
        recheck(&back, &base, &stage, &settings, 1e-12)
            .unwrap()
            .is_empty()
    );
    // the robust tuning never ends worse than its start (the start is in the population)
    for set in &back.robust.set {
        assert!(
            set.objective_tuned <= set.objective_start.unwrap(),
            "{set:?}"
        );
        assert!(set.holds.is_some());
    }
    let mut changed = base.clone();
    changed.pid.kp *= 1.01;
    let stale = back.stale(&changed, &stage, &settings);
    assert_eq!(stale.len(), 4, "{stale:?}");
    let mut other = settings.clone();
    other.budget = 17;
    assert_eq!(back.stale(&base, &stage, &other).len(), 2);
}
