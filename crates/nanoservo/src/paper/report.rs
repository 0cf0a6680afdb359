//! `report.md`: the template `data/report_template.md` filled with what [`super::reproduce`]
//! computed. The template holds the prose; this file only formats numbers and tables into its
//! `{{placeholders}}`, and refuses to leave one unfilled.

use super::figures::learning::{self, LearningData};
use super::figures::{FrfSummary, ReachingSummary, RobustnessPoint};
use super::protocol::SHOWCASE_FREQ_HZ;
use super::table1::{self, Cell, tuned_cells, tuned_title};
use crate::analysis::StabilityReport;
use crate::control::{ControllerKind, Params, SensingMode};
use crate::tune::Tuned;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Everything the report quotes.
#[derive(Debug, Default)]
pub struct Outputs {
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Table 1, measured sensing.
    pub table_measured: Vec<Cell>,
    /// Table 1, ideal sensing.
    pub table_ideal: Vec<Cell>,
    /// Fig. 1B numbers.
    pub frf: Option<FrfSummary>,
    /// Each controller auto-tuned (measured sensing).
    pub tuned: Vec<(ControllerKind, Tuned)>,
    /// Fig. 4 numbers.
    pub reaching: Option<ReachingSummary>,
    /// Fig. 7 numbers.
    pub robustness: Vec<RobustnessPoint>,
    /// Section 4 numbers.
    pub stability: Option<StabilityReport>,
    /// The learned feedforward (beyond the paper).
    pub learning: Option<LearningData>,
    /// Seconds per step.
    pub timings: Vec<(String, f64)>,
    /// Evaluations per controller in the auto-tuned row.
    pub tune_budget: usize,
}

/// The report's template.
pub const TEMPLATE: &str = include_str!("../../data/report_template.md");

/// `template` with every `{{key}}` replaced by its value.
///
/// # Panics
/// A placeholder without a value, or a value without its placeholder: a mismatch between the
/// template and this file, which the tests catch.
pub fn fill(template: &str, values: &[(&str, String)]) -> String {
    let mut s = template.to_string();
    for (key, value) in values {
        let tag = format!("{{{{{key}}}}}");
        assert!(s.contains(&tag), "the report template has no {tag}");
        s = s.replace(&tag, value);
    }
    assert!(
        !s.contains("{{"),
        "the report template has a placeholder without a value"
    );
    s
}

/// The report for `o`.
pub fn render(params: &Params, o: &Outputs) -> String {
    let tuned = tuned_cells(&o.tuned, &o.table_measured);
    let mut knobs = String::new();
    for (k, t) in &o.tuned {
        for (name, v0, v1) in &t.knobs {
            let _ = writeln!(knobs, "| {} | `{name}` | {v0:.4e} | {v1:.4e} |", k.name());
        }
    }
    let fig1b = o.frf.as_ref().map_or(String::new(), |f| {
        format!(
            "The paper's chirp (10-1500 Hz, 0.2 V at the amplifier input) on the virtual stage, whole-record FRF, \
             10 poles / 4 zeros by vector fitting: against the true plant the model is within {:.2} % (median) and \
             {:.2} % (max) over 10-1500 Hz; its first resonance is at {:.1} Hz.\n",
            100.0 * f.median_rel_error_vs_truth,
            100.0 * f.max_rel_error_vs_truth,
            f.first_mode_hz
        )
    });
    let mut fig4 = String::new();
    if let Some(r) = &o.reaching {
        let _ = writeln!(
            fig4,
            "From `s(0) = {}`; bound (56) = {:.1} ms, Lemma 3 bound for (27)-(28) = {:.1} ms.\n",
            r.s0,
            1e3 * r.bound_56_s,
            1e3 * r.bound_lemma3_s
        );
        fig4.push_str("| law | time to abs(s) < 1e-6 s(0) |\n|---|---|\n");
        for (name, t) in &r.settle_s {
            let _ = writeln!(
                fig4,
                "| {} | {} |",
                name.replace('|', "/"),
                t.map_or("not within 120 ms".to_string(), |t| format!(
                    "{:.1} ms",
                    1e3 * t
                ))
            );
        }
        fig4.push_str(
            "\nThe time-domain fractional law (Oustaloup, as section 3.1 says it was implemented) overshoots and decays \
             as a power law (fractional memory): it is not covered by (56), whose proof takes `D^-mu` with respect to \
             `|s|` (eq. 43). Read that way the law is integer-order with exponents `lambda-check + mu1` and \
             `lambda3/lambda4 + mu2`, and it does settle within (56).\n",
        );
    }
    let mut robustness = String::new();
    for p in &o.robustness {
        let f = |v: Option<f64>| v.map_or("diverged".to_string(), |v| format!("{v:.2}"));
        let _ = writeln!(
            robustness,
            "| {} | +{} % | {} | {} | {} |",
            p.controller.label(),
            p.increment_pct,
            f(p.max_pct),
            f(p.rms_pct),
            f(p.u_pp_v)
        );
    }
    let stability = o.stability.as_ref().map_or(String::new(), |r| {
        format!(
            "## Stability numbers (section 4)\n\n- `phi1'` (49): {:.2} (`lambda-check = 1`), {:.2} (`= lambda1/lambda2`); `phi2'` without disturbance: {:.3}\n\
             - TDE error bound `Delta-bar` = {:.3e} m/s^{} ({})\n\
             - convergence region (54): `|s_{}| <= {:.3e} m` (largest `|s_{}|` seen in that run, turn-arounds included: {})\n\
             - settling-time bound (56): {} without disturbance; {} to twice the region with `Delta-bar`\n",
            r.phi1_prime[0],
            r.phi1_prime[1],
            r.phi2_prime_nominal,
            r.delta_bar,
            r.order,
            r.delta_bar_source,
            r.order - 1,
            r.convergence_radius_m,
            r.order - 1,
            r.observed_max_surface_m
                .map_or("-".into(), |v| format!("{v:.3e} m")),
            r.settling_time_bound_s
                .map_or("-".into(), |v| format!("{:.1} ms", 1e3 * v)),
            r.settling_time_to_twice_region_s
                .map_or("-".into(), |v| format!("{:.1} ms", 1e3 * v)),
        )
    });
    let mut timings = String::new();
    for (name, t) in &o.timings {
        let _ = writeln!(timings, "| {name} | {t:.1} |");
    }
    fill(
        TEMPLATE,
        &[
            (
                "table1_measured",
                table1::markdown(&o.table_measured, &table1::title(SensingMode::Measured)),
            ),
            (
                "table1_ideal",
                table1::markdown(&o.table_ideal, &table1::title(SensingMode::Ideal)),
            ),
            ("measured_order", params.smc.measured_order.to_string()),
            (
                "tuned_table",
                table1::markdown(&tuned, &tuned_title(o.tune_budget)),
            ),
            ("tuned_knobs", knobs),
            ("fig1b", fig1b),
            ("fig4", fig4),
            ("showcase_hz", SHOWCASE_FREQ_HZ.to_string()),
            ("robustness", robustness),
            ("stability", stability),
            (
                "learning_table",
                o.learning
                    .as_ref()
                    .map_or(String::new(), |d| learning::markdown(d, &o.table_measured)),
            ),
            (
                "learn_iterations",
                o.learning
                    .as_ref()
                    .map_or(String::new(), |d| d.iterations.to_string()),
            ),
            ("choices", CHOICES.trim_start().to_string()),
            ("timings", timings),
        ],
    )
}

/// The choices made where the paper is silent, with their reasons (kept in one place so the
/// report and the README agree).
pub const CHOICES: &str = "
## Choices where the paper is silent

- **Stage** (`data/reference_stage.toml`): 716 Hz first mode, 20 kHz, gain 20, 0-200 V, 16-bit converters as printed; higher modes, amplifier and sensor bandwidths from the hardware class; one sample of computational delay; `G(0)`, hysteresis and first-mode damping calibrated on the PID and PPF+I cells of Table 1 only.
- **Linear benchmarks**: gains in sensor volts; PID derivative filtered at 5 kHz (plain Tustin keeps the printed `kd`); PPF in positive feedback on the measured position with the integral around it; anti-windup by conditional integration.
- **Units of the sliding-mode parameters**: SI (metres) for the paper's order-10 law; micrometres for the deployable order-2 design (`phi2 |s|^(3/7)` is not scale-invariant).
- **Ideal sensing**: true derivative states of the design model simulated as the plant (stage hysteresis, limits, converters, noise), at 1 MHz without computational delay: at 20 kHz the order-10 law with `beta = 35 us` cannot be sampled (ZOH emulation spectral radius 112 with exact states).
- **Measured sensing**: order 2 (the 716 Hz mode), observer on `1/A(s)` with a disturbance state and the delay line, steady-state Kalman gain, one-sample prediction; `beta = 125 us` keeps the order-10 surface bandwidth; observer disturbance step 5 nm per sample.
- **Design model**: the stage's mechanics as an all-pole model; pole pairs within 15 % of a zero pair become damped pairs (`zeta = 0.7`).
- **Fractional integrals**: Oustaloup, FOMCON convention, `N = 4` over 1 Hz-5 kHz, section by section (Tustin prewarped per section); Grünwald-Letnikov as the cross-check.
- **LSMC**: surface `sum binom(n-1, i) beta^i e^(i)` (the proposed manifold's linear part), the same sensing, TDE and inverse hysteresis; switching `2 s + 0.05 sign(s)` as printed.
- **Reference**: triangle of 2 um peak (4 um peak-to-peak) about the operating point; metrics over 4 periods after 6 warm-up periods, on the measured position.
- **Robustness**: the paper's \"disturbance increment\" multiplies the first mode's frequency and damping; controllers stay designed for the nominal stage.
";
