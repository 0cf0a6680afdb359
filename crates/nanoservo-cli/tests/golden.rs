//! Golden figures: the headline numbers of Table 1 (both sensing modes), the linearised loop
//! margins and `analyze`, pinned through the CLI's `--json`, so that a refactor that moves any
//! of them fails loudly. The runs are deterministic; the tolerance (1e-4 relative, 1e-7 on
//! spectral radii near 1) is far below the 1 % a real change moves a figure, and above the
//! last-bit noise of a reordered sum. The tuned and robust-tuned tables are pinned by
//! `tests/precomputed.rs` (every shipped figure recomputed to 1e-9).
//!
//! When a change is meant to move a figure: run the command in the failing message, update the
//! value here, and give the reason in the commit.

use crate::run_cli;
use serde_json::Value;

/// Relative tolerance of a pinned figure.
const REL: f64 = 1e-4;

fn json(args: &[&str]) -> Value {
    let (code, out, err) = run_cli(args);
    assert_eq!(code, 0, "nanoservo {}: {err}", args.join(" "));
    serde_json::from_str(&out).unwrap()
}

fn close(what: &str, got: f64, want: f64, rel: f64) -> Option<String> {
    ((got - want).abs() > rel * want.abs()).then(|| format!("{what}: {got} (pinned {want})"))
}

/// (controller, Hz, MAX %, RMS %) of `table1 --json`, measured sensing (the default).
const TABLE1_MEASURED: [(&str, f64, f64, f64); 18] = [
    ("pid", 25.0, 2.00388, 1.39709),
    ("pid", 50.0, 3.9385, 2.74603),
    ("pid", 100.0, 7.83499, 5.31249),
    ("ppfi", 25.0, 5.49978, 2.07675),
    ("ppfi", 50.0, 10.9575, 4.63379),
    ("ppfi", 100.0, 23.4071, 11.5158),
    ("lsmc", 25.0, 3.42936, 1.70117),
    ("lsmc", 50.0, 4.15006, 1.95658),
    ("lsmc", 100.0, 5.64188, 2.75573),
    ("fotsmc", 25.0, 0.792028, 0.330919),
    ("fotsmc", 50.0, 1.40853, 0.829885),
    ("fotsmc", 100.0, 2.63607, 1.94762),
    ("notch-pid", 25.0, 1.6265, 1.40695),
    ("notch-pid", 50.0, 3.20963, 2.78576),
    ("notch-pid", 100.0, 6.30367, 5.47745),
    ("irc", 25.0, 3.56722, 2.45668),
    ("irc", 50.0, 7.16873, 4.94313),
    ("irc", 100.0, 14.1047, 9.95172),
];

/// The same for `table1 --sensing ideal --json` (the sliding-mode laws at 1 MHz, order 10).
const TABLE1_IDEAL: [(&str, f64, f64, f64); 18] = [
    ("pid", 25.0, 2.16526, 1.33823),
    ("pid", 50.0, 4.20553, 2.70821),
    ("pid", 100.0, 8.21602, 5.32681),
    ("ppfi", 25.0, 5.56034, 2.0792),
    ("ppfi", 50.0, 11.0179, 4.6379),
    ("ppfi", 100.0, 23.4308, 11.5224),
    ("lsmc", 25.0, 1.41775, 0.345542),
    ("lsmc", 50.0, 3.50708, 0.568995),
    ("lsmc", 100.0, 6.20113, 1.24999),
    ("fotsmc", 25.0, 1.64607, 0.161973),
    ("fotsmc", 50.0, 3.25634, 0.455855),
    ("fotsmc", 100.0, 6.50631, 1.3008),
    ("notch-pid", 25.0, 1.78885, 1.34913),
    ("notch-pid", 50.0, 3.39442, 2.75089),
    ("notch-pid", 100.0, 6.61952, 5.4976),
    ("irc", 25.0, 3.65852, 2.45748),
    ("irc", 50.0, 7.20317, 4.94523),
    ("irc", 100.0, 14.2154, 9.96275),
];

fn check_table1(args: &[&str], pinned: &[(&str, f64, f64, f64)]) {
    let doc = json(args);
    let cells = doc["cells"].as_array().unwrap();
    assert_eq!(cells.len(), pinned.len(), "cells of `{}`", args.join(" "));
    let mut bad = Vec::new();
    for &(controller, hz, max, rms) in pinned {
        let cell = cells
            .iter()
            .find(|c| c["controller"] == controller && c["freq_hz"].as_f64() == Some(hz))
            .unwrap_or_else(|| panic!("no cell {controller} {hz} Hz"));
        let what = format!("{controller} {hz} Hz");
        bad.extend(close(
            &format!("{what} MAX"),
            cell["max_pct"].as_f64().unwrap(),
            max,
            REL,
        ));
        bad.extend(close(
            &format!("{what} RMS"),
            cell["rms_pct"].as_f64().unwrap(),
            rms,
            REL,
        ));
    }
    assert!(
        bad.is_empty(),
        "`nanoservo {}` moved:\n{}",
        args.join(" "),
        bad.join("\n")
    );
}

#[test]
fn table1_measured_sensing_is_pinned() {
    check_table1(&["table1", "--json"], &TABLE1_MEASURED);
}

#[test]
fn table1_ideal_sensing_is_pinned() {
    check_table1(&["table1", "--sensing", "ideal", "--json"], &TABLE1_IDEAL);
}

/// `track --json`'s `loop`: (controller, [GM dB, GM Hz, PM deg, PM Hz, spectral radius] at the
/// nominal slope, the same at the highest slope `d`).
#[test]
fn loop_margins_are_pinned() {
    type Margins = [f64; 5];
    let pinned: [(&str, Margins, Margins); 4] = [
        (
            "pid",
            [3.733507, 1653.035, 10.164455, 1255.613, 0.9700118],
            [2.818357, 1653.035, 8.576276, 1334.239, 0.9709964],
        ),
        (
            "ppfi",
            [2.402863, 307.7675, 39.406312, 154.5671, 0.9743245],
            [1.487713, 307.7675, 31.130921, 183.4891, 0.9851258],
        ),
        (
            "notch-pid",
            [7.539373, 2205.255, 73.014397, 920.5136, 0.9982109],
            [f64::NAN; 5],
        ),
        (
            "irc",
            [7.033597, 376.9597, 37.751218, 626.9830, 0.9767304],
            [f64::NAN; 5],
        ),
    ];
    let mut bad = Vec::new();
    for (controller, nominal, highest) in pinned {
        let v = json(&[
            "track",
            "--controller",
            controller,
            "--freq",
            "50",
            "--json",
        ]);
        let loops = v["loop"].as_object().unwrap();
        assert_eq!(loops.len(), 3, "{controller}: lowest, h = 0, highest slope");
        for (at, want) in [("slope_at_rest", nominal), ("highest_slope", highest)] {
            if want[0].is_nan() {
                continue;
            }
            let l = &loops[at];
            let names = [
                "gain_margin_db",
                "gain_margin_hz",
                "phase_margin_deg",
                "phase_margin_hz",
            ];
            for (name, w) in names.iter().zip(want) {
                bad.extend(close(
                    &format!("{controller} loop[{at}].{name}"),
                    l[name].as_f64().unwrap(),
                    w,
                    REL,
                ));
            }
            let r = l["spectral_radius"].as_f64().unwrap();
            // the notch-PID's least-damped pole is the first mode its notch nearly cancels (a
            // near-defective pair, radius exp(-zeta w T) = 0.99820): its eigenvalue moves by
            // the square root of rounding in the realisation (3e-7 between two equivalent
            // realisations of the same loop), so it is pinned to 1e-6
            let tol = if controller == "notch-pid" {
                1e-6
            } else {
                1e-7
            };
            if (r - want[4]).abs() > tol {
                bad.push(format!(
                    "{controller} loop[{at}].spectral_radius: {r} (pinned {})",
                    want[4]
                ));
            }
        }
    }
    assert!(bad.is_empty(), "margins moved:\n{}", bad.join("\n"));
}

/// `analyze --json`: section 4's numbers and the sampled loop's spectral radius in every case.
#[test]
fn analyze_is_pinned() {
    let v = json(&["analyze", "--json"]);
    let s = &v["stability"];
    let mut bad = Vec::new();
    for (name, want) in [
        ("convergence_radius_m", 1.1256398e-12),
        ("settling_time_bound_s", 0.070476895),
        ("settling_time_to_twice_region_s", 0.11703773),
        ("phi2_prime_nominal", 40.021318),
        ("observed_max_surface_m", 2.5552325e-7),
    ] {
        bad.extend(close(name, s[name].as_f64().unwrap(), want, REL));
    }
    // (law, plant, sensing, delay compensated, first-mode shift %, spectral radius)
    let pinned: [(&str, &str, &str, bool, f64, f64); 12] = [
        (
            "printed",
            "design-model",
            "exact-states",
            true,
            0.0,
            0.99948252,
        ),
        (
            "printed",
            "design-model",
            "exact-states",
            false,
            0.0,
            1.17851523,
        ),
        ("printed", "design-model", "observer", true, 0.0, 0.99999999),
        ("printed", "stage", "observer", false, 0.0, 1.17851530),
        (
            "shipped",
            "design-model",
            "exact-states",
            true,
            0.0,
            0.99948290,
        ),
        (
            "shipped",
            "design-model",
            "exact-states",
            false,
            0.0,
            0.99948286,
        ),
        ("shipped", "stage", "exact-states", true, 0.0, 1.48353279),
        ("shipped", "stage", "exact-states", false, 0.0, 1.69290105),
        ("shipped", "stage", "observer", true, 0.0, 0.99948290),
        (
            "printed",
            "design-model",
            "exact-states",
            true,
            5.0,
            1.05057384,
        ),
        (
            "printed",
            "design-model",
            "exact-states",
            true,
            10.0,
            1.10740161,
        ),
        (
            "printed",
            "design-model",
            "exact-states",
            true,
            -20.0,
            0.99948230,
        ),
    ];
    let cases = v["sampled_loop"].as_array().unwrap();
    for (law, plant, sensing, compensated, shift, radius) in pinned {
        let case = cases
            .iter()
            .find(|c| {
                c["law"] == law
                    && c["plant"] == plant
                    && c["sensing"] == sensing
                    && c["delay_compensated"] == compensated
                    && c["mode1_shift_pct"].as_f64() == Some(shift)
            })
            .unwrap_or_else(|| panic!("no case {law} {plant} {sensing} {compensated} {shift}"));
        let r = case["spectral_radius"].as_f64().unwrap();
        if (r - radius).abs() > 1e-7 {
            bad.push(format!(
                "{law} {plant} {sensing} compensated={compensated} shift {shift} %: radius {r} \
                 (pinned {radius})"
            ));
        }
    }
    assert!(
        bad.is_empty(),
        "`analyze --json` moved:\n{}",
        bad.join("\n")
    );
}
