//! Fig. 4: the reaching laws (23), (26)-(28) from the same initial value, with the
//! settling-time bound (56) marked; `|s|` on a log scale.

use super::super::plot::ticks::{self, TickFormat};
use super::super::plot::{Figure, GREY, Legend, Line, Panel, Series, VLine, palette};
use nanoservo::control::{Params, fotsmc};
use nanoservo::error::Result;
use nanoservo_core::smc::reaching::ReachingKind;
use nanoservo_core::smc::stability;

/// Integration step of the laws (s): explicit Euler at 1 µs.
const DT_S: f64 = 1e-6;
/// Length of the runs (s).
const T_END_S: f64 = 0.12;
/// Initial value of `s`.
const S0: f64 = 2.0;

/// The laws shown, with their legend labels.
const LAWS: [(ReachingKind, &str); 5] = [
    (
        ReachingKind::FractionalFastFixedTime,
        "(23) proposed: FO fast fixed-time (Oustaloup)",
    ),
    (ReachingKind::FiniteTime, "(26) IO finite-time"),
    (ReachingKind::FixedTime, "(27) IO fixed-time"),
    (ReachingKind::FastFixedTime, "(28) IO fast fixed-time"),
    (
        ReachingKind::FractionalAsProved,
        "(23) as proved: D^−μ taken in |s| (43)",
    ),
];

/// Index in [`ReachingSummary::settle_s`] of the proposed law as it runs (time domain).
pub(crate) const PROPOSED: usize = 0;
/// Index of the proposed law as the proof reads it.
pub(crate) const AS_PROVED: usize = 4;
/// The first this many laws are the four of the paper's Fig. 4.
pub(crate) const PAPER_LAWS: usize = 4;

/// Numbers behind Fig. 4.
#[derive(Clone, Debug, serde::Serialize)]
pub(crate) struct ReachingSummary {
    /// Initial value of `s`.
    pub(crate) s0: f64,
    /// Time for `|s|` to fall below `1e-6 |s0|` per law (`None`: not within the run).
    pub(crate) settle_s: Vec<(String, Option<f64>)>,
    /// `|s|` at the end of the run, per law.
    pub(crate) final_abs_s: Vec<f64>,
    /// Length of the run (s).
    pub(crate) t_end_s: f64,
    /// Integration step (s).
    pub(crate) dt_s: f64,
    /// Bound (56) (s).
    pub(crate) bound_56_s: f64,
    /// Lemma 3 bound for the integer-order fixed-time laws (s).
    pub(crate) bound_lemma3_s: f64,
}

/// What Fig. 4 plots: per law, `(t in ms, |s|)` every 50 µs.
#[derive(Clone, Debug)]
pub(crate) struct Fig4Data {
    /// `(label, t_ms, |s|)` per law.
    trajectories: Vec<(String, Vec<f64>, Vec<f64>)>,
    /// The printed law's parameters.
    printed: nanoservo::control::fotsmc::ProposedConfig,
    /// The numbers.
    pub(crate) summary: ReachingSummary,
}

/// Integrate each law from `S0`.
///
/// # Errors
/// The printed reaching-law parameters are refused.
pub(crate) fn compute(params: &Params) -> Result<Fig4Data> {
    let rp = fotsmc::reaching_params(params)?;
    let mut trajectories = Vec::new();
    let mut settle = Vec::new();
    let mut finals = Vec::new();
    for (kind, name) in LAWS {
        let mut law = fotsmc::reaching_law(kind, rp, &params.smc, DT_S)?;
        let (mut s, mut t) = (S0, 0.0);
        let (mut xs, mut ys) = (Vec::new(), Vec::new());
        let mut settled = None;
        let mut k = 0usize;
        while t < T_END_S {
            if k % 50 == 0 {
                xs.push(t * 1e3);
                ys.push(s.abs().max(1e-12));
            }
            if settled.is_none() && s.abs() < 1e-6 * S0 {
                settled = Some(t);
            }
            s += DT_S * law.rate(s);
            t += DT_S;
            k += 1;
        }
        settle.push((name.to_string(), settled));
        finals.push(s.abs());
        trajectories.push((name.to_string(), xs, ys));
    }
    let c2 = stability::phi2_prime(&rp, 0.0, 0.0, 1.0);
    let bound = stability::settling_time_bound(&rp, 1.0, c2).unwrap_or(f64::NAN);
    let lemma3 = stability::lemma3_bound(rp.phi1(), rp.lambda12(), rp.phi2(), rp.lambda34())
        .unwrap_or(f64::NAN);
    Ok(Fig4Data {
        trajectories,
        printed: params.proposed.clone(),
        summary: ReachingSummary {
            s0: S0,
            settle_s: settle,
            final_abs_s: finals,
            t_end_s: T_END_S,
            dt_s: DT_S,
            bound_56_s: bound,
            bound_lemma3_s: lemma3,
        },
    })
}

/// Line pattern and colour per law (the proposed law solid and thickest).
const LOOKS: [(usize, Line, u32); 5] = [
    (0, Line::Solid, 5),
    (1, Line::Dashed, 3),
    (2, Line::Dotted, 4),
    (3, Line::Solid, 3),
    (4, Line::Dashed, 4),
];

/// The figure: `|s|` against time on a log scale, the bounds as vertical lines.
pub(crate) fn figure(d: &Fig4Data) -> Figure {
    let s0 = d.summary.s0;
    let threshold = 1e-6 * s0;
    let mut panel = Panel {
        title: String::new(),
        x_label: "time (ms)".into(),
        y_label: "|s|".into(),
        y_log: true,
        // below 1e-7 s(0) only the Euler step's chatter remains
        y_range: Some((1e-7 * s0, 1e3 * s0)),
        legend: Legend::UpperRight,
        ..Panel::default()
    };
    for (i, (label, x, y)) in d.trajectories.iter().enumerate() {
        let (c, line, w) = LOOKS[i % LOOKS.len()];
        panel.series.push(
            Series::line(label.clone(), x.clone(), y.clone(), palette(c))
                .with_line(line)
                .with_width(w),
        );
    }
    if let Some((_, x, _)) = d.trajectories.first() {
        let t_end = x.last().copied().unwrap_or(0.0);
        panel.series.push(
            Series::line(
                format!(
                    "settled: |s| < {}",
                    ticks::label(threshold, TickFormat::LogPower)
                ),
                vec![0.0, t_end],
                vec![threshold, threshold],
                GREY,
            )
            .with_line(Line::Dotted)
            .with_width(2),
        );
    }
    let (bound, lemma3) = (d.summary.bound_56_s, d.summary.bound_lemma3_s);
    panel.vlines.push(VLine {
        x: 1e3 * bound,
        label: format!("bound (56): {:.1} ms", 1e3 * bound),
        color: palette(6),
        line: Line::Solid,
    });
    panel.vlines.push(VLine {
        x: 1e3 * lemma3,
        label: format!("Lemma 3 bound for (27)-(28): {:.1} ms", 1e3 * lemma3),
        color: palette(5),
        line: Line::Dashed,
    });
    let p = &d.printed;
    let lambda: Vec<String> = p.lambda.iter().map(u32::to_string).collect();
    panel.title = format!(
        "printed φ₁ = {}, φ₂ = {}, μ₁ = {}/{}, μ₂ = {}/{}, λ = {}; Euler at 1 µs",
        p.phi1,
        p.phi2,
        p.mu1[0],
        p.mu1[1],
        p.mu2[0],
        p.mu2[1],
        lambda.join(", ")
    );
    Figure {
        title: format!("Fig. 4 — the reaching laws from s(0) = {s0}"),
        key: vec![],
        panels: vec![panel],
        columns: 1,
        height: 1000,
    }
}
