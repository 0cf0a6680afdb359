//! The `nanoservo` binary: output formats and errors.

use crate::run_cli;

#[test]
fn track_json_has_the_documented_fields() {
    for c in ["pid", "ppfi"] {
        let (code, out, err) = run_cli(&["track", "--controller", c, "--freq", "50", "--json"]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(out.trim()).expect("one JSON object");
        assert_eq!(v["controller"], c);
        assert_eq!(v["freq_hz"], 50.0);
        for k in ["rms_pct", "max_pct"] {
            let x = v[k].as_f64().unwrap();
            assert!(x.is_finite() && x > 0.0, "{k} = {x}");
        }
        assert!(
            v["loop"]["slope_at_rest"]["spectral_radius"]
                .as_f64()
                .unwrap()
                < 1.0
        );
        assert_eq!(v["command"], "track");
        assert_eq!(v["status"], "ok");
        assert!(v["warnings"].is_array(), "{v}");
    }
}

#[test]
fn track_csv_writes_the_time_series() {
    let path = crate::scratch_dir().join("track_series.csv");
    let p = path.to_str().unwrap();
    let (code, out, err) = run_cli(&["track", "--controller", "pid", "--freq", "100", "--csv", p]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("RMS") && out.contains("MAX"), "{out}");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,y_ref,y,e,u"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 2000, "10 periods of 100 Hz at 20 kHz");
    for r in &rows {
        assert_eq!(r.len(), 5);
        assert!(((r[2] - r[1]) - r[3]).abs() < 1e-15, "e = y - y_ref");
    }
    std::fs::remove_file(&path).ok();
}

#[test]
fn bad_arguments_fail_with_a_clear_message() {
    let (code, _, err) = run_cli(&["track", "--controller", "foo", "--freq", "50"]);
    assert_ne!(code, 0);
    assert!(
        err.contains("foo") && err.contains("pid") && err.contains("ppfi"),
        "{err}"
    );
    for (args, needle) in [
        (vec!["--freq", "0"], "--freq"),
        (vec!["--freq", "-3"], "--freq"),
        (vec!["--freq", "inf"], "--freq"),
        (vec!["--freq", "50", "--amplitude", "-1"], "--amplitude"),
        (vec!["--freq", "50", "--mode1-shift", "60"], "--mode1-shift"),
        (
            vec!["--freq", "50", "--mode1-shift", "-50"],
            "--mode1-shift",
        ),
        (
            vec!["--freq", "50", "--stage", "/nonexistent/stage.toml"],
            "/nonexistent/stage.toml",
        ),
    ] {
        let mut a = vec!["track", "--controller", "pid"];
        a.extend(args.iter());
        let (code, out, err) = run_cli(&a);
        assert_ne!(code, 0, "{a:?}");
        assert!(err.contains(needle), "{a:?}: {err}");
        assert!(!err.contains("panicked") && out.is_empty(), "{a:?}: {err}");
    }
}

#[test]
fn a_stage_file_with_a_missing_field_is_named() {
    let p = crate::reference_stage_with("my_stage.toml", "gain_v_per_v = 20.0", "");
    let (code, _, err) = run_cli(&[
        "track",
        "--controller",
        "pid",
        "--freq",
        "50",
        "--stage",
        p.to_str().unwrap(),
    ]);
    assert_ne!(code, 0);
    assert!(
        err.contains("my_stage.toml") && err.contains("gain_v_per_v"),
        "{err}"
    );
}

#[test]
fn a_diverging_stage_is_an_error_not_a_number() {
    // three times the gain: the PPF's positive feedback loses its static margin with the
    // paper's gains as printed (the scaled start, without --params, holds: see own_stage.rs)
    let p = crate::reference_stage_with("hot.toml", "dc_gain = 1.0 ", "dc_gain = 3.0 ");
    let printed = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../nanoservo/data/default_parameters.toml"
    );
    let (code, out, err) = run_cli(&[
        "track",
        "--controller",
        "ppfi",
        "--freq",
        "50",
        "--json",
        "--stage",
        p.to_str().unwrap(),
        "--params",
        printed,
    ]);
    // valid input, unusable result: status 3
    assert_eq!(code, 3);
    assert!(err.contains("simulation failed"), "{err}");
    assert!(!out.contains("NaN"), "{out}");
}

#[test]
fn sliding_mode_track_reports_its_order() {
    for (sensing, order) in [("measured", 2), ("ideal", 10)] {
        let (code, out, err) = run_cli(&[
            "track",
            "--controller",
            "fotsmc",
            "--freq",
            "50",
            "--sensing",
            sensing,
            "--json",
        ]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
        assert_eq!(v["controller"], "fotsmc");
        assert_eq!(v["order"], order, "{sensing}");
        assert!(v["max_pct"].as_f64().unwrap().is_finite());
    }
    let (code, _, err) = run_cli(&[
        "track",
        "--controller",
        "lsmc",
        "--freq",
        "50",
        "--sensing",
        "perfect",
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("ideal") && err.contains("measured"), "{err}");
}

#[test]
fn table1_json_has_a_cell_per_controller_and_frequency() {
    use nanoservo::control::ControllerKind;
    let (code, out, err) = run_cli(&["table1", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["command"], "table1");
    assert_eq!(v["status"], "ok");
    assert_eq!(v["sensing"], "measured");
    // the paper's gains hold everywhere on the reference stage: nothing to warn of
    assert_eq!(v["warnings"], serde_json::json!([]), "{v}");
    let cells = v["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 3 * ControllerKind::ALL.len());
    for c in cells {
        let kind = ControllerKind::from_name(c["controller"].as_str().unwrap()).unwrap();
        assert!([25.0, 50.0, 100.0].contains(&c["freq_hz"].as_f64().unwrap()));
        assert!(c["rms_pct"].as_f64().unwrap() > 0.0 && c["max_pct"].as_f64().unwrap() > 0.0);
        assert_eq!(c["sensing"], "measured", "{c}");
        assert_eq!(c["order"].is_u64(), kind.is_sliding_mode(), "{c}");
        assert_eq!(c["paper_max_pct"].is_f64(), kind.in_paper(), "{c}");
    }
    let (code, out, _) = run_cli(&["table1"]);
    assert_eq!(code, 0);
    assert!(
        out.contains("| MAX 50 Hz |") && out.contains("(2.16)") && out.contains("| PID |"),
        "{out}"
    );
    assert!(
        out.contains("| notch-PID † |") && out.contains("† beyond the paper"),
        "{out}"
    );
}

#[test]
fn analyze_json_has_the_stability_numbers() {
    let (code, out, err) = run_cli(&["analyze", "--json", "--delta-bar", "1e36"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert!(v["stability"]["convergence_radius_m"].as_f64().unwrap() > 0.0);
    assert!(v["stability"]["settling_time_bound_s"].as_f64().unwrap() > 0.0);
    // the printed order-10 law on its design model, with and without the delay compensated
    let h = &v["printed_law_on_design_model"];
    let comp = h["delay_compensated"]["spectral_radius"].as_f64().unwrap();
    let one = h["one_sample_delay"]["spectral_radius"].as_f64().unwrap();
    assert!(comp < 1.0 && one > 1.1, "{h}");
    assert_eq!(h["order"], 10);
    let cases = v["sampled_loop"].as_array().unwrap();
    assert!(
        cases
            .iter()
            .any(|c| c["law"] == "shipped" && c["sensing"] == "observer")
    );
    assert!(
        v["integrator_chain_stand_in"]["cases"][0]["spectral_radius"]
            .as_f64()
            .unwrap()
            > 1.0
    );
    let (code, _, err) = run_cli(&["analyze", "--delta-bar", "-1"]);
    assert_ne!(code, 0);
    assert!(err.contains("--delta-bar"), "{err}");
}

/// Without disturbance (`Δ̄ = 0`) the region is the origin and the bound to twice the region
/// is the nominal bound (56); a Δ̄ too large for any region is refused in plain words.
#[test]
fn analyze_takes_a_zero_delta_bar_and_explains_a_hopeless_one() {
    let (code, out, err) = run_cli(&["analyze", "--json", "--delta-bar", "0"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let s = &v["stability"];
    assert_eq!(s["convergence_radius_m"].as_f64(), Some(0.0), "{s}");
    let nominal = s["settling_time_bound_s"].as_f64().unwrap();
    assert!(nominal > 0.0);
    assert_eq!(s["settling_time_to_twice_region_s"].as_f64(), Some(nominal));
    let (code, out, _) = run_cli(&["analyze", "--delta-bar", "0"]);
    assert_eq!(code, 0);
    assert!(out.contains("<= 0 m"), "{out}");
    let (code, _, err) = run_cli(&["analyze", "--delta-bar", "1e308"]);
    assert_ne!(code, 0);
    assert!(
        err.starts_with("error: invalid --delta-bar 1e308 (TDE error bound): ")
            && err.contains("no finite convergence region (54)")
            && !err.contains("(given)"),
        "{err}"
    );
}

#[test]
fn bench_refuses_too_few_steps_instead_of_running_more() {
    let (code, out, err) = run_cli(&["bench", "--steps", "10"]);
    assert_ne!(code, 0);
    assert!(out.is_empty(), "{out}");
    assert!(
        err.contains("--steps 10") && err.contains("at least 100000"),
        "{err}"
    );
}

#[test]
fn bench_json_has_the_documented_keys() {
    let (code, out, err) = run_cli(&["bench", "--json", "--steps", "100000"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    for k in ["pid", "ppfi", "lsmc", "fotsmc"] {
        assert!(v["step_ns"][k].as_f64().unwrap() > 0.0, "{k}");
    }
    assert!(v["sim_samples_per_s"].as_f64().unwrap() > 0.0);
}

#[test]
fn identified_models_drive_the_design() {
    let dir = crate::scratch_dir();
    let f = |n: &str| {
        dir.join(format!("design_{n}"))
            .to_str()
            .unwrap()
            .to_string()
    };
    for (args, what) in [
        (
            vec!["experiment", "chirp", "--out", &f("chirp.csv")],
            "chirp",
        ),
        (
            vec!["experiment", "hysteresis", "--out", &f("cycle.csv")],
            "cycle",
        ),
        (
            vec![
                "identify",
                "--data",
                &f("chirp.csv"),
                "--poles",
                "10",
                "--zeros",
                "4",
                "--out",
                &f("model.toml"),
            ],
            "identify",
        ),
        (
            vec![
                "identify-hysteresis",
                "--data",
                &f("cycle.csv"),
                "--out",
                &f("bw.toml"),
            ],
            "identify-hysteresis",
        ),
    ] {
        let (code, _, err) = run_cli(&args);
        assert_eq!(code, 0, "{what}: {err}");
    }
    let (code, out, err) = run_cli(&[
        "track",
        "--controller",
        "fotsmc",
        "--freq",
        "50",
        "--json",
        "--design-model",
        &f("model.toml"),
        "--hysteresis",
        &f("bw.toml"),
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert!(v["max_pct"].as_f64().unwrap() < 5.0);
    let (code, _, err) = run_cli(&[
        "table1",
        "--json",
        "--design-model",
        "/nonexistent/model.toml",
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("/nonexistent/model.toml"), "{err}");
    let (code, _, err) = run_cli(&[
        "track",
        "--controller",
        "fotsmc",
        "--freq",
        "50",
        "--sensing",
        "ideal",
        "--design-model",
        &f("model.toml"),
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("--design-model"), "{err}");
    // the message says why (identified models are not for ideal sensing), not a design order
    assert!(
        err.contains("under ideal sensing") && !err.contains("design order"),
        "{err}"
    );
}

#[test]
fn tune_improves_from_the_papers_parameters_and_writes_a_loadable_file() {
    let path = crate::scratch_dir().join("tuned.toml");
    let p = path.to_str().unwrap();
    let (code, out, err) = run_cli(&[
        "tune",
        "--controller",
        "fotsmc",
        "--budget",
        "48",
        "--json",
        "--out",
        p,
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let start = v["start"]["cost"].as_f64().unwrap();
    let tuned = v["tuned"]["cost"].as_f64().unwrap();
    // the paper's point is in the initial population: the search can only improve on it
    assert!(tuned <= start, "{tuned} > {start}");
    assert!(v["improvement_pct"].as_f64().unwrap() >= 0.0);
    let (code, out, err) = run_cli(&[
        "track",
        "--controller",
        "fotsmc",
        "--freq",
        "50",
        "--json",
        "--params",
        p,
    ]);
    assert_eq!(code, 0, "{err}");
    let t: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert!(
        (t["max_pct"].as_f64().unwrap() - tuned).abs() < 1e-9,
        "the tuned file reproduces the tuned figure"
    );
    let (code, _, err) = run_cli(&["tune", "--controller", "pid", "--budget", "3"]);
    assert_ne!(code, 0);
    assert!(err.contains("--budget"), "{err}");
}

/// The first line of a `tune --out` file is the command that writes it again: run it and get
/// the same file.
#[test]
fn tune_out_header_is_the_command_that_rewrites_the_file() {
    let dir = crate::scratch_dir();
    let out = dir.join("header.toml");
    let stage = dir.join("header_stage.toml");
    std::fs::write(&stage, nanoservo::stage::REFERENCE_STAGE_TOML).unwrap();
    let (code, printed, err) = run_cli(&[
        "tune",
        "--controller",
        "pid",
        "--freq",
        "25",
        "--freq",
        "100",
        "--budget",
        "16",
        "--seed",
        "3",
        "--stage",
        stage.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        printed.contains("objective MAX over 25, 100 Hz"),
        "{printed}"
    );
    assert_no_debug_text("tune output", &printed);
    let first = std::fs::read_to_string(&out).unwrap();
    let header = first.lines().next().unwrap();
    let command = header.strip_prefix("# nanoservo ").expect(header);
    let args: Vec<&str> = command.split_whitespace().collect();
    assert!(
        args.windows(2)
            .any(|w| w == ["--stage", stage.to_str().unwrap()])
            && args.windows(2).any(|w| w == ["--freq", "100"]),
        "{header}"
    );
    std::fs::remove_file(&out).unwrap();
    let (code, _, err) = run_cli(&args);
    assert_eq!(code, 0, "{header}: {err}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), first);
}

/// The figures `reproduce` writes (each `.png` and `.svg`).
const FIGURES: [&str; 7] = [
    "fig1b_frf",
    "fig4_reaching_laws",
    "fig5_phase",
    "fig6_tracking",
    "fig7_robustness",
    "fig7_ensemble",
    "fig_loop",
];

/// No Rust `Debug` output in user-facing text: `Some(..)`, `None`, `[20.0]`-style vectors of
/// floats, struct braces.
fn assert_no_debug_text(what: &str, text: &str) {
    for bad in ["Some(", "None", " { ", "[0.", "e-0", "NaN", "inf"] {
        assert!(!text.contains(bad), "{what} contains {bad:?}");
    }
    let b = text.as_bytes();
    for (i, w) in b.windows(3).enumerate() {
        // "[20.0]": a bracket, digits, a point, digits, a bracket
        if w[0] == b'[' && w[1].is_ascii_digit() {
            let rest = &text[i + 1..];
            let end = rest.find(']').unwrap_or(rest.len());
            let inner = &rest[..end];
            assert!(
                !(inner.contains('.')
                    && inner
                        .chars()
                        .all(|c| c.is_ascii_digit() || c == '.' || c == ',' || c == ' ')),
                "{what} contains a Debug vector [{inner}]"
            );
        }
    }
}

/// PNG and SVG of one figure have the same size, and every SVG text is at least 2.2 % of
/// the figure's height and contains no Debug output.
fn check_figure_text(stem: &str, png: &[u8], svg: &str) {
    let be = |i: usize| u32::from_be_bytes([png[i], png[i + 1], png[i + 2], png[i + 3]]);
    let (pw, ph) = (be(16), be(20));
    let attr = |tag: &str, name: &str| -> f64 {
        let at = tag.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
        tag[at..at + tag[at..].find('"').unwrap()].parse().unwrap()
    };
    let head = &svg[svg.find("<svg").unwrap()..];
    let head = &head[..head.find('>').unwrap()];
    assert_eq!(
        (f64::from(pw), f64::from(ph)),
        (attr(head, "width"), attr(head, "height")),
        "{stem}: PNG and SVG sizes"
    );
    let mut texts = 0;
    for chunk in svg.split("<text").skip(1) {
        let tag = &chunk[..chunk.find('>').unwrap()];
        let size = attr(tag, "font-size");
        assert!(
            size >= 0.022 * f64::from(ph) - 1e-9,
            "{stem}: text of {size} px in a figure {ph} px high"
        );
        let body = &chunk[chunk.find('>').unwrap() + 1..chunk.find("</text>").unwrap()];
        assert_no_debug_text(stem, body);
        texts += 1;
    }
    assert!(texts > 10, "{stem}: {texts} texts");
}

#[test]
fn reproduce_writes_every_file_and_repeats_exactly() {
    let dir = crate::scratch_dir().join("reproduce");
    let d = dir.to_str().unwrap();
    let (code, _, err) = run_cli(&["reproduce", "--out", d]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("stale"), "{err}");
    for stem in FIGURES {
        let png = std::fs::read(dir.join(format!("{stem}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}.png");
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
        check_figure_text(stem, &png, &svg);
    }
    let n = nanoservo::control::ControllerKind::ALL.len();
    let table = std::fs::read_to_string(dir.join("table1.csv")).unwrap();
    assert_eq!(
        table.lines().count(),
        1 + 4 * 3 * n,
        "header + measured, ideal, auto-tuned, robust-tuned"
    );
    let md = std::fs::read_to_string(dir.join("table1.md")).unwrap();
    assert!(
        md.contains("measured sensing")
            && md.contains("ideal sensing")
            && md.contains("auto-tuned")
            && md.contains("robust-tuned")
    );
    // the ablations: every variant in both sensing modes at the three frequencies
    let abl = std::fs::read_to_string(dir.join("ablations.csv")).unwrap();
    let variants = nanoservo_paper::ablations::ABLATIONS.len();
    assert_eq!(abl.lines().count(), 1 + variants * 2 * 3);
    for v in [
        "terminal-terms-off",
        "integer-order-reaching",
        "phi2-zero",
        "observer-estimate-for-tde",
        "inverse-hysteresis-off",
        "lsmc-printed-rate",
        "lsmc-rate-phi1",
    ] {
        assert!(abl.contains(&format!(",{v},")), "{v}");
    }
    let ens = std::fs::read_to_string(dir.join("ensemble.csv")).unwrap();
    assert_eq!(
        ens.lines().count(),
        1 + 3 * 3 * n,
        "sets x spreads x controllers"
    );
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for stem in FIGURES {
        assert!(
            report.contains(&format!("]({stem}.png)")),
            "report lacks a relative link to {stem}.png"
        );
    }
    for needle in ["Choices where the paper is silent", "convergence region"] {
        assert!(report.contains(needle), "report lacks {needle}");
    }
    assert_no_debug_text("report.md", &report);
    for needle in [
        "## Headline: the fair comparison",
        "## Ablations",
        "## The sampled loop of the sliding-mode laws",
        "`1/B(s)` filter of eq. (33) has 0 sections",
        "Choices where the paper is silent",
        "convergence region",
    ] {
        assert!(report.contains(needle), "report lacks {needle}");
    }
    assert!(!report.contains("Warning: the shipped results are stale"));
    // the headline comes before the paper-gain table
    assert!(report.find("## Headline").unwrap() < report.find("## Table 1").unwrap());
    // every ablation's one-line explanation is in the report
    for ab in &nanoservo_paper::ablations::ABLATIONS {
        assert!(report.contains(ab.what), "{}", ab.name);
    }
    let (code, _, err) = run_cli(&["reproduce", "--out", d]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        std::fs::read_to_string(dir.join("table1.csv")).unwrap(),
        table,
        "identical tables"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("ablations.csv")).unwrap(),
        abl,
        "identical ablations"
    );
    let (code, _, err) = run_cli(&["reproduce", "--out", d, "--tune-budget", "16"]);
    assert_ne!(code, 0, "--tune-budget needs --retune");
    assert!(err.contains("--retune"), "{err}");
}

/// A parameter file overrides the paper's values field by field; wrong fields are named with
/// their path, out-of-range values with their field and value.
#[test]
fn parameter_files_override_and_errors_name_the_field() {
    use nanoservo::control::Params;
    let p = Params::from_overrides("[smc]\ninverse_hysteresis = false\n", "p.toml").unwrap();
    let mut expect = Params::paper();
    expect.smc.inverse_hysteresis = false;
    assert_eq!(p, expect, "only the given field changes");
    assert_eq!(
        Params::from_overrides("", "p.toml").unwrap(),
        Params::paper()
    );
    for (text, needles) in [
        (
            "[smc]\ninverse_hysteresys = false\n",
            &["p.toml", "smc.inverse_hysteresys"][..],
        ),
        ("[proposed]\nalpha = \"x\"\n", &["p.toml", "proposed.alpha"]),
        (
            "[smc]\nmeasured_order = 0\n",
            &["p.toml", "smc.measured_order", "0"],
        ),
        (
            "[smc]\nmeasured_order = 100000\n",
            &["smc.measured_order", "100000"],
        ),
        ("[proposed]\np = []\nq = []\n", &["proposed.p"]),
        ("[proposed]\nq = [13]\n", &["proposed.q"]),
        (
            "[smc]\nobserver_disturbance_step_nm = nan\n",
            &["smc.observer_disturbance_step_nm", "NaN"],
        ),
        (
            "[smc]\nmeasured_position_unit_m = 0.0\n",
            &["smc.measured_position_unit_m"],
        ),
        ("[pid]\nkp = -1.0\n", &["pid.kp", "-1"]),
        (
            "[reference]\nwarmup_periods = 4294967295\n",
            &["reference.warmup_periods"],
        ),
        ("[proposed\n", &["p.toml", "line 1"]),
    ] {
        let e = Params::from_overrides(text, "p.toml")
            .unwrap_err()
            .to_string();
        for n in needles {
            assert!(e.contains(n), "{text:?}: {e:?} lacks {n:?}");
        }
    }
}

/// Extreme but parseable input: each is an error naming what is wrong, exit 1, no panic, no
/// hang, no output, and no file written.
#[test]
fn extreme_inputs_are_named_errors_not_panics_or_hangs() {
    let dir = crate::scratch_dir();
    let stage = |name: &str, from: &str, to: &str| {
        let p = crate::reference_stage_with(&format!("extreme_{name}"), from, to);
        p.to_str().unwrap().to_string()
    };
    let s_fast = stage("fast.toml", "{ freq_hz = 716.0", "{ freq_hz = 1e308");
    let s_dc = stage("dc.toml", "dc_gain = 1.0 ", "dc_gain = 1e300 ");
    let s_bw = stage("bw.toml", "bandwidth_hz = 50000.0", "bandwidth_hz = 1e308");
    let s_fs = stage(
        "fs.toml",
        "sample_rate_hz = 20000.0",
        "sample_rate_hz = 1e12",
    );
    let model = dir.join("unstable.toml");
    std::fs::write(
        &model,
        "sample_rate_hz = 20000.0\ndelay_samples = 1\nfmin_hz = 10.0\nfmax_hz = 1500.0\n\
         gain = 1e7\npoles = [[35.99, 4498.6], [35.99, -4498.6]]\nzeros = []\n",
    )
    .unwrap();
    let model = model.to_str().unwrap();
    let out_csv = dir.join("never.csv");
    let out_csv = out_csv.to_str().unwrap();
    let track = |extra: &[&str]| {
        let mut a = vec!["track", "--controller", "pid", "--freq", "50"];
        a.extend_from_slice(extra);
        a.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let cases: Vec<(Vec<String>, &str)> = vec![
        (track(&["--stage", &s_fast]), "mechanics.modes[0].freq_hz"),
        (track(&["--stage", &s_dc]), "mechanics.dc_gain"),
        (track(&["--stage", &s_bw]), "bandwidth_hz"),
        (track(&["--stage", &s_fs]), "timing.sample_rate_hz"),
        (
            vec![
                "track",
                "--controller",
                "pid",
                "--freq",
                "1e-300",
                "--csv",
                out_csv,
            ]
            .into_iter()
            .map(String::from)
            .collect(),
            "--freq 1e-300",
        ),
        (
            [
                "experiment",
                "hysteresis",
                "--out",
                out_csv,
                "--period",
                "1e6",
            ]
            .map(String::from)
            .to_vec(),
            "samples",
        ),
        (
            ["experiment", "chirp", "--out", out_csv, "--duration", "1e9"]
                .map(String::from)
                .to_vec(),
            "--duration",
        ),
        (
            ["analyze", "--delta-bar", "1e308"]
                .map(String::from)
                .to_vec(),
            "--delta-bar",
        ),
        (
            [
                "tune",
                "--controller",
                "pid",
                "--freq",
                "6000",
                "--out",
                out_csv,
            ]
            .map(String::from)
            .to_vec(),
            "--freq",
        ),
        (
            [
                "reproduce",
                "--retune",
                "--tune-budget",
                "0",
                "--out",
                out_csv,
            ]
            .map(String::from)
            .to_vec(),
            "--tune-budget",
        ),
        (
            [
                "track",
                "--controller",
                "fotsmc",
                "--freq",
                "50",
                "--design-model",
                model,
            ]
            .map(String::from)
            .to_vec(),
            "poles[0]",
        ),
    ];
    for (args, needle) in &cases {
        let a: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
        let (code, out, err) = run_cli(&a);
        assert_eq!(code, 1, "{a:?}: {err}");
        assert!(err.contains(needle), "{a:?}: {err:?} lacks {needle:?}");
        assert!(!err.contains("panicked") && out.is_empty(), "{a:?}: {err}");
        assert!(
            !std::path::Path::new(out_csv).exists(),
            "{a:?} wrote {out_csv}"
        );
    }
}

/// The linear benchmarks do not depend on the sliding-mode design: PID runs on a stage whose
/// hysteresis has no inverse (α3 < 0 with d < 2 α1 α2/(α2 + α3): the loading slope vanishes
/// after a reversal), where the proposed controller is refused with the way out named.
#[test]
fn linear_benchmarks_run_where_the_sliding_mode_design_is_refused() {
    let p = crate::reference_stage_with(
        "no_inverse.toml",
        "alpha3_per_v = 0.002 ",
        "alpha3_per_v = -0.0017 ",
    );
    let p = p.to_str().unwrap();
    let (code, _, err) = run_cli(&["track", "--controller", "pid", "--freq", "25", "--stage", p]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = run_cli(&[
        "track",
        "--controller",
        "fotsmc",
        "--freq",
        "25",
        "--stage",
        p,
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("inverse_hysteresis = false"), "{err}");
}

/// Every command that takes `--json` prints one object of one shape: its `command`, its
/// `status` ("ok") and its `warnings` (an array of text), beside its own fields.
#[test]
fn every_json_document_has_its_command_status_and_warnings() {
    let dir = crate::scratch_dir();
    let chirp = dir.join("shape_chirp.csv");
    let cycle = dir.join("shape_cycle.csv");
    let image = dir.join("shape_export.nsv");
    let (chirp_s, cycle_s, image_s) = (
        chirp.to_str().unwrap(),
        cycle.to_str().unwrap(),
        image.to_str().unwrap(),
    );
    for (args, _) in [
        (&["experiment", "chirp", "--out", chirp_s][..], ()),
        (&["experiment", "hysteresis", "--out", cycle_s][..], ()),
    ] {
        let (code, _, err) = run_cli(args);
        assert_eq!(code, 0, "{err}");
    }
    let commands: [&[&str]; 10] = [
        &["track", "--controller", "fotsmc", "--freq", "50"],
        &["table1", "--sensing", "ideal"],
        &["analyze"],
        &["bench", "--steps", "100000"],
        &["ensemble", "--samples", "2", "--controllers", "pid"],
        &["tune", "--controller", "pid", "--budget", "16"],
        &["identify", "--data", chirp_s],
        &["identify-hysteresis", "--data", cycle_s],
        &["export", "--controller", "pid", "--out", image_s],
        &["controllers"],
    ];
    for args in commands {
        let mut with_json = args.to_vec();
        with_json.push("--json");
        let (code, out, err) = run_cli(&with_json);
        assert_eq!(code, 0, "{args:?}: {err}");
        let v: serde_json::Value = serde_json::from_str(out.trim())
            .unwrap_or_else(|e| panic!("{args:?}: not one JSON object ({e}): {out}"));
        assert_eq!(v["command"], args[0], "{args:?}");
        assert_eq!(v["status"], "ok", "{args:?}");
        let warnings = v["warnings"]
            .as_array()
            .unwrap_or_else(|| panic!("{args:?}: {v}"));
        assert!(warnings.iter().all(|w| w.is_string()), "{args:?}: {v}");
    }
}

/// A run that gives no usable result (exit 3) under `--json` still prints its document: the
/// status says why and `error` is the message; without `--json` nothing goes to stdout.
#[test]
fn a_run_without_a_usable_result_prints_its_document_under_json() {
    let hot = crate::scratch_file("hot_pid.toml", "[pid]\nkp = 30.0\n");
    let args = ["track", "--controller", "pid", "--freq", "50", "--params"];
    let mut json_args = args.to_vec();
    json_args.extend([hot.to_str().unwrap(), "--json"]);
    let (code, out, err) = run_cli(&json_args);
    assert_eq!(code, 3, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("one JSON object");
    assert_eq!(v["status"], "diverged", "{v}");
    assert_eq!(v["command"], "track");
    assert!(
        v["error"].as_str().unwrap().contains("tracking lost"),
        "{v}"
    );
    assert!(err.contains("tracking lost"), "{err}");
    let mut plain = args.to_vec();
    plain.push(hot.to_str().unwrap());
    let (code, out, _) = run_cli(&plain);
    assert_eq!(code, 3);
    assert!(out.trim().is_empty(), "{out}");
    // a refused input (exit 1) is not a result: no document
    let (code, out, _) = run_cli(&["track", "--controller", "pid", "--freq", "0", "--json"]);
    assert_eq!(code, 1);
    assert!(out.trim().is_empty(), "{out}");
}

/// `controllers` lists the registry, one name per line, in its order; `generate` writes the
/// man page and completions that name every subcommand.
#[test]
fn controllers_list_the_registry_and_generate_knows_every_command() {
    use nanoservo::control::ControllerKind;
    let (code, out, _) = run_cli(&["controllers"]);
    assert_eq!(code, 0);
    let names: Vec<&str> = out.lines().collect();
    let registry: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
    assert_eq!(names, registry);
    let (code, man, _) = run_cli(&["generate", "man"]);
    assert_eq!(code, 0);
    assert!(
        man.starts_with(".ie") && man.contains(".TH nanoservo 1"),
        "{man:.200}"
    );
    let (code, bash, _) = run_cli(&["generate", "bash"]);
    assert_eq!(code, 0);
    for sub in [
        "track",
        "table1",
        "tune",
        "ensemble",
        "identify",
        "controllers",
        "generate",
    ] {
        assert!(man.contains(sub) && bash.contains(sub), "{sub}");
    }
    assert!(
        bash.contains("--design-model"),
        "flags come from the definitions"
    );
}
