//! The documents of `--json`: one builder per result, shared by the CLI and the Python
//! package so that both give the same fields and figures. Pure data to [`serde_json::Value`];
//! nothing here runs anything or knows a flag.
//!
//! Every document has one shape ([`document`]): an object with the `command` that made it,
//! its `status` (`"ok"`: the result was computed; a run that could not give a usable result
//! has the status of [`failure`] instead) and its `warnings` (what could make the result
//! wrong), then the command's own fields.
//!
//! ```
//! use nanoservo::front::json;
//!
//! let doc = json::document("bench", serde_json::json!({"steps": 100000}), &[]);
//! assert_eq!(doc["status"], "ok");
//! assert_eq!(doc["command"], "bench");
//! assert!(doc["warnings"].as_array().unwrap().is_empty());
//! assert_eq!(doc["steps"], 100000);
//! ```

use super::design::Design;
use super::ensemble::EnsembleRequest;
use super::track::Tracked;
use crate::analysis::LoopReport;
use crate::analysis::ensemble::Ensemble;
use crate::error::Error;
use crate::ident::{HysteresisModel, IdentifiedModel, RecordSource};
use crate::learn::{self, LearnOutcome};
use crate::lti::C64;
use crate::tune::StartingPoint;
use serde_json::{Map, Value, json};

/// The document of `command`: `{"command", "status": "ok", "warnings", ...body}` (`body` an
/// object whose fields follow; its own `warnings`, if any, are replaced by `warnings`).
pub fn document(command: &str, body: Value, warnings: &[String]) -> Value {
    let mut obj = Map::new();
    obj.insert("command".into(), json!(command));
    obj.insert("status".into(), json!("ok"));
    obj.insert("warnings".into(), json!(warnings));
    if let Value::Object(fields) = body {
        for (k, v) in fields {
            if k != "warnings" {
                obj.insert(k, v);
            }
        }
    }
    Value::Object(obj)
}

/// The status of an error that means "valid input, unusable result" (the CLI's exit status
/// 3): `"diverged"` (the loop does not hold), `"no-solution"` (no feasible tuning, no fit),
/// `"unusable"` (a record or model that cannot be used); `None` for any other error (bad
/// input: no result was attempted).
pub fn failure_status(e: &Error) -> Option<&'static str> {
    match e {
        Error::Diverged { .. } => Some("diverged"),
        Error::NoSolution(_) => Some("no-solution"),
        Error::Unusable { .. } => Some("unusable"),
        _ => None,
    }
}

/// The document of a `command` whose run gave no usable result (see [`failure_status`]):
/// `{"command", "status", "error": the message, "warnings": []}`; `message` is the error as
/// the front end words it (the CLI names its flags).
pub fn failure(command: &str, e: &Error, message: &str) -> Option<Value> {
    let status = failure_status(e)?;
    let mut doc = document(command, json!({"error": message}), &[]);
    doc["status"] = json!(status);
    Some(doc)
}

/// A linearised loop's reports at the three hysteresis slopes, labelled: `lowest_slope`
/// (the least the element reaches), `slope_at_rest` (`d - α1`, at `h = 0`, what small
/// reversals about the operating point see) and `highest_slope` (`d`). For the symmetric
/// element the reference stage has, the lowest reachable slope is the slope at rest, so the
/// first two coincide.
pub fn labelled_margins(m: &[LoopReport; 3]) -> Value {
    json!({
        "lowest_slope": m[0],
        "slope_at_rest": m[1],
        "highest_slope": m[2],
    })
}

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

/// `nanoservo track --json` of `t` on the stage named `stage`, designed from `design`.
pub fn track(t: &Tracked, stage: &str, design: &Design) -> Value {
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
        "loop": t.margins.as_ref().map(labelled_margins),
        "stage": stage,
        "design_from": design.name,
        "design_model": t.design_model,
        "start": start(design.start.as_ref()),
    });
    if let (Some(l), Some(ls)) = (&t.learned, &s.learn) {
        obj["learning"] = learning(ls.kind, l);
    }
    let mut warnings = t.warnings.clone();
    if let Some(l) = &t.learned {
        warnings.extend(l.warnings());
    }
    document("track", obj, &warnings)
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
    let doc = json!({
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
    });
    document("identify", doc, &m.warnings)
}

/// `nanoservo identify-hysteresis --json` of an element identified from `origin`, read as
/// `source` says (`None`: arrays, no file; `m.warnings` holding the reader's warnings first).
pub fn hysteresis(m: &HysteresisModel, origin: &str, source: Option<&RecordSource>) -> Value {
    let p = m.params;
    let doc = json!({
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
    });
    document("identify-hysteresis", doc, &m.warnings)
}

/// `nanoservo ensemble --json` of `e`, run as `request` says around the stage named
/// `stage_name`, designed from `design`.
pub fn ensemble(
    request: &EnsembleRequest,
    stage_name: &str,
    design: &Design,
    e: &Ensemble,
) -> Value {
    let spec = request.spec();
    document(
        "ensemble",
        json!({
            "stage": stage_name,
            "design_from": design.name,
            "start": start(design.start.as_ref()),
            "samples": spec.samples,
            "spread_pct": spec.spread_pct,
            "seed": spec.seed,
            "extra_delay_pct": request.extra_delay_pct,
            "freqs_hz": request.freqs_hz,
            "sensing": "measured",
            "distributions": spec.distributions(),
            "statistics_over": "the stages on which the loop holds",
            "controllers": e.stats,
        }),
        &e.warnings,
    )
}
