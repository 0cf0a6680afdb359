//! The documents of `--json`: one builder per result, shared by the CLI and the Python
//! package so that both give the same fields and figures. Pure data to [`serde_json::Value`];
//! nothing here runs anything or knows a flag.

use crate::analysis::ensemble::{Ensemble, EnsembleSpec};
use crate::ident::{HysteresisModel, IdentifiedModel, RecordSource};
use crate::learn::{self, LearnOutcome};
use crate::lti::C64;
use crate::track::Tracked;
use crate::tune::StartingPoint;
use serde_json::{Value, json};

/// The `start` object: how the starting parameters were made (`None`: a parameter file was
/// given, or the design stage is the reference).
pub fn start(s: Option<&StartingPoint>) -> Value {
    match s {
        Some(s) => json!({
            "scaled_from_reference": true,
            "first_mode_ratio": s.scale.first_mode_ratio,
            "gain_ratio": s.scale.gain_ratio,
            "notes": s.notes,
        }),
        None => json!({"scaled_from_reference": false}),
    }
}

/// `nanoservo track --json` of `t` on the stage named `stage`, designed from the stage named
/// `design_from` with parameters started as `start` says.
pub fn track(
    t: &Tracked,
    stage: &str,
    design_from: &str,
    start_point: Option<&StartingPoint>,
) -> Value {
    let (s, out) = (&t.setup, &t.outcome);
    let mut obj = json!({
        "controller": s.controller.name(),
        "freq_hz": s.freq_hz,
        "rms_pct": out.metrics.rms_pct,
        "max_pct": out.metrics.max_pct,
        "rms_pct_true_position": out.metrics_true.rms_pct,
        "max_pct_true_position": out.metrics_true.max_pct,
        "reference": s.shape.name(),
        "amplitude_um": t.amplitude_um,
        "mode1_shift_pct": s.mode1_shift_pct,
        "window_periods": t.spec.measure_periods,
        "warmup_periods": t.spec.warmup_periods,
        "samples": out.samples,
        "seed": s.seed,
        "u_mean_v": out.u_mean_v,
        "u_pp_v": out.u_pp_v,
        "faults": out.faults,
        "sensing": s.sensing,
        "order": t.order,
        "loop": t.margins,
        "stage": stage,
        "design_from": design_from,
        "design_model": t.design_model,
        "start": start(start_point),
        "warnings": t.warnings,
    });
    if let (Some(l), Some(ls)) = (&t.learned, &s.learn) {
        obj["learning"] = learning(ls.kind, l);
    }
    obj
}

/// The `learning` object of `track --json`.
fn learning(kind: learn::LearnKind, l: &LearnOutcome) -> Value {
    let d = &l.design;
    let per =
        |f: fn(&learn::IterationStats) -> f64| -> Vec<f64> { l.iterations.iter().map(f).collect() };
    json!({
        "form": kind.name(),
        "iterations": l.iterations.len().saturating_sub(1),
        "gain": d.gain,
        "q_bandwidth_hz": d.q_bandwidth_hz,
        "q_bandwidth_auto": d.q_bandwidth_auto,
        "q_filter_taps": d.params.q_filter().taps().len(),
        "learning_filter_taps": d.l.taps().len(),
        "lead_samples": d.lead_samples,
        "model_source": l.model_source,
        "models": d.models,
        "convergence": {
            "condition": "|Q (1 - L P_cl)| < 1 at every bin of the period",
            "max_nominal": d.convergence.max_nominal,
            "max_worst": d.convergence.max_worst,
            "worst_hz": d.convergence.worst_hz,
            "worst_model": d.convergence.worst_model,
        },
        "max_pct_per_iteration": per(|s| s.max_pct),
        "rms_pct_per_iteration": per(|s| s.rms_pct),
        "feedforward_peak_v_per_iteration": per(|s| s.peak_feedforward_v),
        "feedforward_peak_v": l.peak_feedforward_v,
        "u_min_v": l.command_range_v.0,
        "u_max_v": l.command_range_v.1,
        "warnings": l.warnings(),
    })
}

/// Roots as `[re, im]` pairs (rad/s).
fn roots(v: &[C64]) -> Vec<[f64; 2]> {
    v.iter().map(|r| [r.re, r.im]).collect()
}

/// `nanoservo identify --json` of a model identified from `origin`, read as `source` says
/// (`None`: arrays, no file; `m.warnings` holding the reader's warnings first).
pub fn identify(m: &IdentifiedModel, origin: &str, source: Option<&RecordSource>) -> Value {
    json!({
        "poles": roots(m.zpk.poles()),
        "zeros": roots(m.zpk.zeros()),
        "gain": m.zpk.gain(),
        "dc_gain": m.zpk.eval(C64::new(0.0, 0.0)).re,
        "delay_samples": m.delay_samples,
        "sample_rate_hz": m.sample_rate_hz,
        "fmin_hz": m.fmin_hz,
        "fmax_hz": m.fmax_hz,
        "median_rel_error": m.fit.median_rel_error,
        "max_rel_error": m.fit.max_rel_error,
        "bands": m.fit.bands,
        "estimator": m.fit.estimator,
        "points": m.fit.points,
        "resolution_hz": m.fit.resolution_hz,
        "segment_len": m.fit.segment_len,
        "segments": m.fit.segments,
        "iterations": m.fit.iterations,
        "delay_candidates": m.fit.delay_candidates,
        "structures_tried": m.fit.structures,
        "order_threshold": m.fit.order_threshold,
        "cancelling_pairs": m.fit.cancelling_pairs,
        "record": origin,
        "record_format": source,
        "warnings": m.warnings,
    })
}

/// `nanoservo identify-hysteresis --json` of an element identified from `origin`, read as
/// `source` says (`None`: arrays, no file; `m.warnings` holding the reader's warnings first).
pub fn hysteresis(m: &HysteresisModel, origin: &str, source: Option<&RecordSource>) -> Value {
    let p = m.params;
    json!({
        "d": p.d(),
        "alpha1": p.alpha1(),
        "alpha2": p.alpha2(),
        "alpha3": p.alpha3(),
        "offset_v": m.offset_v,
        "u0_v": m.u0_v,
        "h0_v": m.h0_v,
        "rms_error_pct": m.fit.rms_error_pct,
        "max_error_pct": m.fit.max_error_pct,
        "output_range_v": m.fit.output_range_v,
        "input_range_v": m.fit.input_range_v,
        "points_used": m.fit.points_used,
        "evaluations": m.fit.evaluations,
        "population": m.fit.population,
        "generations": m.fit.generations,
        "seed": m.fit.seed,
        "record": origin,
        "record_format": source,
        "warnings": m.warnings,
    })
}

/// `nanoservo ensemble --json` of `e` around the stage named `stage_name`, designed from the
/// stage named `design_from` with parameters started as `start_point` says, at `freqs_hz`;
/// `extra_delay_pct` as given (the spec holds it as a probability).
pub fn ensemble(
    stage_name: &str,
    design_from: &str,
    start_point: Option<&StartingPoint>,
    spec: &EnsembleSpec,
    extra_delay_pct: f64,
    freqs_hz: &[f64],
    e: &Ensemble,
) -> Value {
    json!({
        "stage": stage_name,
        "design_from": design_from,
        "start": start(start_point),
        "samples": spec.samples,
        "spread_pct": spec.spread_pct,
        "seed": spec.seed,
        "extra_delay_pct": extra_delay_pct,
        "freqs_hz": freqs_hz,
        "sensing": "measured",
        "distributions": spec.distributions(),
        "statistics_over": "the stages on which the loop holds",
        "controllers": e.stats,
        "warnings": e.warnings,
    })
}
