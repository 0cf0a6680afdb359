//! Ensembles of stages: the draws, the statistics, the command.

use crate::{run_cli, run_cli_env};
use nanoservo::analysis::{EnsembleSpec, draw_stage, draw_stages, quantile};
use nanoservo::control::ControllerKind;
use nanoservo::stage::StageConfig;

/// The percentile of numpy's default (linear interpolation, "type 7"), by hand.
#[test]
fn quantiles_interpolate_between_order_statistics() {
    let v = [4.0, 1.0, 3.0, 2.0];
    // h = q (n - 1): 0.95 * 3 = 2.85 -> 3 + 0.85 (4 - 3)
    assert!((quantile(&v, 0.95).unwrap() - 3.85).abs() < 1e-12);
    assert_eq!(quantile(&v, 0.5), Some(2.5));
    assert_eq!(quantile(&v, 0.0), Some(1.0));
    assert_eq!(quantile(&v, 1.0), Some(4.0));
    assert_eq!(quantile(&[7.0], 0.95), Some(7.0));
    assert_eq!(quantile(&[], 0.5), None);
}

/// The draws follow their documented distributions: mode-frequency factors uniform in
/// `1 +- s` (mean 1, variance `s^2/3`), the anti-resonance beside a mode within `s/4` of it,
/// dampings log-uniform within `(1 + 3 s)^+-1`; a stage is the same whatever the ensemble's
/// size (common random numbers) and differs from the next one.
#[test]
fn stages_follow_the_documented_distributions() {
    let nominal = StageConfig::reference();
    let s = 0.1;
    let spec = EnsembleSpec::new(2000, 100.0 * s, 7);
    let stages = draw_stages(&nominal, &spec).unwrap();
    let f: Vec<f64> = stages
        .iter()
        .map(|d| d.stage.mechanics.modes[0].freq_hz / nominal.mechanics.modes[0].freq_hz)
        .collect();
    let n = f.len() as f64;
    let mean = f.iter().sum::<f64>() / n;
    let var = f.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    // standard errors: s/sqrt(3 n) = 1.3e-3 for the mean, ~1.2e-4 for the variance (3.3e-3)
    assert!((mean - 1.0).abs() < 5e-3, "{mean}");
    assert!((var / (s * s / 3.0) - 1.0).abs() < 0.12, "{var}");
    assert!(f.iter().all(|x| (x - 1.0).abs() <= s + 1e-12));
    assert!(f.iter().cloned().fold(0.0, f64::max) > 1.0 + 0.98 * s);
    for d in &stages {
        let m = &d.stage.mechanics;
        // 4.3 kHz moves with the 4.5 kHz mode, within s/4
        let ratio = (m.antiresonances[0].freq_hz / nominal.mechanics.antiresonances[0].freq_hz)
            / (m.modes[1].freq_hz / nominal.mechanics.modes[1].freq_hz);
        assert!((ratio - 1.0).abs() <= 0.25 * s + 1e-12, "{ratio}");
        let z = m.modes[0].zeta / nominal.mechanics.modes[0].zeta;
        assert!(z.ln().abs() <= (1.0 + 3.0 * s).ln() + 1e-12, "{z}");
        let h = &d.stage.hysteresis;
        assert!(h.alpha3_per_v <= h.alpha2_per_v);
        assert_eq!(
            d.stage.timing.computational_delay_samples,
            nominal.timing.computational_delay_samples
        );
    }
    let small = EnsembleSpec::new(10, 100.0 * s, 7);
    assert_eq!(draw_stage(&nominal, &small, 5).unwrap(), stages[5]);
    assert_ne!(stages[5].stage, stages[6].stage);
    assert_ne!(stages[5].noise_seed, stages[6].noise_seed);
    // one more sample of delay on every stage when asked
    let late = EnsembleSpec {
        extra_delay_probability: 1.0,
        ..small
    };
    assert_eq!(
        draw_stage(&nominal, &late, 3)
            .unwrap()
            .stage
            .timing
            .computational_delay_samples,
        nominal.timing.computational_delay_samples + 1
    );
}

/// Acceptance: 200 stages at 10 % on the reference stage list every controller with the
/// documented fields, the output is the same at 1 and 2 threads, and the proposed controller
/// holds on at least 95 % of the stages.
#[test]
fn ensemble_json_is_complete_deterministic_and_the_proposed_controller_holds() {
    let args = ["ensemble", "--samples", "200", "--spread", "10", "--json"];
    let (code, one, err) = run_cli_env(&args, &[("RAYON_NUM_THREADS", "1")]);
    assert_eq!(code, 0, "{err}");
    let (code, two, err) = run_cli_env(&args, &[("RAYON_NUM_THREADS", "2")]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(one, two, "same seed, 1 and 2 threads");
    let v: serde_json::Value = serde_json::from_str(one.trim()).unwrap();
    let list = v["controllers"].as_array().unwrap();
    assert_eq!(list.len(), ControllerKind::ALL.len());
    for k in ControllerKind::ALL {
        let c = list
            .iter()
            .find(|c| c["controller"] == k.name())
            .unwrap_or_else(|| panic!("{} missing", k.name()));
        for field in [
            "fraction_stable",
            "max_pct_median",
            "max_pct_p95",
            "rms_pct_median",
            "rms_pct_p95",
        ] {
            assert!(c[field].is_number(), "{} {field}: {c}", k.name());
        }
        let (m, p) = (c["max_pct_median"].as_f64(), c["max_pct_p95"].as_f64());
        assert!(m <= p, "{}: median above p95", k.name());
        assert_eq!(c["samples"], 200);
    }
    let proposed = list.iter().find(|c| c["controller"] == "fotsmc").unwrap();
    assert!(
        proposed["fraction_stable"].as_f64().unwrap() >= 0.95,
        "{proposed}"
    );
    assert!(v["distributions"].as_array().unwrap().len() >= 6);
    // a different seed draws other stages
    let (code, other, _) = run_cli(&[
        "ensemble",
        "--samples",
        "20",
        "--seed",
        "2",
        "--controllers",
        "pid",
        "--json",
    ]);
    assert_eq!(code, 0);
    assert_ne!(one, other);
}

#[test]
fn ensemble_arguments_are_checked() {
    for (args, flag) in [
        (vec!["ensemble", "--samples", "0"], "--samples"),
        (vec!["ensemble", "--spread", "0"], "--spread"),
        (vec!["ensemble", "--spread", "60"], "--spread"),
        (vec!["ensemble", "--extra-delay", "150"], "--extra-delay"),
        (vec!["ensemble", "--freq", "-5"], "--freq"),
        (
            vec!["tune", "--controller", "pid", "--robust", "0"],
            "--robust",
        ),
    ] {
        let (code, _, err) = run_cli(&args);
        assert_ne!(code, 0, "{args:?}");
        assert!(err.contains(flag), "{args:?}: {err}");
    }
}

/// The samples of a plan, computed one by one in any order (as a distributed engine would),
/// assemble into the ensemble `run_ensemble` computes in parallel; samples from another plan,
/// missing or out of order are refused.
#[test]
fn sharded_samples_assemble_into_the_same_ensemble() {
    use nanoservo::analysis::{EnsemblePlan, run_ensemble};
    use nanoservo::control::{Params, Setup};
    let p = Params::paper();
    let nominal = StageConfig::reference();
    let spec = EnsembleSpec::new(6, 15.0, 11);
    let designs = [(ControllerKind::Pid, &p), (ControllerKind::Fotsmc, &p)];
    let freqs = [25.0, 100.0];
    let whole = run_ensemble(&designs, Setup::on(&nominal), &spec, &freqs, &|_, _| {}).unwrap();
    let plan = EnsemblePlan::new(&designs, Setup::on(&nominal), &spec, &freqs).unwrap();
    let mut samples: Vec<_> = (0..6).rev().map(|i| plan.run_sample(i).unwrap()).collect();
    samples.reverse();
    assert!(samples.iter().all(|s| s.len() == 4));
    assert_eq!(plan.assemble(&samples).unwrap(), whole);
    // a run of stage i is stage i's outcome in the whole ensemble
    assert_eq!(samples[3][2], whole.outcomes[2][3]);
    let mut swapped = samples.clone();
    swapped.swap(1, 2);
    for bad in [&samples[..5], &swapped[..]] {
        let e = plan.assemble(bad).unwrap_err().to_string();
        assert!(e.contains("do not belong to this ensemble"), "{e}");
    }
    let e = plan.run_sample(6).unwrap_err().to_string();
    assert!(e.contains("has no stage 6"), "{e}");
}
