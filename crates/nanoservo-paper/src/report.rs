//! `report.md`: the template `data/report_template.md` filled with what [`super::reproduce`]
//! computed. The template holds the prose; this file only formats numbers and tables into its
//! `{{placeholders}}`, and refuses to leave one unfilled.

use super::ablations::{self, AblationCell};
use super::figures::learning::{self, LearningData};
use super::figures::{
    EnsemblePoint, FrfSummary, LoopSummary, ReachingSummary, RobustnessPoint, fig4, fig6,
};
use super::plot::ticks::{self, TickFormat};
use super::ppfi_limit::PpfiLimit;
use super::precomputed::{Precomputed, SetKind, TunedFile};
use super::protocol::{FREQUENCIES_HZ, SHOWCASE_FREQ_HZ};
use super::table1::{self, Cell};
use nanoservo::analysis::{LawPlant, LawSensing, SampledLawReport, StabilityReport};
use nanoservo::control::{ControllerKind, Params, SensingMode};
use nanoservo::ident::Chirp;
use nanoservo::stage::{IDEAL_SENSING_RATE_HZ, StageConfig};
use std::fmt::Write as _;
use std::path::PathBuf;

/// One run of the printed order-10 law under measured sensing.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub(crate) struct Order10Run {
    /// Triangle frequency (Hz).
    pub(crate) freq_hz: f64,
    /// First-mode shift of the plant (%).
    pub(crate) mode1_shift_pct: f64,
    /// eq. (57) (%), `None` if the run failed.
    pub(crate) rms_pct: Option<f64>,
    /// eq. (58) (%).
    pub(crate) max_pct: Option<f64>,
    /// Why it failed.
    pub(crate) failure: Option<String>,
}

/// What [`reproduce::run`](super::reproduce::run) wrote ([`Outputs::files`]), and everything
/// the report quotes.
#[derive(Debug, Default)]
pub struct Outputs {
    /// Files written, in a fixed order.
    pub files: Vec<PathBuf>,
    /// Table 1, measured sensing.
    pub(crate) table_measured: Vec<Cell>,
    /// Table 1, ideal sensing.
    pub(crate) table_ideal: Vec<Cell>,
    /// Fig. 1B numbers.
    pub(crate) frf: Option<FrfSummary>,
    /// Each controller tuned on the stage: its cells (measured sensing, computed here).
    pub(crate) tuned_cells: Vec<Cell>,
    /// Each controller robust-tuned: its cells on the stage (computed here).
    pub(crate) robust_cells: Vec<Cell>,
    /// Fig. 4 numbers.
    pub(crate) reaching: Option<ReachingSummary>,
    /// Fig. 5: per surface `s_1 ..`, time of its peak after the first turn-around (µs).
    pub(crate) surface_peaks_us: Vec<f64>,
    /// Fig. 7 numbers.
    pub(crate) robustness: Vec<RobustnessPoint>,
    /// Fig. 7 over ensembles.
    pub(crate) ensemble_points: Vec<EnsemblePoint>,
    /// The ablations.
    pub(crate) ablations: Vec<AblationCell>,
    /// The sampled-loop analysis, `(law, report)`.
    pub(crate) sampled: Vec<(&'static str, SampledLawReport)>,
    /// The printed order-10 law under measured sensing.
    pub(crate) order10: Vec<Order10Run>,
    /// `1/B(s)` sections of the measured and ideal designs.
    pub(crate) inverse_b_sections: (usize, usize),
    /// The slowest pole of the `D^-μ1` operator's sections: `(|z|, Hz)`.
    pub(crate) oustaloup_slowest_pole: Option<(f64, f64)>,
    /// The chain-of-integrators stand-in: `(delay samples, spectral radius)` at the stage's
    /// rate.
    pub(crate) stand_in: Vec<(usize, f64)>,
    /// Why shipped results are stale (empty: current).
    pub(crate) stale: Vec<String>,
    /// Where `--retune` wrote the recomputed results.
    pub(crate) retuned_into: Option<PathBuf>,
    /// The loop figure's numbers (linear controllers).
    pub(crate) loops: Vec<LoopSummary>,
    /// The PPF+I paragraph's numbers.
    pub(crate) ppfi_limit: Option<PpfiLimit>,
    /// Section 4 numbers.
    pub(crate) stability: Option<StabilityReport>,
    /// The learned feedforward (beyond the paper).
    pub(crate) learning: Option<LearningData>,
    /// Wall seconds per step (the steps run concurrently).
    pub(crate) timings: Vec<(String, f64)>,
    /// Wall seconds from the start to the report.
    pub(crate) wall_s: f64,
    /// The loop's sample rate under measured sensing (Hz).
    pub(crate) loop_rate_hz: f64,
}

/// The title of the robust-tuned table.
pub(crate) fn robust_title(pre: &Precomputed) -> String {
    let r = pre.robust.robust.as_ref();
    format!(
        "Table 1, measured sensing, every controller robust-tuned (the 95th percentile over {} \
         stages at {} % spread of the mean MAX over 25, 50, 100 Hz, {} evaluations, from the \
         paper's parameters)",
        r.map_or(0, |r| r.samples),
        r.map_or(0.0, |r| r.spread_pct),
        pre.robust.budget
    )
}

fn pct(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.2}"))
}

fn knob_rows(file: &TunedFile) -> String {
    let mut s = String::new();
    for set in &file.set {
        for (name, v1) in &set.knobs {
            let v0 = set.start.get(name).copied().unwrap_or(f64::NAN);
            let label = ControllerKind::from_name(&set.controller)
                .map_or(set.controller.as_str(), |k| k.label());
            let _ = writeln!(
                s,
                "| {label} | `{name}` | {} | {} |",
                sig(v0, 4),
                sig(*v1, 4)
            );
        }
    }
    s
}

/// The headline: each robust-tuned controller on the stage and over the evaluation ensemble.
fn headline(o: &Outputs, pre: &Precomputed, spread: f64) -> (String, String) {
    let mut s = String::from(
        "| controller | MAX 25 Hz | MAX 50 Hz | MAX 100 Hz | RMS 25 Hz | RMS 50 Hz | RMS 100 Hz | ensemble: holds | MAX median | MAX p95 | RMS p95 |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut ranked = Vec::new();
    for k in ControllerKind::ALL {
        if pre.robust.set_of(k).is_none() {
            continue;
        }
        let cells: Vec<&Cell> = o
            .robust_cells
            .iter()
            .filter(|c| c.controller == k)
            .collect();
        let _ = write!(s, "| {} |", k.label());
        if cells.is_empty() {
            s.push_str(&" failed on the stage |".repeat(6));
        }
        for pick_max in [true, false] {
            for c in &cells {
                match if pick_max { c.max_pct } else { c.rms_pct } {
                    Some(v) => {
                        let _ = write!(s, " {v:.2} |");
                    }
                    None => s.push_str(" does not hold |"),
                }
            }
        }
        match pre.summary(SetKind::Robust, k, spread) {
            Some(r) => {
                let _ = writeln!(
                    s,
                    " {:.1} % | {} | {} | {} |",
                    100.0 * r.fraction_stable,
                    pct(r.max_pct_median),
                    pct(r.max_pct_p95),
                    pct(r.rms_pct_p95)
                );
                if let Some(p) = r.max_pct_p95 {
                    ranked.push((k, p, r.fraction_stable));
                }
            }
            None => s.push_str(" - | - | - | - |\n"),
        }
    }
    ranked.sort_by(|a, b| a.1.total_cmp(&b.1));
    let order: Vec<String> = ranked
        .iter()
        .map(|(k, p, f)| format!("{} {p:.2} % (holds on {:.0} %)", k.label(), 100.0 * f))
        .collect();
    let summary = format!(
        "Ranked by the 95th-percentile MAX over the evaluation ensemble at {} Hz: {}.",
        pre.ensemble.freq_hz,
        order.join(", ")
    );
    (s, summary)
}

/// Every set and controller over the ensemble at `spread`.
fn ensemble_table(pre: &Precomputed, spread: f64) -> String {
    let mut s = String::from(
        "| controller | parameters | holds | MAX median | MAX p95 | RMS median | RMS p95 |\n|---|---|---|---|---|---|---|\n",
    );
    for k in ControllerKind::ALL {
        for set in SetKind::ALL {
            if let Some(r) = pre.summary(set, k, spread) {
                let _ = writeln!(
                    s,
                    "| {} | {} | {:.1} % | {} | {} | {} | {} |",
                    k.label(),
                    set.label(),
                    100.0 * r.fraction_stable,
                    pct(r.max_pct_median),
                    pct(r.max_pct_p95),
                    pct(r.rms_pct_median),
                    pct(r.rms_pct_p95)
                );
            }
        }
    }
    s
}

fn sampled_table(rows: &[(&str, SampledLawReport)]) -> String {
    let mut s = String::from(
        "| law | order, beta | plant | states from | delay | first mode | spectral radius | least damped poles |\n|---|---|---|---|---|---|---|---|\n",
    );
    for (law, r) in rows {
        let poles: Vec<String> = r
            .least_damped
            .iter()
            .take(2)
            .map(|p| format!("{:.0} Hz, zeta {:.4}", p.freq_hz, p.zeta))
            .collect();
        let _ = writeln!(
            s,
            "| {law} | {}, {:.0} us | {} | {} | {} | {:+} % | {:.6} ({}) | {} |",
            r.order,
            r.beta_s * 1e6,
            match r.plant {
                LawPlant::DesignModel => "design model",
                LawPlant::Stage => "stage",
            },
            match r.sensing {
                LawSensing::ExactStates => "exact states",
                LawSensing::Observer => "observer",
            },
            if r.delay_compensated {
                "compensated"
            } else {
                "1 sample"
            },
            r.mode1_shift_pct,
            r.spectral_radius,
            if r.stable { "stable" } else { "unstable" },
            if poles.is_empty() {
                "none below zeta 0.1".into()
            } else {
                poles.join("; ")
            }
        );
    }
    s
}

/// The printed law on its design model, exact states, no shift: `(compensated, one sample)`.
fn printed_pair<'a>(
    rows: &'a [(&str, SampledLawReport)],
) -> (Option<&'a SampledLawReport>, Option<&'a SampledLawReport>) {
    let find = |comp: bool| {
        rows.iter()
            .find(|(law, r)| {
                *law == "printed"
                    && r.plant == LawPlant::DesignModel
                    && r.sensing == LawSensing::ExactStates
                    && r.delay_compensated == comp
                    && r.mode1_shift_pct == 0.0
            })
            .map(|(_, r)| r)
    };
    (find(true), find(false))
}

fn order10_text(runs: &[Order10Run]) -> String {
    let mut s = String::from("| triangle | first mode | RMS % | MAX % |\n|---|---|---|---|\n");
    for r in runs {
        let _ = writeln!(
            s,
            "| {} Hz | {:+} % | {} | {} |",
            r.freq_hz,
            r.mode1_shift_pct,
            r.rms_pct
                .map_or_else(|| "failed".to_string(), |v| format!("{v:.2}")),
            match (&r.max_pct, &r.failure) {
                (Some(v), _) => format!("{v:.2}"),
                (None, Some(e)) => format!("failed: {e}"),
                (None, None) => "failed".into(),
            }
        );
    }
    s
}

/// The report's template.
const TEMPLATE: &str = include_str!("../data/report_template.md");

/// `template` with every `{{key}}` replaced by its value.
///
/// # Panics
/// A placeholder without a value, or a value without its placeholder: a mismatch between the
/// template and this file, which the tests catch.
fn fill(template: &str, values: &[(&str, String)]) -> String {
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

/// `v` to `sig` significant digits, in plain notation between 1e-3 and 1e5 and as
/// `m×10ⁿ` outside.
fn sig(v: f64, sig: usize) -> String {
    if !v.is_finite() {
        return "-".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let e = v.abs().log10().floor() as i32;
    if (-3..5).contains(&e) {
        let decimals = (sig as i32 - 1 - e).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        let m = v / 10f64.powi(e);
        let s = format!("{m:.prec$}", prec = sig.saturating_sub(1));
        ticks::label(
            s.parse::<f64>().unwrap_or(m) * 10f64.powi(e),
            TickFormat::Scientific,
        )
    }
}

/// `f` Hz or kHz.
fn hz(f: f64) -> String {
    if f >= 1000.0 {
        format!("{:.2} kHz", f / 1000.0)
    } else {
        format!("{f:.0} Hz")
    }
}

/// Per frequency, the controllers of `cells` ranked by `metric` (ascending), as
/// "25 Hz: proposed 0.79, PID 2.00 %; ...". Only controllers in the paper if `paper_only`.
fn ranking(cells: &[Cell], paper_only: bool, metric: impl Fn(&Cell) -> Option<f64>) -> String {
    let mut parts = Vec::new();
    for f in FREQUENCIES_HZ {
        let mut row: Vec<(f64, &str)> = cells
            .iter()
            .filter(|c| c.freq_hz == f && (!paper_only || c.controller.in_paper()))
            .filter_map(|c| metric(c).map(|m| (m, c.controller.label())))
            .collect();
        row.sort_by(|a, b| a.0.total_cmp(&b.0));
        let list: Vec<String> = row.iter().map(|(m, l)| format!("{l} {m:.2}")).collect();
        parts.push(format!("{f} Hz: {} %", list.join(", ")));
    }
    parts.join("; ")
}

/// Per frequency, the controller with the lowest `metric`: "25 Hz: proposed (0.79 %), ...".
fn best(cells: &[Cell], metric: impl Fn(&Cell) -> Option<f64>) -> String {
    FREQUENCIES_HZ
        .iter()
        .filter_map(|&f| {
            cells
                .iter()
                .filter(|c| c.freq_hz == f)
                .filter_map(|c| metric(c).map(|m| (m, c.controller.label())))
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(m, l)| format!("{f} Hz: {l} ({m:.2} %)"))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Range of ours over the paper's over a controller's printed cells, "0.59-1.33×".
fn ratio_range(cells: &[Cell], kind: ControllerKind) -> String {
    let ratios: Vec<f64> = cells
        .iter()
        .filter(|c| c.controller == kind)
        .flat_map(|c| {
            [
                c.paper_max_pct.zip(c.max_pct).map(|(p, v)| v / p),
                c.paper_rms_pct.zip(c.rms_pct).map(|(p, v)| v / p),
            ]
        })
        .flatten()
        .collect();
    let lo = ratios.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = ratios.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if ratios.is_empty() {
        "-".into()
    } else {
        format!("{lo:.2}-{hi:.2}×")
    }
}

/// The report for `o`, with the shipped (or recomputed) results `pre`.
pub(crate) fn render(
    params: &Params,
    stage: &StageConfig,
    o: &Outputs,
    pre: &Precomputed,
) -> String {
    let (comp, one) = printed_pair(&o.sampled);
    let mut v = provenance_values(o, pre);
    v.extend(comparison_values(o, pre));
    v.extend(sampled_values(params, o, comp, one));
    v.extend(table1_values(params, o, pre));
    v.push(("choices", choices(params, stage, comp, one)));
    v.extend(ppfi_values(params, o.ppfi_limit.as_ref()));
    v.extend(fig1b_values(o.frf.as_ref()));
    v.extend(fig4_values(o.reaching.as_ref()));
    v.extend(fig5_values(&o.surface_peaks_us));
    v.extend(fig6_values(&o.table_measured));
    v.extend(fig7_values(&o.robustness));
    v.push(("loop_table", loop_table(&o.loops)));
    v.extend(learning_values(o));
    v.push(("stability", stability(o.stability.as_ref())));
    v.push(("timings", timings(o)));
    fill(TEMPLATE, &v)
}

/// Where the shipped results came from, and the warning when they are stale.
fn provenance_values(o: &Outputs, pre: &Precomputed) -> Vec<(&'static str, String)> {
    let stale = if o.stale.is_empty() {
        String::new()
    } else {
        format!(
            "> **Warning: the shipped results are stale** (the code or its inputs changed since \
             they were computed); the tuned and ensemble figures below may not be what this \
             version computes. Regenerate them by the reproduction's retuning (README, \
             \"Shipped results\").\n\
             > {}\n",
            o.stale.join("; ")
        )
    };
    let provenance = match &o.retuned_into {
        Some(dir) => format!(
            "recomputed by this run (retuning) and written to `{}`",
            dir.display()
        ),
        None => format!(
            "read from the shipped `data/tuned/*.toml` (fingerprints {}, {}, {})",
            pre.tuned.inputs_hash, pre.robust.inputs_hash, pre.ensemble.inputs_hash
        ),
    };
    vec![("stale", stale), ("provenance", provenance)]
}

/// The fair comparison: the headline, the robust tuning's and the ensembles' settings, the
/// ensemble table and the ablations.
fn comparison_values(o: &Outputs, pre: &Precomputed) -> Vec<(&'static str, String)> {
    let spread = super::protocol::ENSEMBLE_SPREAD_PCT;
    let (headline_table, headline_summary) = headline(o, pre, spread);
    let robust = pre.robust.robust.as_ref();
    vec![
        ("headline_table", headline_table),
        ("headline_summary", headline_summary),
        ("robust_budget", pre.robust.budget.to_string()),
        (
            "robust_samples",
            robust.map_or(0, |r| r.samples).to_string(),
        ),
        (
            "robust_spread",
            robust.map_or(0.0, |r| r.spread_pct).to_string(),
        ),
        ("robust_seed", robust.map_or(0, |r| r.seed).to_string()),
        ("ensemble_samples", pre.ensemble.samples.to_string()),
        ("ensemble_seed", pre.ensemble.seed.to_string()),
        ("ensemble_spread", spread.to_string()),
        ("ensemble_freq", pre.ensemble.freq_hz.to_string()),
        (
            "ensemble_spreads",
            pre.ensemble
                .spreads_pct
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", "),
        ),
        ("ensemble_table", ensemble_table(pre, spread)),
        ("ablations", ablations::markdown(&o.ablations)),
    ]
}

/// The sampled loop of the sliding-mode laws: the printed law with the delay compensated
/// (`comp`) and with one sample of delay (`one`), its companions and the order-10 runs.
fn sampled_values(
    params: &Params,
    o: &Outputs,
    comp: Option<&SampledLawReport>,
    one: Option<&SampledLawReport>,
) -> Vec<(&'static str, String)> {
    let radius = |r: Option<&SampledLawReport>| {
        r.map_or("-".into(), |r| format!("{:.4}", r.spectral_radius))
    };
    let pole = |r: Option<&SampledLawReport>| {
        r.and_then(|r| r.least_damped.first())
            .map_or("-".into(), |p| {
                format!("{:.0} Hz, zeta {:.4}", p.freq_hz, p.zeta)
            })
    };
    let sampled_summary = format!(
        "The printed order-10 law (beta = {} us) on its 10th-order design model with exact states, sampled at {} kHz: \
         spectral radius {} with the delay compensated (least damped pair {}), {} with one sample of delay (least damped {}).",
        params.proposed.beta * 1e6,
        comp.map_or(0.0, |r| r.rate_hz / 1e3),
        radius(comp),
        pole(comp),
        radius(one),
        pole(one),
    );
    let stand_in = |d: usize| {
        o.stand_in
            .iter()
            .find(|x| x.0 == d)
            .map_or("-".into(), |x| format!("{:.1}", x.1))
    };
    vec![
        (
            "inverse_b",
            format!(
                "The `1/B(s)` filter of eq. (33) has {} sections in the measured-sensing design and {} in the ideal one: \
                 every design model here is all-pole (`B = b0`), so it never runs.",
                o.inverse_b_sections.0, o.inverse_b_sections.1
            ),
        ),
        ("sampled_summary", sampled_summary),
        (
            "oustaloup_pole",
            o.oustaloup_slowest_pole.map_or(String::new(), |(m, f)| {
                format!(
                    "Radii near {m:.4} belong to the slowest section of the `D^-mu1` operator (its own pole at |z| = {m:.6}, \
                     {f:.2} Hz, the bottom of its band, nearly cancelled by its zero): the least damped oscillatory poles \
                     say more."
                )
            }),
        ),
        (
            "stand_in",
            format!(
                "The chain-of-integrators emulation that earlier stood for this analysis (`nanoservo analyze` still prints it, \
                 labelled as a stand-in) gives spectral radii of {} without delay and {} with one sample of delay at the \
                 stage's rate: the source of the earlier claim that the printed law cannot be sampled at 20 kHz. On the \
                 law's own design model the figures are {} and {} (above).",
                stand_in(0),
                stand_in(1),
                radius(comp),
                radius(one)
            ),
        ),
        ("sampled_table", sampled_table(&o.sampled)),
        ("order10", order10_text(&o.order10)),
    ]
}

/// Table 1 with the paper's gains in both sensing modes, its summaries against the paper,
/// and the auto-tuned table with the knobs of both tunings.
fn table1_values(params: &Params, o: &Outputs, pre: &Precomputed) -> Vec<(&'static str, String)> {
    let max = |c: &Cell| c.max_pct;
    let paper_max = |c: &Cell| c.paper_max_pct;
    let ratio = |kind| ratio_range(&o.table_measured, kind);
    vec![
        (
            "table1_measured",
            table1::markdown(&o.table_measured, &table1::title(SensingMode::Measured)),
        ),
        (
            "table1_ideal",
            table1::markdown(&o.table_ideal, &table1::title(SensingMode::Ideal)),
        ),
        ("measured_order", params.smc.measured_order.to_string()),
        ("loop_khz", (o.loop_rate_hz / 1e3).to_string()),
        ("ideal_mhz", (IDEAL_SENSING_RATE_HZ / 1e6).to_string()),
        ("t1_best_measured", best(&o.table_measured, max)),
        ("t1_best_paper", best(&o.table_measured, paper_max)),
        ("t1_ratio_pid", ratio(ControllerKind::Pid)),
        ("t1_ratio_ppfi", ratio(ControllerKind::Ppfi)),
        ("t1_ratio_lsmc", ratio(ControllerKind::Lsmc)),
        ("t1_ratio_proposed", ratio(ControllerKind::Fotsmc)),
        (
            "tuned_table",
            table1::markdown(&o.tuned_cells, &table1::tuned_title(pre.tuned.budget)),
        ),
        ("tuned_knobs", knob_rows(&pre.tuned)),
        ("robust_knobs", knob_rows(&pre.robust)),
        ("t1_best_tuned", best(&o.tuned_cells, max)),
        ("showcase_hz", SHOWCASE_FREQ_HZ.to_string()),
    ]
}

/// Fig. 6: the offset between its traces and the rankings of Table 1's MAX, ours and the
/// paper's.
fn fig6_values(table: &[Cell]) -> Vec<(&'static str, String)> {
    vec![
        ("f6_offset", fig6::OFFSET_UM.to_string()),
        ("f6_ranking", ranking(table, true, |c| c.max_pct)),
        (
            "f6_paper_ranking",
            ranking(table, true, |c| c.paper_max_pct),
        ),
    ]
}

/// The learned feedforward's table and its iterations (empty without it).
fn learning_values(o: &Outputs) -> Vec<(&'static str, String)> {
    vec![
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
    ]
}

/// The timings' table rows: each step's wall time (s) and the whole run's.
fn timings(o: &Outputs) -> String {
    let mut timings = String::new();
    for (name, t) in &o.timings {
        let _ = writeln!(timings, "| {name} | {t:.1} |");
    }
    let _ = writeln!(
        timings,
        "| whole run, up to this report | {:.1} |",
        o.wall_s
    );
    timings
}

fn ppfi_values(params: &Params, l: Option<&PpfiLimit>) -> Vec<(&'static str, String)> {
    let Some(l) = l else {
        return vec![];
    };
    let lag = |kv: f64| format!("{:.2}", 200.0 * l.freq_hz / kv);
    let c0 = params.ppf_i.num3()[2] / params.ppf_i.den3()[2];
    vec![
        ("pl_rms", format!("{:.2}", l.paper_rms_pct)),
        ("pl_freq", l.freq_hz.to_string()),
        ("pl_kv", format!("{:.0}", l.kv_needed_per_s)),
        ("pl_ki", sig(params.ppf_i.ki, 4)),
        ("pl_c0", format!("{c0:.3}")),
        ("pl_g_needed", format!("{:.3}", l.g_needed)),
        (
            "pl_fraction",
            format!("{:.0}", 100.0 * l.g_needed / l.g_limit),
        ),
        ("pl_g_limit", format!("{:.3}", l.g_limit)),
        ("pl_pair_hz", format!("{:.0}", l.pair_at_needed.0)),
        ("pl_pair_zeta", sig(l.pair_at_needed.1, 2)),
        ("pl_g_best", format!("{:.3}", l.g_best)),
        ("pl_best_zeta", format!("{:.2}", l.damping_best)),
        ("pl_kv_best", format!("{:.0}", l.kv_best_per_s)),
        ("pl_rms_best", lag(l.kv_best_per_s)),
        ("pl_g_stage", format!("{:.3}", l.g_stage)),
        ("pl_kv_stage", format!("{:.0}", l.kv_stage_per_s)),
        ("pl_rms_stage", lag(l.kv_stage_per_s)),
        ("pl_g_pid", format!("{:.3}", l.g_pid_needed)),
    ]
}

fn fig1b_values(f: Option<&FrfSummary>) -> Vec<(&'static str, String)> {
    let Some(f) = f else {
        return vec![];
    };
    let c = Chirp::paper();
    vec![
        (
            "f1_chirp",
            format!("{}-{} Hz, {} V", c.fmin_hz, c.fmax_hz, c.amplitude_v),
        ),
        ("f1_points", f.points_shown.to_string()),
        ("f1_poles", f.poles_zeros.0.to_string()),
        ("f1_zeros", f.poles_zeros.1.to_string()),
        (
            "f1_model_resid",
            format!("{:.3}", f.median_model_residual_pct),
        ),
        (
            "f1_truth_resid",
            format!("{:.3}", f.median_truth_residual_pct),
        ),
        (
            "f1_phase_resid",
            format!("{:.2}", f.max_model_phase_residual_deg),
        ),
        (
            "f1_median",
            format!("{:.2}", 100.0 * f.median_rel_error_vs_truth),
        ),
        ("f1_max", format!("{:.2}", 100.0 * f.max_rel_error_vs_truth)),
        ("f1_mode", format!("{:.1}", f.first_mode_hz)),
    ]
}

fn fig4_values(r: Option<&ReachingSummary>) -> Vec<(&'static str, String)> {
    let Some(r) = r else {
        return vec![];
    };
    let ms = |t: Option<f64>| {
        t.map_or(format!("not within {:.0} ms", 1e3 * r.t_end_s), |t| {
            format!("{:.1} ms", 1e3 * t)
        })
    };
    let mut table = String::new();
    for ((name, t), end) in r.settle_s.iter().zip(&r.final_abs_s) {
        let _ = writeln!(
            table,
            "| {} | {} | {} |",
            name.replace('|', "\\|"),
            ms(*t),
            ticks::label(*end, TickFormat::Scientific)
        );
    }
    // the paper's four laws: the proposed one and the three integer-order ones
    let paper_laws = &r.settle_s[..r.settle_s.len().min(fig4::PAPER_LAWS)];
    let time = |t: &Option<f64>| t.unwrap_or(f64::INFINITY);
    let proposed = time(&paper_laws[fig4::PROPOSED].1);
    let slower = paper_laws
        .iter()
        .filter(|(_, t)| time(t) > proposed)
        .count();
    let faster = paper_laws
        .iter()
        .filter(|(_, t)| time(t) < proposed)
        .count();
    let others: Vec<String> = paper_laws
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != fig4::PROPOSED)
        .map(|(_, (n, t))| format!("{} in {}", n.split(' ').next().unwrap_or(n), ms(*t)))
        .collect();
    let end = ticks::label(r.final_abs_s[fig4::PROPOSED], TickFormat::Scientific);
    let verdict = if slower == 0 && faster > 0 {
        format!(
            "settles slowest of the four: it has not reached `1e-6 s(0)` after {:.0} ms (`|s|` = {end} then), while {} settle",
            1e3 * r.t_end_s,
            others.join(", ")
        )
    } else if faster == 0 {
        format!(
            "settles fastest of the four, as the paper says ({}; the others {})",
            ms(paper_laws[fig4::PROPOSED].1),
            others.join(", ")
        )
    } else {
        format!(
            "settles in {}, after {faster} of the other three ({})",
            ms(paper_laws[fig4::PROPOSED].1),
            others.join(", ")
        )
    };
    vec![
        ("f4_s0", r.s0.to_string()),
        ("f4_t_end", format!("{:.0}", 1e3 * r.t_end_s)),
        ("f4_dt_us", format!("{}", 1e6 * r.dt_s)),
        ("f4_bound56", format!("{:.1}", 1e3 * r.bound_56_s)),
        ("f4_lemma3", format!("{:.1}", 1e3 * r.bound_lemma3_s)),
        ("f4_table", table),
        ("f4_verdict", verdict),
        (
            "f4_as_proved",
            r.settle_s
                .get(fig4::AS_PROVED)
                .map_or("-".into(), |(_, t)| ms(*t)),
        ),
    ]
}

fn fig5_values(peaks_us: &[f64]) -> Vec<(&'static str, String)> {
    let n = peaks_us.len();
    let order = if peaks_us.windows(2).all(|w| w[0] >= w[1]) {
        "the surfaces return one after another from the last to the first, as the recursive \
         manifold (19) prescribes and as the paper's Fig. 5A shows"
    } else {
        "the surfaces do not return strictly from the last to the first, unlike the paper's \
         Fig. 5A"
    };
    vec![
        ("f5_last", n.to_string()),
        (
            "f5_first_peak",
            peaks_us.last().map_or("-".into(), |t| format!("{t:.0}")),
        ),
        (
            "f5_last_peak",
            peaks_us.first().map_or("-".into(), |t| format!("{t:.0}")),
        ),
        ("f5_order", order.into()),
    ]
}

fn fig7_values(points: &[RobustnessPoint]) -> Vec<(&'static str, String)> {
    let mine: Vec<&RobustnessPoint> = points
        .iter()
        .filter(|p| p.controller == ControllerKind::Fotsmc)
        .collect();
    let nominal = mine.iter().find(|p| p.increment_pct == 0.0);
    let worst = mine
        .iter()
        .filter_map(|p| p.max_pct)
        .fold(f64::NEG_INFINITY, f64::max);
    let largest = points
        .iter()
        .map(|p| p.increment_pct)
        .fold(f64::NEG_INFINITY, f64::max);
    let diverged: Vec<String> = points
        .iter()
        .filter(|p| p.max_pct.is_none())
        .map(|p| {
            format!(
                "{} diverged at +{} %",
                p.controller.label(),
                p.increment_pct
            )
        })
        .collect();
    let du = mine
        .iter()
        .filter_map(|p| p.du_max_mv)
        .fold(f64::NEG_INFINITY, f64::max);
    let f = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
    let mut table = String::new();
    for p in points {
        let _ = writeln!(
            table,
            "| {} | +{} % | {} | {} | {} |",
            p.controller.label(),
            p.increment_pct,
            p.max_pct.map_or("diverged".into(), |v| format!("{v:.2}")),
            f(p.rms_pct),
            f(p.u_pp_v)
        );
    }
    vec![
        ("f7_nominal", f(nominal.and_then(|p| p.max_pct))),
        ("f7_worst", format!("{worst:.2}")),
        ("f7_largest", format!("+{largest}")),
        (
            "f7_diverged",
            if diverged.is_empty() {
                "no controller diverged".into()
            } else {
                diverged.join(", ")
            },
        ),
        ("f7_du", format!("{du:.0}")),
        ("f7_upp", f(nominal.and_then(|p| p.u_pp_v))),
        ("robustness", table),
    ]
}

fn loop_table(loops: &[LoopSummary]) -> String {
    let mut s = String::new();
    for l in loops {
        let r = &l.report;
        let gm = match (r.gain_margin_db, r.gain_margin_hz) {
            (Some(m), Some(f)) => format!("{m:.1} dB at {}", hz(f)),
            _ => "none".into(),
        };
        let pm = match (r.phase_margin_deg, r.phase_margin_hz) {
            (Some(m), Some(f)) => format!("{m:.1}° at {}", hz(f)),
            _ => "none".into(),
        };
        let _ = writeln!(
            s,
            "| {} | {gm} | {pm} | {:.1} dB at {} | {:.4} |",
            l.controller.label(),
            l.sensitivity_peak_db,
            hz(l.sensitivity_peak_hz),
            r.spectral_radius
        );
    }
    s
}

fn stability(r: Option<&StabilityReport>) -> String {
    r.map_or(String::new(), |r| {
        format!(
            "## Stability numbers (section 4)\n\n- `phi1'` (49): {:.2} (`lambda-check = 1`), {:.2} (`= lambda1/lambda2`); `phi2'` without disturbance: {:.3}\n\
             - TDE error bound `Delta-bar` = {} m/s^{} ({})\n\
             - convergence region (54): `|s_{}| <= {} m` (largest `|s_{}|` seen in that run, turn-arounds included: {})\n\
             - settling-time bound (56): {} without disturbance; {} to twice the region with `Delta-bar`\n",
            r.phi1_prime[0],
            r.phi1_prime[1],
            r.phi2_prime_nominal,
            sig(r.delta_bar, 3),
            r.order,
            r.delta_bar_source,
            r.order - 1,
            sig(r.convergence_radius_m, 3),
            r.order - 1,
            r.observed_max_surface_m
                .map_or("-".into(), |v| format!("{} m", sig(v, 3))),
            r.settling_time_bound_s
                .map_or("-".into(), |v| format!("{:.1} ms", 1e3 * v)),
            r.settling_time_to_twice_region_s
                .map_or("-".into(), |v| format!("{:.1} ms", 1e3 * v)),
        )
    })
}

/// The choices made where the paper is silent, with their reasons, every value read from
/// the parameters and the stage (so the section cannot disagree with what ran).
fn choices(
    params: &Params,
    stage: &StageConfig,
    compensated: Option<&SampledLawReport>,
    one_sample: Option<&SampledLawReport>,
) -> String {
    let t = &stage.timing;
    let a = &stage.amplifier;
    let first_mode = stage
        .mechanics
        .modes
        .iter()
        .map(|m| m.freq_hz)
        .fold(f64::INFINITY, f64::min);
    let sm = &params.smc;
    let pr = &params.proposed;
    let n10 = pr.p.len() + 1;
    let radius = |r: Option<&SampledLawReport>| {
        r.map_or("-".to_string(), |r| format!("{:.4}", r.spectral_radius))
    };
    let least = |r: Option<&SampledLawReport>| {
        r.and_then(|r| r.least_damped.first())
            .map_or("-".to_string(), |p| {
                format!("{:.0} Hz, zeta {:.3}", p.freq_hz, p.zeta)
            })
    };
    let r = &params.reference;
    let unit = |u: f64| match u {
        1.0 => "metres".to_string(),
        1e-6 => "micrometres".to_string(),
        1e-9 => "nanometres".to_string(),
        u => format!("units of {u} m"),
    };
    format!(
        "## Choices where the paper is silent\n\n\
- **Stage** (`data/reference_stage.toml`): {first_mode} Hz first mode, {} kHz, amplifier gain {}, {}-{} V, {}-bit converters as printed; higher modes, amplifier and sensor bandwidths from the hardware class; {} of computational delay; `G(0)`, hysteresis and first-mode damping calibrated on the PID and PPF+I cells of Table 1 only.\n\
- **Linear benchmarks**: gains in sensor volts; PID derivative filtered at {} Hz (plain Tustin keeps the printed `kd`); PPF in positive feedback on the measured position with the integral around it; anti-windup by conditional integration.\n\
- **Units of the sliding-mode parameters**: {} for the paper's order-{n10} law; {} for the deployable order-{} design (`phi2 |s|^(3/7)` is not scale-invariant).\n\
- **Ideal sensing**: true derivative states of the design model simulated as the plant (stage hysteresis, limits, converters, noise), at {} MHz without computational delay, the setting of the paper's analysis. At {} kHz the order-{n10} law with `beta = {} us` holds on its design model with exact states only with the delay compensated (closed-loop spectral radius {}, least damped pair {}), and not with one sample of delay (radius {}): the sampled-loop analysis above.\n\
- **Measured sensing**: order {} (the first mode), observer on `1/A(s)` with a disturbance state and the delay line, steady-state Kalman gain, one-sample prediction; `beta = {} us`; observer disturbance step {} nm per sample.\n\
- **Design model**: the stage's mechanics as an all-pole model; pole pairs that nearly cancel against a zero pair become damped pairs.\n\
- **Fractional integrals**: Oustaloup, FOMCON convention, `N = {}` over {}-{} Hz, section by section (Tustin prewarped per section); Grünwald-Letnikov as the cross-check.\n\
- **LSMC**: surface `sum binom(n-1, i) beta^i e^(i)` (the proposed manifold's linear part), the same sensing, TDE and inverse hysteresis; switching `{} s + {} sign(s)` as printed.\n\
- **Reference**: triangle of {} um peak ({} um peak-to-peak) about the operating point; metrics over {} periods after {} warm-up periods, on the measured position.\n\
- **Robustness**: the paper's \"disturbance increment\" multiplies the first mode's frequency and damping; controllers stay designed for the nominal stage. Ensembles draw every parameter of the stage (`analysis::ensemble`); the robust tuning and the evaluation ensembles use different seeds.\n\
- **Fair comparison**: every controller robust-tuned with the same search, budget and objective (the 95th-percentile MAX over an ensemble), from the paper's parameters; the results that take minutes are shipped in `data/tuned/` with the fingerprint of their inputs and regenerated by the reproduction's retuning.\n\
- **IRC+I** (beyond the paper): integral resonant control (Aphale, Fleming & Moheimani 2007) with a PI tracking loop whose zero can cancel the pole the damping loop induces (Russell, Fleming & Aphale 2014); design rule `D = -1.25 G(0)` at the highest hysteresis slope.\n",
        t.sample_rate_hz / 1e3,
        a.gain_v_per_v,
        a.min_output_v,
        a.max_output_v,
        stage.dac.bits,
        match t.computational_delay_samples {
            1 => "one sample".to_string(),
            n => format!("{n} samples"),
        },
        params.pid.derivative_cutoff_hz,
        unit(sm.ideal_position_unit_m),
        unit(sm.measured_position_unit_m),
        sm.measured_order,
        IDEAL_SENSING_RATE_HZ / 1e6,
        t.sample_rate_hz / 1e3,
        pr.beta * 1e6,
        radius(compensated),
        least(compensated),
        radius(one_sample),
        sm.measured_order,
        sm.measured_beta * 1e6,
        sm.observer_disturbance_step_nm,
        sm.oustaloup_n,
        sm.oustaloup_band_hz[0],
        sm.oustaloup_band_hz[1],
        params.lsmc.k_linear,
        params.lsmc.k_switch,
        r.amplitude_um,
        2.0 * r.amplitude_um,
        r.measure_periods,
        r.warmup_periods,
    )
}
