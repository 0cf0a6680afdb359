//! Ablations: the proposed controller with one ingredient removed or replaced at a time, and
//! the LSMC read both ways, at Table 1's frequencies in both sensing modes.

use super::protocol::{FREQUENCIES_HZ, SEED};
use super::table1::Cell;
use nanoservo::control::fotsmc::ReachingLawChoice;
use nanoservo::control::smc::DisturbanceChoice;
use nanoservo::control::{ControllerKind, LoopBuilder, Params, SensingMode};
use nanoservo::error::Result;
use nanoservo::sim::RunSpec;
use nanoservo::stage::StageConfig;
use rayon::prelude::*;
#[cfg(feature = "figures")]
use std::fmt::Write as _;

/// One variant.
#[derive(Clone, Copy, Debug)]
pub struct Ablation {
    /// Short name (the CSV's `variant`).
    pub name: &'static str,
    /// The controller it modifies.
    pub controller: ControllerKind,
    /// What it changes, in one line (the report's explanation).
    pub what: &'static str,
    /// The change (`None`: the controller as in Table 1, whose cells are reused).
    pub(crate) apply: Option<fn(&mut Params)>,
    /// Only under measured sensing (it needs the observer).
    pub(crate) measured_only: bool,
}

/// The variants, in the report's order.
pub const ABLATIONS: [Ablation; 9] = [
    Ablation {
        name: "proposed",
        controller: ControllerKind::Fotsmc,
        what: "the proposed controller as in Table 1",
        apply: None,
        measured_only: false,
    },
    Ablation {
        name: "terminal-terms-off",
        controller: ControllerKind::Fotsmc,
        what: "alpha = 1e-12: the manifold (19) without its terminal terms, i.e. the LSMC's linear surface",
        apply: Some(|p| p.proposed.alpha = 1e-12),
        measured_only: false,
    },
    Ablation {
        name: "integer-order-reaching",
        controller: ControllerKind::Fotsmc,
        what: "mu1 = mu2 = 0: the reaching law (23) without its fractional integrals, i.e. the fast fixed-time law (28)",
        apply: Some(|p| p.proposed.reaching_law = ReachingLawChoice::Integer),
        measured_only: false,
    },
    Ablation {
        name: "phi2-zero",
        controller: ControllerKind::Fotsmc,
        what: "phi2 = 0: the reaching law keeps only its phi1 D^-mu1 sig(s)^lambda-check term",
        apply: Some(|p| p.proposed.phi2 = 0.0),
        measured_only: false,
    },
    Ablation {
        name: "observer-estimate-for-tde",
        controller: ControllerKind::Fotsmc,
        what: "the observer's current disturbance estimate in place of the TDE (12), which under measured sensing is that estimate one sample old",
        apply: Some(|p| p.smc.disturbance_estimate = DisturbanceChoice::Observer),
        measured_only: true,
    },
    Ablation {
        name: "no-disturbance-estimate",
        controller: ControllerKind::Fotsmc,
        what: "no lumped-disturbance compensation at all (the TDE term of eq. 32 set to 0)",
        apply: Some(|p| p.smc.disturbance_estimate = DisturbanceChoice::Off),
        measured_only: false,
    },
    Ablation {
        name: "inverse-hysteresis-off",
        controller: ControllerKind::Fotsmc,
        what: "no inverse Bouc-Wen feedforward (Fig. 3): the hysteresis is left to the TDE",
        apply: Some(|p| p.smc.inverse_hysteresis = false),
        measured_only: false,
    },
    Ablation {
        name: "lsmc-printed-rate",
        controller: ControllerKind::Lsmc,
        what: "the LSMC as in Table 1: \"2 s + 0.05 sign(s)\" read as a reaching rate of 2 /s",
        apply: None,
        measured_only: false,
    },
    Ablation {
        name: "lsmc-rate-phi1",
        controller: ControllerKind::Lsmc,
        what: "the LSMC with its linear reaching rate at the proposed law's phi1 = 820 /s",
        apply: Some(|p| p.lsmc.k_linear = p.proposed.phi1),
        measured_only: false,
    },
];

/// One ablation cell.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub(crate) struct AblationCell {
    /// Variant name.
    pub(crate) variant: &'static str,
    /// Controller.
    pub(crate) controller: ControllerKind,
    /// Sensing mode.
    pub(crate) sensing: SensingMode,
    /// Triangle frequency (Hz).
    pub(crate) freq_hz: f64,
    /// eq. (57) (%), `None` when not applicable or the loop failed.
    pub(crate) rms_pct: Option<f64>,
    /// eq. (58) (%).
    pub(crate) max_pct: Option<f64>,
    /// `ok`, `not applicable` or why the run failed.
    pub(crate) status: String,
}

/// Every variant at Table 1's frequencies in both sensing modes (in parallel), reusing the
/// Table 1 cells (`table`, both modes) for the unmodified controllers when given.
///
/// # Errors
/// A variant cannot be built (a loop that fails is a result, not an error).
pub(crate) fn run(
    params: &Params,
    stage: &StageConfig,
    table: Option<&[Cell]>,
) -> Result<Vec<AblationCell>> {
    run_where(params, stage, table, &|_, _| true)
}

/// [`run`] for the cells `keep(variant, sensing)` selects.
///
/// # Errors
/// As [`run`].
pub(crate) fn run_where(
    params: &Params,
    stage: &StageConfig,
    table: Option<&[Cell]>,
    keep: &(dyn Fn(&Ablation, SensingMode) -> bool + Sync),
) -> Result<Vec<AblationCell>> {
    let jobs: Vec<(usize, SensingMode, f64)> = (0..ABLATIONS.len())
        .flat_map(|a| {
            SensingMode::ALL
                .into_iter()
                .flat_map(move |s| FREQUENCIES_HZ.into_iter().map(move |f| (a, s, f)))
        })
        .filter(|&(a, s, _)| keep(&ABLATIONS[a], s))
        .collect();
    jobs.par_iter()
        .map(|&(a, sensing, freq_hz)| {
            let ab = &ABLATIONS[a];
            let cell = |rms_pct, max_pct, status: String| AblationCell {
                variant: ab.name,
                controller: ab.controller,
                sensing,
                freq_hz,
                rms_pct,
                max_pct,
                status,
            };
            if ab.measured_only && sensing == SensingMode::Ideal {
                return Ok(cell(None, None, "not applicable".into()));
            }
            let reused = table.and_then(|t| {
                t.iter().find(|c| {
                    ab.apply.is_none()
                        && c.controller == ab.controller
                        && c.sensing == sensing
                        && c.freq_hz == freq_hz
                })
            });
            if let Some(c) = reused {
                return Ok(cell(c.rms_pct, c.max_pct, "ok".into()));
            }
            let mut p = params.clone();
            if let Some(apply) = ab.apply {
                apply(&mut p);
            }
            let lp = LoopBuilder::new(ab.controller, &p, stage)
                .sensing(sensing)
                .build()?;
            let spec = RunSpec {
                seed: SEED,
                ..RunSpec::triangle(&p.reference, freq_hz)
            };
            Ok(match lp.run(&spec) {
                Ok(o) => cell(
                    Some(o.metrics.rms_pct),
                    Some(o.metrics.max_pct),
                    "ok".into(),
                ),
                Err(e) => cell(None, None, format!("failed: {e}")),
            })
        })
        .collect()
}

/// `ablations.csv`.
#[cfg(feature = "figures")]
pub(crate) fn csv(cells: &[AblationCell]) -> String {
    let mut s = String::from("sensing,variant,controller,freq_hz,rms_pct,max_pct,status\n");
    let f = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.4}"));
    for c in cells {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},\"{}\"",
            c.sensing.name(),
            c.variant,
            c.controller.name(),
            c.freq_hz,
            f(c.rms_pct),
            f(c.max_pct),
            c.status.replace('"', "'")
        );
    }
    s
}

/// The report's table: one row per variant and sensing mode, MAX and RMS at each frequency,
/// and the variant's one-line explanation under it.
#[cfg(feature = "figures")]
pub(crate) fn markdown(cells: &[AblationCell]) -> String {
    let mut s = String::from("| variant | sensing |");
    for label in ["MAX", "RMS"] {
        for f in FREQUENCIES_HZ {
            let _ = write!(s, " {label} {f} Hz |");
        }
    }
    s.push_str("\n|---|---|");
    s.push_str(&"---|".repeat(2 * FREQUENCIES_HZ.len()));
    s.push('\n');
    for ab in &ABLATIONS {
        for sensing in SensingMode::ALL {
            let _ = write!(s, "| `{}` | {} |", ab.name, sensing.name());
            for pick_max in [true, false] {
                for f in FREQUENCIES_HZ {
                    let c = cells
                        .iter()
                        .find(|c| c.variant == ab.name && c.sensing == sensing && c.freq_hz == f);
                    let v = c.and_then(|c| if pick_max { c.max_pct } else { c.rms_pct });
                    match (v, c) {
                        (Some(v), _) => {
                            let _ = write!(s, " {v:.2} |");
                        }
                        (None, Some(c)) if c.status == "not applicable" => s.push_str(" n/a |"),
                        _ => s.push_str(" failed |"),
                    }
                }
            }
            s.push('\n');
        }
    }
    s.push('\n');
    for ab in &ABLATIONS {
        let _ = writeln!(s, "- `{}`: {}.", ab.name, ab.what);
    }
    s
}
