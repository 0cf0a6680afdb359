//! Your own stage, end to end (issue 9), on stage D (`data/stages/stage_d.toml`: 25 kHz loop,
//! bipolar amplifier, a second mode beside an anti-resonance; unlike the reference, B and C):
//! lab-format records identified with default options, identification that says when it
//! cannot be trusted, the digital twin, and designing from what was given.

use crate::ident::stage_d;
use crate::median;
use crate::{run_cli, scratch_dir};
use nanoservo::analysis::discrete_plant;
use nanoservo::control::{ControllerKind, DesignSource, LoopBuilder, Params, SensingMode, smc};
use nanoservo::error::Error;
use nanoservo::ident::*;
use nanoservo::lti::{C64, Zpk};
use nanoservo::model::{HysteresisFile, ModelFile};
use nanoservo::sim::RunSpec;
use nanoservo::stage::StageConfig;
use nanoservo::stage::twin::{self, Datasheet};
use std::path::PathBuf;

fn defaults() -> LinearSettings {
    LinearSettings {
        poles: None,
        zeros: None,
        fmin_hz: 10.0,
        fmax_hz: 1500.0,
        delay: DelaySpec::Auto { max: 4 },
        iterations: DEFAULT_ITERATIONS,
        estimator: Estimator::Auto,
    }
}

/// Median and max relative error of a sampled model (`G`, delay) against the true discrete
/// plant on 2000 log-spaced points of the chirp band.
fn sampled_errors(stage: &StageConfig, g: &Zpk, delay: u32) -> (f64, f64) {
    let truth = discrete_plant(stage, stage.hysteresis_slopes().1).unwrap();
    let fs = stage.timing.sample_rate_hz;
    let e: Vec<f64> = (0..2000)
        .map(|i| {
            let f = 10.0 * 150f64.powf(i as f64 / 1999.0);
            let t = truth.freq_response_hz(f).unwrap();
            (g.freq_response_hz(f) * sampling_factor(f, fs, delay) - t).norm() / t.norm()
        })
        .collect();
    (median(&e), e.iter().cloned().fold(0.0, f64::max))
}

/// `rec` as a LabVIEW-style tab file: a preamble, `Time (ms)`, command and sensor in mV.
fn lab_file(rec: &Record, name: &str) -> PathBuf {
    let mut s = String::from(
        "LabVIEW Measurement\t\r\nWriter_Version\t2\r\n***End_of_Header***\t\r\n% stage D\r\n\
         Time (ms)\tDrive\tGap sensor\r\n",
    );
    for k in 0..rec.len() {
        s.push_str(&format!(
            "{:.5}\t{:.6}\t{:.4}\r\n",
            k as f64 * rec.sample_period_s * 1e3,
            rec.u[k] * 1e3,
            rec.y[k] * 1e3
        ));
    }
    crate::scratch_file(name, &s)
}

/// The record's rests and sweep straight after settling (no preconditioning sweep).
fn unconditioned_chirp(st: &StageConfig, seed: u64) -> Record {
    let fs = st.timing.sample_rate_hz;
    let bias = st.operating_point.bias_v;
    let lead = vec![bias; (LEAD_IN_S * fs) as usize];
    let rest = vec![bias; (rest_duration_s(st) * fs) as usize];
    let cmds: Vec<f64> = lead
        .iter()
        .chain(&Chirp::paper().commands(bias, fs))
        .chain(&rest)
        .copied()
        .collect();
    run_open_loop(st, seed, bias, &[], &cmds).unwrap().0
}

fn json(out: &str) -> serde_json::Value {
    serde_json::from_str(out.trim()).expect("exactly one JSON object")
}

fn roots(v: &serde_json::Value) -> Vec<C64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| C64::new(r[0].as_f64().unwrap(), r[1].as_f64().unwrap()))
        .collect()
}

#[test]
fn lab_records_of_an_unseen_stage_identify_with_default_options() {
    // acceptance: tabs, other column names, ms and mV with the scale flags, zero and one
    // sample of record delay; the whole response (G and delay) within median 1 %, max 5 %
    for delay in [0, 1] {
        let st = stage_d()
            .with("the test's stage", |st| {
                st.timing.computational_delay_samples = delay;
            })
            .unwrap();
        let (rec, _) = run_chirp(&st, 11, &Chirp::paper()).unwrap();
        let file = lab_file(&rec, &format!("own_lab_d{delay}.lvm"));
        let (code, out, err) = run_cli(&[
            "identify",
            "--data",
            file.to_str().unwrap(),
            "--columns",
            "Time (ms),Drive,Gap sensor",
            "--time-scale",
            "0.001",
            "--u-scale",
            "0.001",
            "--y-scale",
            "0.001",
            "--json",
        ]);
        assert_eq!(code, 0, "{err}");
        let v = json(&out);
        assert_eq!(v["delay_samples"], delay, "{}", v["delay_candidates"]);
        assert_eq!(v["sample_rate_hz"], 25_000.0);
        assert_eq!(
            v["warnings"].as_array().unwrap().len(),
            0,
            "{}",
            v["warnings"]
        );
        let g = Zpk::new(
            roots(&v["zeros"]),
            roots(&v["poles"]),
            v["gain"].as_f64().unwrap(),
        )
        .unwrap();
        let (med, max) = sampled_errors(&st, &g, delay);
        // measured 0.04 % / 0.8 %
        assert!(med <= 0.005 && max <= 0.02, "delay {delay}: {med} {max}");
    }
}

#[test]
fn an_unconditioned_hysteretic_chirp_is_identified_and_its_drift_named() {
    // acceptance: no preconditioning sweep, default options: median <= 2 %, max <= 10 %
    // (measured: D 0.05 % / 1.1 %, C with its strong asymmetric loop 0.11 % / 0.8 %; without
    // removing and discounting the drift the whole-record estimate was 12-15 % / 130-165 %)
    for (name, st) in [
        ("D", stage_d()),
        ("C", StageConfig::example("stage_c").unwrap()),
    ] {
        let rec = unconditioned_chirp(&st, 7);
        let m = identify(&rec, &defaults(), name).unwrap();
        assert_eq!(m.fit.estimator, Estimator::Fourier);
        let (med, max) = sampled_errors(&st, &m.zpk, m.delay_samples);
        assert!(med <= 0.005 && max <= 0.03, "{name}: {med} {max}");
        assert!(
            m.warnings.iter().any(|w| w.starts_with("drift:")),
            "{name}: {:?}",
            m.warnings
        );
    }
}

#[test]
fn too_little_excitation_is_named_or_refused() {
    let st = StageConfig::reference();
    let weak = |amplitude_v: f64| {
        let chirp = Chirp {
            amplitude_v,
            ..Chirp::paper()
        };
        run_chirp(&st, 3, &chirp).unwrap().0
    };
    // a few codes of the ADC: warnings naming the excitation and the SNR
    let m = identify(&weak(0.001), &defaults(), "weak").unwrap();
    for needle in ["excitation: the output's response is", "SNR"] {
        assert!(
            m.warnings.iter().any(|w| w.contains(needle)),
            "{needle}: {:?}",
            m.warnings
        );
    }
    // below a code: unusable, with what to record instead
    let e = identify(&weak(0.00005), &defaults(), "weaker").unwrap_err();
    match e {
        Error::Unusable {
            reasons, advice, ..
        } => {
            assert!(
                reasons.iter().any(|r| r.starts_with("excitation:")),
                "{reasons:?}"
            );
            assert!(advice.contains("larger excitation amplitude"), "{advice}");
        }
        other => panic!("{other}"),
    }
}

#[test]
fn resonance_peaks_clipped_at_the_adc_are_named() {
    // the 716 Hz peak reaches 9.8 V: an ADC range to 8.8 V clips it for a few hundred samples
    let st = StageConfig::reference()
        .with("the test's stage", |st| {
            st.adc.max_v = 8.8;
        })
        .unwrap();
    let (rec, faults) = run_chirp(&st, 1, &Chirp::paper()).unwrap();
    let share = faults.adc_clipped as f64 / rec.len() as f64;
    assert!(faults.adc_clipped > 0 && share < 0.01, "{faults:?}");
    let m = identify(&rec, &defaults(), "clipped").unwrap();
    assert!(
        m.warnings
            .iter()
            .any(|w| w.starts_with("clipping:") && w.contains("ADC")),
        "{:?}",
        m.warnings
    );
    // the unclipped record has none (tests/ident.rs), and neither has its command
    assert!(!m.warnings.iter().any(|w| w.contains("DAC")));
}

#[test]
fn a_high_order_request_the_data_do_not_support_is_flagged() {
    let st = StageConfig::reference();
    let (rec, _) = run_chirp(&st, 2, &Chirp::paper()).unwrap();
    let s = LinearSettings {
        poles: Some(18),
        zeros: Some(2),
        ..defaults()
    };
    let m = identify(&rec, &s, "high").unwrap();
    assert_eq!((m.zpk.poles().len(), m.zpk.zeros().len()), (18, 2));
    assert!(
        m.warnings.iter().any(|w| w.starts_with("order:")
            && w.contains("18 poles and 2 zeros were asked for")
            && w.contains("the data support 4 poles and 0 zeros")),
        "{:?}",
        m.warnings
    );
    assert!(m.warnings.iter().any(|w| w.starts_with("poles:")));
    // with the orders left to the data: 4 poles, and nothing to warn about
    let auto = identify(&rec, &defaults(), "auto").unwrap();
    assert_eq!((auto.zpk.poles().len(), auto.zpk.zeros().len()), (4, 0));
    assert!(auto.warnings.is_empty(), "{:?}", auto.warnings);
}

#[test]
fn a_twin_of_a_stage_s_own_chain_is_that_stage() {
    // the exact small-signal chain and element of stage D, through `stage build`'s datasheet
    // split: the twin's chain and element are D's to rounding
    let st = stage_d();
    let model = ModelFile::of_stage(&st);
    let element = HysteresisFile::of_stage(&st).unwrap();
    let ds = Datasheet {
        amp_gain_v_per_v: Some(15.0),
        amp_range_v: Some((-30.0, 150.0)),
        sensor_v_per_um: Some(0.1),
        sensor_noise_nm: Some(1.5),
        ..Datasheet::default()
    };
    let t = twin::build(&model, "d.toml", &element, "d_bw.toml", &ds).unwrap();
    let tw = &t.stage;
    let (a, b) = (
        st.chain_zpk(st.hysteresis_slopes().1),
        tw.chain_zpk(tw.hysteresis_slopes().1),
    );
    for f in [1.0, 100.0, 560.0, 1500.0, 5200.0, 12_000.0] {
        let (x, y) = (a.freq_response_hz(f), b.freq_response_hz(f));
        assert!((x - y).norm() <= 1e-9 * x.norm(), "{f} Hz: {x} vs {y}");
    }
    let (p, q) = (st.bouc_wen_params().unwrap(), tw.bouc_wen_params().unwrap());
    // (the twin keeps the static gain in d: D's mechanics gain 0.8 moves into it)
    assert!((q.d() / (p.d() * st.mechanics.dc_gain) - 1.0).abs() < 1e-12);
    assert!((q.alpha2() / p.alpha2() - 1.0).abs() < 1e-12);
    assert_eq!(tw.timing.sample_rate_hz, 25_000.0);
    assert_eq!(tw.operating_point.bias_v, st.operating_point.bias_v);
    assert!(t.warnings.is_empty(), "{:?}", t.warnings);
    // every value says where it came from
    for needle in [
        "gain_v_per_v = 15.0  # datasheet (given)",
        "bits = 16  # default: the reference stage's",
        "computational_delay_samples = 1  # d.toml: the record's delay",
        "bias_v = 4.0  # d_bw.toml: the hysteresis record's first input",
        "bandwidth_hz = inf  # no lag of its own",
    ] {
        assert!(t.toml.contains(needle), "{needle}\n{}", t.toml);
    }
    // and the file loads back as the same stage
    assert_eq!(&StageConfig::from_toml_str(&t.toml, "twin").unwrap(), tw);
}

#[test]
fn a_twin_from_identified_records_carries_tuned_controllers_to_the_true_stage() {
    // acceptance: stage build from identified records; PID and the proposed controller tuned
    // on the twin hold on the true stage with a MAX within 25 % of the twin's prediction
    let dir = scratch_dir();
    let path = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let d_file = crate::scratch_file(
        "own_stage_d.toml",
        nanoservo::stage::EXAMPLE_STAGES_TOML
            .iter()
            .find(|(n, _)| *n == "stage_d")
            .unwrap()
            .1,
    );
    let d = d_file.to_str().unwrap();
    let cli = |args: &[&str]| {
        let (code, out, err) = run_cli(args);
        assert_eq!(code, 0, "{args:?}: {err}");
        out
    };
    cli(&[
        "experiment",
        "chirp",
        "--stage",
        d,
        "--out",
        &path("own_c.csv"),
    ]);
    cli(&[
        "experiment",
        "hysteresis",
        "--stage",
        d,
        "--out",
        &path("own_h.csv"),
    ]);
    let m = json(&cli(&[
        "identify",
        "--data",
        &path("own_c.csv"),
        "--json",
        "--out",
        &path("own_m.toml"),
    ]));
    assert_eq!(
        m["warnings"].as_array().unwrap().len(),
        0,
        "{}",
        m["warnings"]
    );
    let h = json(&cli(&[
        "identify-hysteresis",
        "--data",
        &path("own_h.csv"),
        "--json",
        "--out",
        &path("own_bw.toml"),
    ]));
    assert_eq!(
        h["warnings"].as_array().unwrap().len(),
        0,
        "{}",
        h["warnings"]
    );
    let built = cli(&[
        "stage",
        "build",
        "--model",
        &path("own_m.toml"),
        "--hysteresis",
        &path("own_bw.toml"),
        "--out",
        &path("own_twin.toml"),
        "--amp-gain",
        "15",
        "--amp-range",
        "-30,150",
        "--sensor-v-per-um",
        "0.1",
    ]);
    assert!(built.contains("checks      no warning"), "{built}");
    for c in ["pid", "fotsmc"] {
        let t = json(&cli(&[
            "tune",
            "--stage",
            &path("own_twin.toml"),
            "--controller",
            c,
            "--budget",
            "60",
            "--json",
            "--out",
            &path(&format!("own_{c}.toml")),
        ]));
        let predicted = t["tuned"]["cells"][0][2].as_f64().unwrap();
        assert!(
            t["start_scaling"]["scaled_from_reference"]
                .as_bool()
                .unwrap()
        );
        let r = json(&cli(&[
            "track",
            "--stage",
            d,
            "--design-from",
            &path("own_twin.toml"),
            "--params",
            &path(&format!("own_{c}.toml")),
            "--controller",
            c,
            "--freq",
            "50",
            "--json",
        ]));
        let actual = r["max_pct"].as_f64().unwrap();
        assert!(
            (actual / predicted - 1.0).abs() <= 0.25,
            "{c}: true {actual} % vs twin {predicted} %"
        );
        assert_eq!(r["design_from"], path("own_twin.toml"));
    }
}

#[test]
fn the_design_uses_the_given_model_s_gain_delay_and_zeros() {
    let st = StageConfig::reference();
    let p = Params::paper();
    let summary = |source: &DesignSource| {
        LoopBuilder::new(ControllerKind::Fotsmc, &p, &st)
            .design_source(source)
            .build()
            .unwrap()
            .design
            .unwrap()
    };
    let own = summary(&DesignSource::default());
    // the stage's own chain as an identified model gives the stage's design
    let exact = ModelFile::of_stage(&st);
    let same = summary(&DesignSource {
        model: Some(exact.clone()),
        hysteresis: None,
    });
    assert!((same.static_gain_m_per_v / own.static_gain_m_per_v - 1.0).abs() < 1e-9);
    assert_eq!(same.delay_samples, 1);
    // three times the gain and two samples of delay: the design says so
    let mut hot = exact.clone();
    hot.gain *= 3.0;
    hot.delay_samples = 2;
    let d = summary(&DesignSource {
        model: Some(hot),
        hysteresis: None,
    });
    assert!((d.static_gain_m_per_v / own.static_gain_m_per_v - 3.0).abs() < 1e-9);
    assert_eq!(d.delay_samples, 2);
    // the reference's order-2 design has no zero (its zeros sit beside the 4.5 and 7 kHz
    // modes); stage D's order-4 design (560 and 1800 Hz) keeps the 1.5 kHz anti-resonance
    // between them, and 1/B runs
    assert!(own.zeros.is_empty());
    let mut p4 = Params::paper();
    p4.smc.measured_order = 4;
    let plan = smc::plan(&p4, &stage_d(), SensingMode::Measured).unwrap();
    assert_eq!(plan.summary.zeros.len(), 2);
    let z = plan.summary.zeros[0];
    let f = (z[0] * z[0] + z[1] * z[1]).sqrt() / (2.0 * std::f64::consts::PI);
    assert!((f / 1500.0 - 1.0).abs() < 1e-9, "{f}");
    assert_eq!(plan.core.design().inverse_b_sections().len(), 1);
}

#[test]
fn track_json_says_what_the_design_used_and_where_from() {
    let b = StageConfig::example("stage_b").unwrap();
    let file = crate::scratch_file(
        "own_b.toml",
        nanoservo::stage::EXAMPLE_STAGES_TOML
            .iter()
            .find(|(n, _)| *n == "stage_b")
            .unwrap()
            .1,
    );
    let (code, out, err) = run_cli(&[
        "track",
        "--controller",
        "fotsmc",
        "--freq",
        "50",
        "--json",
        "--stage",
        file.to_str().unwrap(),
        "--design-from",
        file.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let v = json(&out);
    assert_eq!(v["design_from"], file.to_str().unwrap());
    assert_eq!(v["stage"], file.to_str().unwrap());
    let dm = &v["design_model"];
    let poles = roots(&dm["poles"]);
    let f1 = poles[0].norm() / (2.0 * std::f64::consts::PI);
    assert!(
        (f1 / b.mechanics.modes[0].freq_hz - 1.0).abs() < 1e-9,
        "{f1}"
    );
    assert_eq!(dm["zeros"].as_array().unwrap().len(), 0);
    assert_eq!(dm["delay_samples"], 1);
    assert!(dm["static_gain_m_per_v"].as_f64().unwrap() > 0.0);
    assert!(v["start"]["scaled_from_reference"].as_bool().unwrap());
}

#[test]
fn other_stages_start_from_loops_that_hold() {
    // the paper's gains scaled (and backed off) for B and D hold at Table 1's frequencies
    for name in ["stage_b", "stage_d"] {
        let st = StageConfig::example(name).unwrap();
        let s = nanoservo::tune::starting_params(&Params::paper(), &st).unwrap();
        assert!(s.scale.first_mode_ratio < 1.0 && s.scale.gain_ratio < 1.0);
        for k in ControllerKind::ALL {
            let lp = LoopBuilder::new(k, &s.params, &st).build().unwrap();
            for f in [25.0, 50.0, 100.0] {
                let r = lp.run(&RunSpec::triangle(&s.params.reference, f));
                assert!(r.is_ok(), "{name} {k:?} {f} Hz: {r:?} ({:?})", s.notes);
            }
        }
    }
    // the reference keeps the paper's
    let r = nanoservo::tune::starting_params(&Params::paper(), &StageConfig::reference()).unwrap();
    assert_eq!(r.params, Params::paper());
    assert!(r.notes.is_empty());
}

#[test]
fn table1_reports_loops_that_do_not_hold_as_such() {
    // the paper's printed gains on stage B: the sliding-mode loops do not hold
    let file = crate::scratch_file(
        "own_b_table.toml",
        nanoservo::stage::EXAMPLE_STAGES_TOML
            .iter()
            .find(|(n, _)| *n == "stage_b")
            .unwrap()
            .1,
    );
    let printed = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../nanoservo/data/default_parameters.toml"
    );
    let (code, out, err) = run_cli(&[
        "table1",
        "--stage",
        file.to_str().unwrap(),
        "--params",
        printed,
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = json(&out);
    let bad: Vec<&serde_json::Value> = doc["cells"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["diverged"].is_string())
        .collect();
    assert!(!bad.is_empty(), "{out}");
    for c in &bad {
        assert!(c["max_pct"].is_null() && c["rms_pct"].is_null(), "{c}");
        // each such cell is a warning of the document, naming the controller and frequency
        let named = format!(
            "{} at {} Hz does not hold",
            c["controller"].as_str().unwrap(),
            c["freq_hz"].as_f64().unwrap()
        );
        let warned = doc["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w.as_str().unwrap().starts_with(&named));
        assert!(warned, "{named}: {}", doc["warnings"]);
    }
    assert!(!out.contains("NaN"));
    let (code, out, _) = run_cli(&[
        "table1",
        "--stage",
        file.to_str().unwrap(),
        "--params",
        printed,
    ]);
    assert_eq!(code, 0);
    assert!(
        out.contains("diverged") && out.contains("does not hold"),
        "{out}"
    );
}

/// Stage E: stage D with its first mode at 1.05 kHz and its second at 3.2 kHz beside a
/// 2.9 kHz anti-resonance, so that the default chirp (to 1.5 kHz, 1.43 times the first mode)
/// sees one mode and nothing of the roll-off region beyond it.
fn stage_e_toml() -> String {
    let d = nanoservo::stage::EXAMPLE_STAGES_TOML
        .iter()
        .find(|(n, _)| *n == "stage_d")
        .unwrap()
        .1;
    let e = d
        .replace(
            "freq_hz = 560.0, zeta = 0.015",
            "freq_hz = 1050.0, zeta = 0.015",
        )
        .replace(
            "freq_hz = 1800.0, zeta = 0.03",
            "freq_hz = 3200.0, zeta = 0.03",
        )
        .replace(
            "freq_hz = 1500.0, zeta = 0.02",
            "freq_hz = 2900.0, zeta = 0.02",
        );
    assert_ne!(e, d);
    e
}

#[test]
fn probe_modes_stand_above_the_band_of_a_stage_known_only_to_it() {
    let st = stage_d();
    // a stage's own file lists every mode: no probe
    assert!(nanoservo::tune::probe_mode_frequencies_hz(&st).is_empty());
    assert_eq!(nanoservo::tune::robust_variants(&st).unwrap().len(), 3);
    let st = st
        .with("stage D known to 1.5 kHz", |s| {
            s.mechanics.known_to_hz = Some(1500.0)
        })
        .unwrap();
    // half-octave steps from twice the band's top, below 0.9 x Nyquist (11.25 kHz at 25 kHz)
    let f = nanoservo::tune::probe_mode_frequencies_hz(&st);
    let expected = [3000.0, 4245.0, 6000.0, 8490.0];
    assert_eq!(f.len(), expected.len(), "{f:?}");
    for (a, b) in f.iter().zip(expected) {
        assert!((a - b).abs() < 1e-9, "{f:?}");
    }
    let v = nanoservo::tune::robust_variants(&st).unwrap();
    assert_eq!(v.len(), 3 + expected.len());
    let zeta = 0.015; // stage D's least damped mode
    for (s, fp) in v.iter().zip(expected) {
        let m = &s.mechanics;
        assert_eq!(m.modes.len(), st.mechanics.modes.len() + 1);
        let added = m.modes.last().unwrap();
        let anti = m.antiresonances.last().unwrap();
        assert!((added.freq_hz - fp).abs() < 1e-9 && added.zeta == zeta);
        assert!((anti.freq_hz - 0.9 * fp).abs() < 1e-9 && anti.zeta == zeta);
        // the probe's static gain is the stage's: the pair's gains cancel at DC
        let (g, g0) = (s.mechanics_zpk(), st.mechanics_zpk());
        let dc = |z: &Zpk| z.eval(C64::new(0.0, 0.0)).re;
        assert!((dc(&g) / dc(&g0) - 1.0).abs() < 1e-12);
        assert_eq!(m.known_to_hz, None);
    }
}

#[test]
fn a_twin_from_a_chirp_that_stops_near_the_first_mode_says_so_and_its_loops_hold() {
    // without the probe modes, the proposed controller tuned on this twin lost the loop on the
    // true stage (|e| 8.2 um at 0.12 s) with no warning anywhere
    let dir = scratch_dir();
    let path = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let e_file = crate::scratch_file("own_stage_e.toml", &stage_e_toml());
    let e = e_file.to_str().unwrap();
    let cli = |args: &[&str]| {
        let (code, out, err) = run_cli(args);
        assert_eq!(code, 0, "{args:?}: {err}");
        out
    };
    cli(&[
        "experiment",
        "chirp",
        "--stage",
        e,
        "--out",
        &path("e_c.csv"),
    ]);
    cli(&[
        "experiment",
        "hysteresis",
        "--stage",
        e,
        "--out",
        &path("e_h.csv"),
    ]);
    cli(&[
        "identify",
        "--data",
        &path("e_c.csv"),
        "--out",
        &path("e_m.toml"),
    ]);
    cli(&[
        "identify-hysteresis",
        "--data",
        &path("e_h.csv"),
        "--out",
        &path("e_bw.toml"),
    ]);
    let built = cli(&[
        "stage",
        "build",
        "--model",
        &path("e_m.toml"),
        "--hysteresis",
        &path("e_bw.toml"),
        "--out",
        &path("e_twin.toml"),
        "--amp-gain",
        "15",
        "--amp-range",
        "-30,150",
        "--sensor-v-per-um",
        "0.1",
    ]);
    assert!(
        built.contains("warning     band:") && built.contains("1.43 times its first mode"),
        "{built}"
    );
    let twin = StageConfig::from_file(&dir.join("e_twin.toml")).unwrap();
    assert_eq!(twin.mechanics.known_to_hz, Some(1500.0));
    let t = json(&cli(&[
        "tune",
        "--stage",
        &path("e_twin.toml"),
        "--controller",
        "fotsmc",
        "--budget",
        "60",
        "--json",
        "--out",
        &path("e_fotsmc.toml"),
    ]));
    let w = t["warnings"].as_array().unwrap();
    assert!(
        w.iter().any(|w| w.as_str().unwrap().starts_with("band:")),
        "{w:?}"
    );
    assert_eq!(t["probe_modes_hz"].as_array().unwrap().len(), 4);
    assert_eq!(t["variants"].as_array().unwrap().len(), 4 + 3);
    // the tuned figure rests on the model's gain (measured: 0.293 % becomes 6.2 % and 9.3 %
    // with the gain x and / 1.25): said
    assert!(
        w.iter().any(|w| w
            .as_str()
            .unwrap()
            .starts_with("sensitivity: the tuned MAX")),
        "{w:?}"
    );
    let r = json(&cli(&[
        "track",
        "--stage",
        e,
        "--design-from",
        &path("e_twin.toml"),
        "--params",
        &path("e_fotsmc.toml"),
        "--controller",
        "fotsmc",
        "--freq",
        "50",
        "--json",
    ]));
    // the loop holds on the true stage, at several times the twin's figure: what the warning
    // says (measured 2.30 % on the truth, more than three times the twin's; 1.31 % before the loop's
    // reference took its phase from the sample index, when the corner artefact weighed in the
    // tuning's objective and pulled the search elsewhere)
    let actual = r["max_pct"].as_f64().unwrap();
    let predicted = t["tuned"]["cells"][0][2].as_f64().unwrap();
    assert!(actual < 3.0, "{actual}");
    assert!(
        actual > 3.0 * predicted,
        "{actual} against the twin's {predicted}"
    );
}

#[test]
fn experiment_chirp_no_precondition_records_the_unconditioned_sweep() {
    // the flag reaches the experiment: its record is the library's unconditioned one sample
    // for sample (to the file's 9 and 7 decimals), and not the preconditioned one
    let st = stage_d();
    let d_file = crate::scratch_file(
        "own_stage_d_np.toml",
        nanoservo::stage::EXAMPLE_STAGES_TOML
            .iter()
            .find(|(n, _)| *n == "stage_d")
            .unwrap()
            .1,
    );
    let dir = scratch_dir();
    let out = dir.join("np_c.csv");
    let (code, text, err) = run_cli(&[
        "experiment",
        "chirp",
        "--stage",
        d_file.to_str().unwrap(),
        "--no-precondition",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(!text.contains("precondition: the sweep once"), "{text}");
    let rec = Record::from_csv_file(&out).unwrap();
    let (expected, _) = run_chirp_with(&st, 1, &Chirp::paper(), false).unwrap();
    assert_eq!(rec.len(), expected.len());
    let worst = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    assert!(worst(&rec.u, &expected.u) <= 5e-10);
    let wy = worst(&rec.y, &expected.y);
    assert!(wy <= 5.1e-8, "{wy}");
    // the preconditioned record differs well beyond the file's rounding
    let (conditioned, _) = run_chirp(&st, 1, &Chirp::paper()).unwrap();
    assert!(worst(&conditioned.y, &expected.y) > 1e-4);
}

#[test]
fn variants_that_move_a_tuned_figure_are_named() {
    use nanoservo::tune::{Objective, SENSITIVITY_FACTOR, VariantFigure, sensitivity_warnings};
    let v = |variant: &str, cost: Option<f64>| VariantFigure {
        variant: variant.into(),
        cost,
    };
    // within the factor: nothing to say (a PID's MAX moves with the gain)
    let calm = [v("gain x 1.25", Some(1.24)), v("gain / 1.25", Some(0.8))];
    assert!(sensitivity_warnings(1.0, &calm, Objective::Max).is_empty());
    assert!(
        sensitivity_warnings(1.0, &[v("a", Some(SENSITIVITY_FACTOR))], Objective::Max).is_empty()
    );
    // beyond it, each variant that exceeds it with its figure; a lost loop separately
    let w = sensitivity_warnings(
        1.284,
        &[
            v("mode at 3000 Hz", Some(1.389)),
            v("gain x 1.25", Some(27.26)),
            v("gain / 1.25", Some(16.101)),
            v("lag at Nyquist", None),
        ],
        Objective::Max,
    );
    assert_eq!(w.len(), 2, "{w:?}");
    assert_eq!(
        w[0],
        "sensitivity: the tuned loop does not hold on the stage with lag at Nyquist"
    );
    assert!(
        w[1].starts_with(
            "sensitivity: the tuned MAX of 1.284 % becomes 27.260 % with gain x 1.25, 16.101 % \
             with gain / 1.25:"
        ),
        "{}",
        w[1]
    );
    assert!(!w[1].contains("3000"));
    // and the labels are the variants', in robust_variants' order
    let st = stage_d()
        .with("stage D known to 1.5 kHz", |s| {
            s.mechanics.known_to_hz = Some(1500.0)
        })
        .unwrap();
    let labels: Vec<String> = nanoservo::tune::labelled_variants(&st)
        .unwrap()
        .into_iter()
        .map(|(l, _)| l)
        .collect();
    assert_eq!(
        labels,
        [
            "mode at 3000 Hz",
            "mode at 4245 Hz",
            "mode at 6000 Hz",
            "mode at 8490 Hz",
            "gain x 1.25",
            "gain / 1.25",
            "lag at Nyquist"
        ]
    );
    let plain: Vec<StageConfig> = nanoservo::tune::labelled_variants(&st)
        .unwrap()
        .into_iter()
        .map(|(_, s)| s)
        .collect();
    assert_eq!(plain, nanoservo::tune::robust_variants(&st).unwrap());
    assert!((plain[4].mechanics.dc_gain / st.mechanics.dc_gain - 1.25).abs() < 1e-15);
}
