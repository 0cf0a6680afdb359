//! Identification: records, frequency-response estimation, rational fitting, Bouc-Wen by
//! differential evolution, model files, and the acceptance figures on the reference stage and
//! on two other stages (different modes, damping, zeros and Bouc-Wen parameters).

use crate::median;
use crate::run_cli;
use nanoservo::analysis::discrete_plant;
use nanoservo::error::{Error, Setting};
use nanoservo::ident::*;
use nanoservo::lti::{C64, Zpk};
use nanoservo::model::{HysteresisFile, ModelFile};
use nanoservo::stage::StageConfig;
use std::f64::consts::PI;

use crate::scratch_file as tmp;

/// Stage B: `data/stages/stage_b.toml` (its header says what it exercises).
fn stage_b() -> StageConfig {
    StageConfig::example("stage_b").expect("shipped example stage")
}

/// Stage C: `data/stages/stage_c.toml` (its header says what it exercises).
fn stage_c() -> StageConfig {
    StageConfig::example("stage_c").expect("shipped example stage")
}

/// Stage D: `data/stages/stage_d.toml`, a 25 kHz loop with a bipolar amplifier and a second
/// mode beside an anti-resonance (the end-to-end tests' own stage).
pub fn stage_d() -> StageConfig {
    StageConfig::example("stage_d").expect("shipped example stage")
}

fn settings(estimator: Estimator) -> LinearSettings {
    LinearSettings {
        poles: Some(10),
        zeros: Some(4),
        fmin_hz: 10.0,
        fmax_hz: 1500.0,
        delay: DelaySpec::Samples(1),
        iterations: DEFAULT_ITERATIONS,
        estimator,
    }
}

/// Relative errors of the sampled model against the exact discrete plant at the nominal
/// hysteresis slope `d - α1` (the minor loop a 0.2 V chirp cycles after preconditioning is
/// centred on `h = 0`, where `dh/du = α1` both ways), on 3000 log-spaced points in 10-1500 Hz.
fn errors_against_truth(stage: &StageConfig, m: &IdentifiedModel) -> (f64, f64) {
    let truth = discrete_plant(stage, stage.hysteresis_slopes().1).unwrap();
    let lin = stage.linearised(stage.hysteresis_slopes().1);
    let n = 3000;
    let (mut sampled, mut continuous) = (vec![], vec![]);
    for i in 0..n {
        let f = 10.0 * 150f64.powf(i as f64 / (n - 1) as f64);
        let t = truth.freq_response_hz(f).unwrap();
        sampled.push((m.sampled_response_hz(f) - t).norm() / t.norm());
        let tc = lin.eval(C64::new(0.0, 2.0 * PI * f)).unwrap();
        continuous.push((m.zpk.freq_response_hz(f) - tc).norm() / tc.norm());
    }
    // the continuous G against the continuous plant agrees with the sampled comparison (the
    // hold's aliases are negligible in band), so either truth gives the same verdict
    let max = |v: &[f64]| v.iter().cloned().fold(0.0, f64::max);
    assert!(
        (median(&sampled) - median(&continuous)).abs() < 2e-3
            && (max(&sampled) - max(&continuous)).abs() < 5e-3,
        "{} {} / {} {}",
        median(&sampled),
        max(&sampled),
        median(&continuous),
        max(&continuous)
    );
    (median(&sampled), max(&sampled))
}

fn check_frf_acceptance(stage: &StageConfig, name: &str) {
    let (rec, faults) = run_chirp(stage, 7, &Chirp::paper()).unwrap();
    assert_eq!(
        faults.adc_clipped + faults.dac_clipped,
        0,
        "{name}: {faults:?}"
    );
    // default options: orders and delay from the data
    let m = identify(&rec, &defaults(), name).unwrap();
    assert_eq!(
        m.fit.estimator,
        Estimator::Fourier,
        "{name}: protocol record is at rest"
    );
    assert_eq!(
        m.delay_samples, stage.timing.computational_delay_samples,
        "{name}: {:?}",
        m.fit.delay_candidates
    );
    assert!(m.zpk.poles().iter().all(|p| p.re < 0.0), "{name}: stable");
    // the virtual stage's own experiment: nothing to warn about
    assert!(m.warnings.is_empty(), "{name}: {:?}", m.warnings);
    let (med, max) = errors_against_truth(stage, &m);
    // acceptance (issue 9): median <= 1 %, max <= 5 %; achieved 0.02-0.15 % / 0.16-1.0 %
    assert!(
        med <= 0.005 && max <= 0.02,
        "{name}: median {med}, max {max}"
    );
}

/// `identify`'s default options (orders and delay found from the data).
fn defaults() -> LinearSettings {
    LinearSettings {
        poles: None,
        zeros: None,
        delay: DelaySpec::Auto { max: 4 },
        ..settings(Estimator::Auto)
    }
}

#[test]
fn reference_stage_frf_matches_the_true_small_signal_plant() {
    check_frf_acceptance(&StageConfig::reference(), "reference");
}

#[test]
fn stage_b_frf_matches_the_true_small_signal_plant() {
    check_frf_acceptance(&stage_b(), "stage B");
}

#[test]
fn stage_c_frf_matches_the_true_small_signal_plant() {
    check_frf_acceptance(&stage_c(), "stage C");
}

#[test]
fn stage_d_frf_matches_the_true_small_signal_plant() {
    check_frf_acceptance(&stage_d(), "stage D");
}

#[test]
fn in_band_modes_and_antiresonance_are_recovered() {
    // stage B's 420 Hz and 1150 Hz modes and 980 Hz anti-resonance, frequency to 0.1 % and
    // damping to 3 % (independent of the FRF error measure above)
    let st = stage_b();
    let (rec, _) = run_chirp(&st, 3, &Chirp::paper()).unwrap();
    let m = identify(&rec, &settings(Estimator::Auto), "B").unwrap();
    let find = |roots: &[C64], f: f64, z: f64| {
        let w = 2.0 * PI * f;
        let best = roots
            .iter()
            .filter(|r| r.im > 0.0)
            .min_by(|a, b| (a.norm() - w).abs().total_cmp(&(b.norm() - w).abs()))
            .unwrap();
        let (fe, ze) = (best.norm() / (2.0 * PI), -best.re / best.norm());
        assert!(
            (fe / f - 1.0).abs() < 1e-3 && (ze / z - 1.0).abs() < 0.03,
            "{f} Hz: got {fe} Hz, zeta {ze} (want {z})"
        );
    };
    find(m.zpk.poles(), 420.0, 0.012);
    find(m.zpk.poles(), 1150.0, 0.02);
    find(m.zpk.zeros(), 980.0, 0.015);
}

/// Median relative error of an estimate against the exact discrete plant, over its bins.
fn median_rel(e: &FrfEstimate, truth: &nanoservo::lti::Discretised) -> f64 {
    let mut r: Vec<f64> = e
        .freq_hz
        .iter()
        .zip(&e.h)
        .map(|(&f, h)| {
            let t = truth.freq_response_hz(f).unwrap();
            (h - t).norm() / t.norm()
        })
        .collect();
    r.sort_by(f64::total_cmp);
    r[r.len() / 2]
}

#[test]
fn whole_record_estimate_of_a_linear_stage_is_exact_and_welch_is_biased_at_the_resonance() {
    // no hysteresis, no noise, 24-bit converters: the whole-record estimate equals the exact
    // discrete plant; Welch's windows cut the swept resonance's ring-down
    // (d lowered to the reference's small-signal slope d - α1, keeping the resonance peak
    // inside the ADC range)
    let st = StageConfig::reference()
        .with("the test's stage", |st| {
            st.hysteresis.d_um_per_v -= st.hysteresis.alpha1_um_per_v;
            st.hysteresis.alpha1_um_per_v = 1e-12;
            st.sensor.noise_rms_nm = 0.0;
            st.dac.bits = 24;
            st.adc.bits = 24;
        })
        .unwrap();
    let (rec, faults) = run_chirp(&st, 1, &Chirp::paper()).unwrap();
    assert_eq!(faults.adc_clipped, 0);
    let truth = discrete_plant(&st, st.hysteresis_slopes().1).unwrap();
    let worst = |e: &FrfEstimate| {
        e.freq_hz
            .iter()
            .zip(&e.h)
            .map(|(&f, h)| {
                let t = truth.freq_response_hz(f).unwrap();
                (h - t).norm() / t.norm()
            })
            .fold(0.0, f64::max)
    };
    let fourier = estimate(&rec, Estimator::Fourier, 10.0, 1500.0, "lin").unwrap();
    let welch = estimate(&rec, Estimator::Welch, 10.0, 1500.0, "lin").unwrap();
    let (ef, ew) = (worst(&fourier), worst(&welch));
    // measured: whole record 9.0e-5 at worst; Welch 1.94 % at worst (the resonance), median
    // 3.4e-4: a wrong cross-spectrum (conjugated: the phase flipped) or window is far off both
    assert!(ef < 1e-4, "whole-record estimate: {ef}");
    assert!(
        (0.017..0.022).contains(&ew),
        "Welch at worst {ew} (measured 1.94 %)"
    );
    let mw = median_rel(&welch, &truth);
    assert!(mw < 4e-4, "Welch median {mw} (measured 3.4e-4)");
    assert!(median_rel(&fourier, &truth) < 3e-5, "whole-record median");
    let low = fourier.coherence.iter().cloned().fold(1.0, f64::min);
    assert!(low > 0.999, "lowest coherence of noise-free data {low}");
}

#[test]
fn vector_fit_recovers_an_exact_rational_model() {
    // exact data of the reference mechanics (10 poles, 4 zeros): the fit reproduces it to
    // rounding and finds the 716 Hz mode and the zero pairs in the data's reach
    let g = StageConfig::reference().mechanics_zpk();
    let f: Vec<f64> = (0..2000).map(|i| 10.0 + i as f64 * 0.745).collect();
    let w: Vec<f64> = f.iter().map(|x| 2.0 * PI * x).collect();
    let h: Vec<C64> = f.iter().map(|&x| g.freq_response_hz(x)).collect();
    let wt: Vec<f64> = h.iter().map(|v| 1.0 / v.norm()).collect();
    let fit = vector_fit(
        &w,
        &h,
        &wt,
        VectorFitSettings {
            poles: 10,
            zeros: 4,
            iterations: 30,
            min_real_part: 0.0,
        },
    )
    .unwrap();
    let z = Zpk::new(fit.zeros.clone(), fit.poles.clone(), fit.gain).unwrap();
    let err = f
        .iter()
        .zip(&h)
        .map(|(&x, v)| (z.freq_response_hz(x) - v).norm() / v.norm())
        .fold(0.0, f64::max);
    assert!(err < 1e-8, "{err}");
    let p716 = g.poles()[0];
    let near = fit
        .poles
        .iter()
        .map(|p| (p - p716).norm() / p716.norm())
        .fold(f64::INFINITY, f64::min);
    assert!(near < 1e-8, "{near}");
}

#[test]
fn vector_fit_enforces_stable_poles_and_the_zero_count() {
    // data of an unstable pair (positive real part): every relocation reflects unstable poles,
    // and the polish keeps them stable, so the model is stable whatever the data
    let unstable = Zpk::new(vec![], Zpk::pair(2.0 * PI * 300.0, -0.05).to_vec(), 3.5e6).unwrap();
    let f: Vec<f64> = (1..400).map(|i| i as f64 * 2.5).collect();
    let w: Vec<f64> = f.iter().map(|x| 2.0 * PI * x).collect();
    let h: Vec<C64> = f.iter().map(|&x| unstable.freq_response_hz(x)).collect();
    let wt = vec![1.0; f.len()];
    for (n, m) in [(2, 0), (4, 1), (5, 3)] {
        let fit = vector_fit(
            &w,
            &h,
            &wt,
            VectorFitSettings {
                poles: n,
                zeros: m,
                iterations: 20,
                min_real_part: 0.0,
            },
        )
        .unwrap();
        assert_eq!((fit.poles.len(), fit.zeros.len()), (n, m));
        assert!(fit.poles.iter().all(|p| p.re < 0.0), "{:?}", fit.poles);
        assert!(Zpk::new(fit.zeros.clone(), fit.poles.clone(), fit.gain).is_ok());
    }
}

fn check_hysteresis_acceptance(stage: &StageConfig, name: &str) {
    let cycle = HysteresisCycle::for_stage(stage);
    let (rec, faults) = run_hysteresis(stage, 5, &cycle).unwrap();
    assert_eq!(faults.adc_clipped + faults.amplifier_saturated, 0, "{name}");
    let m = identify_hysteresis(&rec, HysteresisSettings::with_seed(2), name, &|_| {}).unwrap();
    // the fit reproduces the measured loops
    assert!(
        m.fit.rms_error_pct < 1.0 && m.fit.max_error_pct < 3.0,
        "{name}: {:?}",
        m.fit
    );
    // acceptance: identified and true elements, both virgin at 0 V, ramped to the bias and then
    // driven by the experiment's input, within 1 % RMS and 3 % max of the output range
    let truth = stage_element_in_record_units(stage).unwrap();
    let (rms, max) = element_errors_pct(truth, m.params, &rec.u);
    assert!(
        rms <= 1.0 && max <= 3.0,
        "{name}: element RMS {rms} %, max {max} %"
    );
    // the virtual stage's own experiment: nothing to warn about
    assert!(m.warnings.is_empty(), "{name}: {:?}", m.warnings);
    // the bounded class holds (BoucWenParams::new enforced it)
    let p = m.params;
    assert!(p.alpha1() > 0.0 && p.alpha2() + p.alpha3() > 0.0 && p.alpha2() >= p.alpha3());
}

#[test]
fn reference_stage_bouc_wen_is_identified() {
    check_hysteresis_acceptance(&StageConfig::reference(), "reference");
}

#[test]
fn stage_b_bouc_wen_is_identified() {
    check_hysteresis_acceptance(&stage_b(), "stage B");
}

#[test]
fn stage_c_bouc_wen_is_identified() {
    check_hysteresis_acceptance(&stage_c(), "stage C");
}

#[test]
fn stage_d_bouc_wen_is_identified() {
    check_hysteresis_acceptance(&stage_d(), "stage D");
}

#[test]
fn hysteresis_identification_is_reproducible_for_a_seed() {
    let st = StageConfig::reference();
    let mut cycle = HysteresisCycle::for_stage(&st);
    cycle.period_s = 0.25;
    let (rec, _) = run_hysteresis(&st, 1, &cycle).unwrap();
    let s = HysteresisSettings {
        seed: 4,
        population: 12,
        generations: 15,
    };
    let a = identify_hysteresis(&rec, s, "r", &|_| {}).unwrap();
    let b = identify_hysteresis(&rec, s, "r", &|_| {}).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.fit.evaluations, 12 * 16);
}

#[test]
fn record_round_trips_and_accepts_any_column_order() {
    let text = "# comment\ny,extra,t,u\n1.5,x,0.0,2\n1.25,y,0.0005,3\n\n1.0,z,0.0010,4\n";
    let r = Record::from_csv_str(text, "mine.csv").unwrap();
    assert_eq!(r.u, vec![2.0, 3.0, 4.0]);
    assert_eq!(r.y, vec![1.5, 1.25, 1.0]);
    assert!(
        (r.sample_period_s - 5e-4).abs() < 1e-15,
        "{}",
        r.sample_period_s
    );
    let rec = Record {
        t0_s: 0.0,
        sample_period_s: 1.0 / 20_000.0,
        u: vec![5.0, 5.1, 5.2],
        y: vec![2.7, 2.75, 2.8],
    };
    let p = tmp("round.csv", "");
    rec.write_csv(&p).unwrap();
    let back = Record::from_csv_file(&p).unwrap();
    assert_eq!(
        (back.u.clone(), back.y.clone()),
        (rec.u.clone(), rec.y.clone())
    );
    assert!((back.sample_rate_hz() - 20_000.0).abs() < 1e-6);
}

#[test]
fn record_errors_name_the_file_line_and_column() {
    let cases = [
        ("t,u\n0,1\n", "missing column `y`"),
        ("t,u,y\n0,1,2\n1,abc,2\n", "line 3"),
        ("t,u,y\n0,1,2\n1,2,NaN\n", "not finite"),
        ("t,u,y\n0,1,2\n1,2,inf\n", "line 3"),
        ("t,u,y\n0,1,2\n1,2\n", "2 fields"),
        ("t,u,y\n0,1,2\n1,1,2\n1,1,2\n", "does not increase"),
        ("t,u,y\n0,1,2\n1,1,2\n2.5,1,2\n3,1,2\n", "not uniform"),
        ("t,u,y\n", "at least two"),
    ];
    for (text, needle) in cases {
        let e = Record::from_csv_str(text, "bad.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("bad.csv") && e.contains(needle), "{text:?}: {e}");
    }
    let e = Record::from_csv_file(std::path::Path::new("/nonexistent/rec.csv"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nonexistent/rec.csv"), "{e}");
    let e = Record::from_csv_str("t,u,y\n0,1,2\n1,abc,2\n", "bad.csv").unwrap_err();
    assert!(matches!(e, Error::Record { line: Some(3), .. }), "{e:?}");
}

#[test]
fn a_record_too_short_for_the_band_is_an_error() {
    let st = StageConfig::reference();
    let chirp = Chirp {
        duration_s: 0.5,
        ..Chirp::paper()
    };
    let cmds = chirp.commands(st.operating_point.bias_v, st.timing.sample_rate_hz);
    let (rec, _) = run_open_loop(&st, 1, st.operating_point.bias_v, &[], &cmds).unwrap();
    for est in [Estimator::Auto, Estimator::Welch] {
        let e = identify(&rec, &settings(est), "short.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("short.csv") && e.contains("too short"), "{e}");
    }
    let e = identify(&rec, &settings(Estimator::Fourier), "short.csv")
        .unwrap_err()
        .to_string();
    assert!(e.contains("rest"), "{e}");
}

#[test]
fn bad_orders_and_bands_are_argument_errors() {
    let base = settings(Estimator::Auto);
    for (s, setting) in [
        (
            LinearSettings {
                zeros: Some(10),
                ..base
            },
            Setting::ModelZeros,
        ),
        (
            LinearSettings {
                zeros: Some(11),
                ..base
            },
            Setting::ModelZeros,
        ),
        (
            LinearSettings {
                poles: Some(0),
                zeros: Some(0),
                ..base
            },
            Setting::ModelPoles,
        ),
        (
            LinearSettings {
                fmin_hz: 0.0,
                ..base
            },
            Setting::BandLow,
        ),
        (
            LinearSettings {
                fmax_hz: 10_000.0,
                ..base
            },
            Setting::BandHigh,
        ),
        (
            LinearSettings {
                fmin_hz: 2000.0,
                fmax_hz: 1500.0,
                ..base
            },
            Setting::BandLow,
        ),
    ] {
        let e = check_settings(&s, 20_000.0).unwrap_err();
        assert!(
            matches!(e, Error::Argument { setting: n, .. } if n == setting),
            "{e}"
        );
    }
}

#[test]
fn model_file_round_trips_and_names_bad_fields() {
    let st = StageConfig::reference();
    let (rec, _) = run_chirp(&st, 2, &Chirp::paper()).unwrap();
    let m = identify(&rec, &settings(Estimator::Auto), "rec.csv").unwrap();
    let p = tmp("model.toml", "");
    m.to_file("rec.csv").write(&p).unwrap();
    let back = ModelFile::from_file(&p).unwrap();
    assert_eq!(back.zpk(), m.zpk);
    assert_eq!(back.delay_samples, 1);
    assert_eq!(
        (back.fmin_hz, back.fmax_hz, back.sample_rate_hz),
        (10.0, 1500.0, 20_000.0)
    );
    let text = std::fs::read_to_string(&p).unwrap();
    let missing = text.replace("sample_rate_hz = 20000.0\n", "");
    let e = ModelFile::from_toml_str(&missing, "m.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("m.toml") && e.contains("sample_rate_hz"), "{e}");
    // break one conjugate partner
    let first = *m.zpk.poles().iter().find(|p| p.im > 0.0).unwrap();
    let unpaired = text.replacen(&format!("{}]", first.im), "1.0]", 1);
    assert_ne!(unpaired, text);
    let e = ModelFile::from_toml_str(&unpaired, "m.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("m.toml") && e.contains("poles"), "{e}");
    let bad_band = text.replace("fmax_hz = 1500.0", "fmax_hz = 15000.0");
    let e = ModelFile::from_toml_str(&bad_band, "m.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("fmax_hz") && e.contains("Nyquist"), "{e}");
}

#[test]
fn hysteresis_file_round_trips_and_enforces_the_bounded_class() {
    let st = StageConfig::reference();
    let mut cycle = HysteresisCycle::for_stage(&st);
    cycle.period_s = 0.25;
    let (rec, _) = run_hysteresis(&st, 1, &cycle).unwrap();
    let s = HysteresisSettings {
        seed: 1,
        population: 12,
        generations: 10,
    };
    let m = identify_hysteresis(&rec, s, "h.csv", &|_| {}).unwrap();
    let p = tmp("bw.toml", "");
    m.to_file("h.csv").write(&p).unwrap();
    let back = HysteresisFile::from_file(&p).unwrap();
    assert_eq!(back.params(), m.params);
    assert_eq!(
        (back.offset_v, back.u0_v, back.h0_v),
        (m.offset_v, m.u0_v, m.h0_v)
    );
    let bad = "d = 0.6\nalpha1 = 0.06\nalpha2 = 0.01\nalpha3 = 0.02\noffset_v = 0.0\nu0_v = 5.0\nh0_v = 0.0\n";
    let e = HysteresisFile::from_toml_str(bad, "bw.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("bw.toml") && e.contains("alpha2") && e.contains("alpha3"),
        "{e}"
    );
    let e = HysteresisFile::from_toml_str(&bad.replace("d = 0.6\n", ""), "bw.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("bw.toml") && e.contains("`d`"), "{e}");
}

#[test]
fn cli_chirp_experiment_and_identify_json() {
    let dir = crate::scratch_dir();
    let rec = dir.join("cli_chirp.csv");
    let model = dir.join("cli_model.toml");
    let (rec_s, model_s) = (rec.to_str().unwrap(), model.to_str().unwrap());
    let (code, out, err) = run_cli(&[
        "experiment",
        "chirp",
        "--out",
        rec_s,
        "--duration",
        "4",
        "--sweep",
        "log",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("ADC clipped 0"), "{out}");
    let header = std::fs::read_to_string(&rec).unwrap();
    assert!(header.starts_with("t,u,y\n"));
    let (code, out, err) = run_cli(&[
        "identify", "--data", rec_s, "--poles", "8", "--zeros", "2", "--json", "--out", model_s,
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("exactly one JSON object");
    let roots = |k: &str| -> Vec<C64> {
        v[k].as_array()
            .unwrap()
            .iter()
            .map(|r| C64::new(r[0].as_f64().unwrap(), r[1].as_f64().unwrap()))
            .collect()
    };
    let (poles, zeros) = (roots("poles"), roots("zeros"));
    assert_eq!((poles.len(), zeros.len()), (8, 2), "every root listed");
    let gain = v["gain"].as_f64().unwrap();
    let from_json = Zpk::new(zeros, poles, gain).expect("conjugates listed");
    for k in ["median_rel_error", "max_rel_error"] {
        let e = v[k].as_f64().unwrap();
        assert!(e.is_finite() && e < 0.05, "{k} = {e}");
    }
    assert_eq!(v["bands"].as_array().unwrap().len(), 4);
    assert_eq!(v["delay_samples"], 1);
    // the file holds the same model, and it matches the true plant
    // (to the last bit but one: serde_json's default float parser is not correctly rounded)
    let file = ModelFile::from_file(&model).unwrap().zpk();
    let close = |a: &[C64], b: &[C64]| {
        a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(x, y)| (x - y).norm() <= 1e-14 * x.norm())
    };
    assert!(close(file.poles(), from_json.poles()) && close(file.zeros(), from_json.zeros()));
    assert!((file.gain() / from_json.gain() - 1.0).abs() < 1e-14);
    let st = StageConfig::reference();
    let truth = discrete_plant(&st, st.hysteresis_slopes().1).unwrap();
    for f in [10.0, 100.0, 716.0, 1500.0] {
        let t = truth.freq_response_hz(f).unwrap();
        let m = from_json.freq_response_hz(f) * sampling_factor(f, 20_000.0, 1);
        assert!((m - t).norm() / t.norm() < 0.03, "{f} Hz");
    }
}

#[test]
fn cli_identify_rejects_bad_arguments_clearly() {
    let rec = tmp(
        "cli_small.csv",
        "t,u,y\n0,5,1\n0.00005,5.1,1.1\n0.0001,5.2,1.05\n",
    );
    let r = rec.to_str().unwrap();
    let no_y = tmp("cli_no_y.csv", "t,u,x\n0,5,1\n0.00005,5,1\n");
    for (args, needle) in [
        (vec!["--poles", "10", "--zeros", "10"], "--zeros"),
        (
            vec!["--poles", "4", "--zeros", "2", "--fmax", "20000"],
            "--fmax",
        ),
        (
            vec!["--poles", "4", "--zeros", "2", "--fmin", "2000"],
            "--fmin",
        ),
        (
            vec!["--poles", "4", "--zeros", "2", "--fmin", "-1"],
            "--fmin",
        ),
        (
            vec!["--poles", "4", "--zeros", "2", "--delay-samples", "x"],
            "--delay-samples",
        ),
        (vec!["--poles", "4", "--zeros", "2"], "too short"),
    ] {
        let mut a = vec!["identify", "--data", r];
        a.extend(args.iter());
        let (code, out, err) = run_cli(&a);
        assert_eq!(code, 1, "{a:?}: {err}");
        assert!(err.contains(needle) && out.is_empty(), "{a:?}: {err}");
        assert!(!err.contains("panicked") && !err.contains("NaN"), "{err}");
    }
    for (path, needle) in [
        ("/nonexistent/rec.csv", "/nonexistent/rec.csv"),
        (no_y.to_str().unwrap(), "missing column `y`"),
    ] {
        let (code, _, err) = run_cli(&["identify", "--data", path, "--poles", "4", "--zeros", "2"]);
        assert_eq!(code, 1);
        assert!(err.contains(needle), "{err}");
        let (code, _, err) = run_cli(&["identify-hysteresis", "--data", path]);
        assert_eq!(code, 1);
        assert!(err.contains(needle), "{err}");
    }
    for (args, needle) in [
        (vec!["--fmax", "15000"], "--fmax"),
        (vec!["--amplitude", "6"], "--amplitude"),
        (vec!["--duration", "0"], "--duration"),
    ] {
        let never = crate::scratch_dir().join("never_chirp.csv");
        let never = never.to_str().unwrap();
        let mut a = vec!["experiment", "chirp", "--out", never];
        a.extend(args.iter());
        let (code, _, err) = run_cli(&a);
        assert_eq!(code, 1, "{a:?}");
        assert!(err.contains(needle), "{a:?}: {err}");
        assert!(
            !std::path::Path::new(never).exists(),
            "{a:?} wrote a record"
        );
    }
}

#[test]
fn cli_hysteresis_experiment_and_identification() {
    let dir = crate::scratch_dir();
    let rec = dir.join("cli_hyst.csv");
    let bw = dir.join("cli_bw.toml");
    let (code, out, err) = run_cli(&[
        "experiment",
        "hysteresis",
        "--out",
        rec.to_str().unwrap(),
        "--period",
        "0.25",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("0.500-9.500 V"), "{out}");
    let (code, out, err) = run_cli(&[
        "identify-hysteresis",
        "--data",
        rec.to_str().unwrap(),
        "--json",
        "--out",
        bw.to_str().unwrap(),
        "--seed",
        "3",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.is_empty(), "no progress bar off a terminal: {err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("exactly one JSON object");
    for k in [
        "d",
        "alpha1",
        "alpha2",
        "alpha3",
        "rms_error_pct",
        "max_error_pct",
    ] {
        assert!(v[k].as_f64().unwrap().is_finite(), "{k}");
    }
    assert!(v["rms_error_pct"].as_f64().unwrap() < 1.0);
    assert!(v["max_error_pct"].as_f64().unwrap() < 3.0);
    let file = HysteresisFile::from_file(&bw).unwrap();
    assert_eq!(file.params().d(), v["d"].as_f64().unwrap());
    let truth = stage_element_in_record_units(&StageConfig::reference()).unwrap();
    assert!((file.params().d() / truth.d() - 1.0).abs() < 0.03);
}

#[test]
fn preconditioned_chirp_cycles_a_minor_loop_centred_on_zero() {
    // Why the truth is the nominal slope d - α1: after the unrecorded sweep the hysteresis
    // state stays near h = 0 during the recorded one, where dh/du = α1 - α2 σ h - α3 |h| ≈ α1
    // in both directions; straight after settling it sits on the virgin curve, a third of the
    // way to its bound, where the up and down slopes differ.
    let st = StageConfig::reference();
    let p = st.bouc_wen_params().unwrap();
    let bias = st.operating_point.bias_v;
    let sweep = Chirp::paper().commands(bias, st.timing.sample_rate_hz);
    let mut vs = nanoservo::stage::VirtualStage::new(&st, 1).unwrap();
    vs.settle(bias);
    let virgin = vs.hysteresis_state() / p.h_bound();
    assert!(virgin > 0.3, "{virgin}");
    for &u in &sweep {
        vs.step(u);
    }
    let mut worst: f64 = 0.0;
    for &u in &sweep {
        vs.step(u);
        worst = worst.max(vs.hysteresis_state().abs());
    }
    assert!(
        worst < 0.03 * p.h_bound(),
        "{} of the bound",
        worst / p.h_bound()
    );
    let nominal = p.d() - p.alpha1();
    for sigma in [1.0, -1.0] {
        for h in [worst, -worst] {
            let slope = p.d() - p.slope(h, sigma);
            assert!((slope / nominal - 1.0).abs() < 5e-3, "{slope} vs {nominal}");
        }
    }
}

#[test]
fn near_cancelling_pole_zero_pairs_are_reported() {
    let mut poles = Zpk::pair(2.0 * PI * 700.0, 0.01).to_vec();
    poles.extend(Zpk::pair(2.0 * PI * 40.0, 0.02));
    let mut zeros = Zpk::pair(2.0 * PI * 40.0 * (1.0 + 1e-4), 0.02).to_vec();
    zeros.push(C64::new(-5000.0, 0.0));
    poles.push(C64::new(-3000.0, 0.0));
    let z = Zpk::new(zeros, poles, 1e9).unwrap();
    let c = cancelling_pairs(&z);
    assert_eq!(c.len(), 1, "{c:?}");
    assert!(
        (c[0].freq_hz - 40.0).abs() < 0.01 && c[0].effect < 0.01,
        "{c:?}"
    );
}

#[test]
fn the_delay_is_found_from_the_data_by_default() {
    // A high-order G can trade samples of delay against its own lag; the simplest structure
    // that fits cannot, so the default (orders and delay from the data) finds the record's
    // delay, and told it, G is the continuous plant either way.
    for true_delay in [0, 2] {
        let st = StageConfig::reference()
            .with("the test's stage", |st| {
                st.timing.computational_delay_samples = true_delay;
            })
            .unwrap();
        let (rec, _) = run_chirp(&st, 4, &Chirp::paper()).unwrap();
        let m = identify(&rec, &defaults(), "delay").unwrap();
        assert_eq!(m.fit.delay_candidates.len(), 5);
        assert_eq!(m.delay_samples, true_delay, "{:?}", m.fit.delay_candidates);
        let (med, max) = errors_against_truth(&st, &m);
        assert!(
            med <= 0.005 && max <= 0.02,
            "delay {true_delay}: {med} {max}"
        );
        // with the paper's fixed delay of 1 the record with none is fitted far worse (a
        // rational G cannot lead by a sample)
        if true_delay == 0 {
            let fixed = identify(&rec, &settings(Estimator::Auto), "delay").unwrap();
            let (_, max1) = errors_against_truth_sampled(&st, &fixed);
            assert!(max1 > 5.0 * max, "fixed delay 1: max {max1} vs {max}");
        }
    }
}

/// Arrays make the record their CSV makes, with the same checks, errors naming array and index.
#[test]
fn arrays_make_the_record_their_csv_makes() {
    let text = "t,u,y\n0,0.5,1\n0.0001,0.75,1.5\n0.0002,1,2\n";
    let csv = Record::from_csv_str(text, "r.csv").unwrap();
    let t = [0.0, 1e-4, 2e-4];
    let arrays = Record::from_samples(&t, &[0.5, 0.75, 1.0], &[1.0, 1.5, 2.0], "arrays").unwrap();
    assert_eq!(arrays, csv);
    type Case<'a> = (&'a [f64], &'a [f64], &'a [f64], &'a str);
    let cases: [Case; 6] = [
        (&t, &[0.0; 3], &[0.0; 2], "t has 3, u 3, y 2 samples"),
        (
            &t,
            &[0.0, f64::NAN, 0.0],
            &[0.0; 3],
            "u[1] = NaN is not finite",
        ),
        (
            &[0.0, 1e-4, 1e-4],
            &[0.0; 3],
            &[0.0; 3],
            "t[2]: time 0.0001 does not increase",
        ),
        (
            &[0.0, 1.4e-4, 2e-4],
            &[0.0; 3],
            &[0.0; 3],
            "t[1]: sampling is not uniform",
        ),
        (
            &[0.0, 0.25, 0.5],
            &[0.0; 3],
            &[0.0; 3],
            "sample rate of 4.000 Hz",
        ),
        (
            &[0.0],
            &[0.0],
            &[0.0],
            "1 samples: a record needs at least two",
        ),
    ];
    for (t, u, y, needle) in cases {
        let e = Record::from_samples(t, u, y, "arrays").unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("arrays: ") && msg.contains(needle), "{msg}");
        assert!(matches!(e, Error::Record { line: None, .. }));
    }
}

/// Sampled-model errors only (a model with the wrong delay has a `G` that is not the plant).
fn errors_against_truth_sampled(stage: &StageConfig, m: &IdentifiedModel) -> (f64, f64) {
    let truth = discrete_plant(stage, stage.hysteresis_slopes().1).unwrap();
    let e: Vec<f64> = (0..2000)
        .map(|i| {
            let f = 10.0 * 150f64.powf(i as f64 / 1999.0);
            let t = truth.freq_response_hz(f).unwrap();
            (m.sampled_response_hz(f) - t).norm() / t.norm()
        })
        .collect();
    (median(&e), e.iter().cloned().fold(0.0, f64::max))
}

/// `sum_i x_i e^{-j 2 pi k i / n}`, by direct summation.
fn dft_bin(x: &[f64], k: usize) -> C64 {
    let n = x.len() as f64;
    x.iter()
        .enumerate()
        .map(|(i, &v)| v * C64::from_polar(1.0, -2.0 * PI * (k * i) as f64 / n))
        .sum()
}

/// The whole-record estimate's smoothed `H` is the local linear least-squares fit
/// `Y_j ≈ (a + b (j - k)) U_j` over `DANIELL_HALF_WIDTH` bins either side, taken at bin `k`:
/// checked against that fit solved here another way (the slope orthogonalised against the
/// `|U_j|²`-weighted mean, not the normal equations) on DFTs summed here directly. The command
/// is white noise, so the weights are far from symmetric about any bin, and the output a
/// resonance (400 Hz, ζ = 0.02) whose `H` turns fast across the window.
#[test]
fn the_smoothed_estimate_is_the_local_linear_fit() {
    let (fs, n) = (10_000.0, 8192);
    // at rest over the first 1000 and last 2000 samples (the resonance rings down by e^-10)
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut u = vec![0.0; n];
    for v in &mut u[1000..n - 2000] {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        *v = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
    }
    let (r, th) = ((-0.02 * 2.0 * PI * 400.0 / fs).exp(), 2.0 * PI * 400.0 / fs);
    let mut y = vec![0.0; n];
    for i in 2..n {
        y[i] = u[i - 1] + 2.0 * r * th.cos() * y[i - 1] - r * r * y[i - 2];
    }
    let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
    let rec = Record::from_samples(&t, &u, &y, "white").unwrap();
    let est = estimate(&rec, Estimator::Fourier, 20.0, 1000.0, "white").unwrap();
    let df = fs / n as f64;
    let w = DANIELL_HALF_WIDTH;
    // the estimator removes the output's drift below the band first (`output_drift`)
    let drift = output_drift(&rec, 20.0);
    let y: Vec<f64> = y.iter().zip(&drift).map(|(y, d)| y - d).collect();
    let (mut raw, mut worst, mut slope_effect) = (0.0f64, 0.0f64, 0.0f64);
    for (i, &f) in est.freq_hz.iter().enumerate().step_by(5) {
        let k = (f / df).round() as usize;
        if !(100.0..=800.0).contains(&f) {
            continue;
        }
        let (uf, yf): (Vec<C64>, Vec<C64>) = (k - w..=k + w)
            .map(|j| (dft_bin(&u, j), dft_bin(&y, j)))
            .unzip();
        let wt: Vec<f64> = uf.iter().map(|u| u.norm_sqr()).collect();
        let g: Vec<C64> = yf.iter().zip(&uf).map(|(y, u)| y / u).collect();
        let x: Vec<f64> = (0..=2 * w).map(|j| j as f64 - w as f64).collect();
        let sw: f64 = wt.iter().sum();
        let xbar = wt.iter().zip(&x).map(|(w, x)| w * x).sum::<f64>() / sw;
        let c0 = wt.iter().zip(&g).map(|(w, g)| g * *w).sum::<C64>() / sw;
        let (num, den) = wt
            .iter()
            .zip(&x)
            .zip(&g)
            .fold((C64::new(0.0, 0.0), 0.0), |(n, d), ((w, x), g)| {
                (n + g * (w * (x - xbar)), d + w * (x - xbar).powi(2))
            });
        let a = c0 - num / den * xbar;
        raw = raw.max((est.h[i] - g[w]).norm() / g[w].norm());
        worst = worst.max((est.h_smooth[i] - a).norm() / a.norm());
        slope_effect = slope_effect.max((c0 - a).norm() / a.norm());
    }
    // measured: raw H 7.5e-13, smoothed 2.3e-13 at worst; the slope term moves `a` by up to
    // 21 % of |a| (a plain weighted average is that far off)
    assert!(raw < 3e-12, "raw H against Y_k/U_k: {raw:e}");
    assert!(
        worst < 1e-12,
        "smoothed H against the local linear fit: {worst:e}"
    );
    assert!(
        slope_effect > 0.1,
        "the slope term matters here: {slope_effect}"
    );
}
