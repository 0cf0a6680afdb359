//! Starting parameters on a stage other than the reference: the paper's scaled for it, then
//! backed off, controller by controller, until each loop holds.

use super::variants::robust_variants;
use crate::control::{ControllerKind, LoopBuilder, Params};
use crate::error::Result;
use crate::sim::RunSpec;
use crate::stage::StageConfig;
/// Triangle frequencies (Hz) at which a scaled sliding-mode start must hold.
pub const HOLD_CHECK_FREQS_HZ: [f64; 3] = [25.0, 50.0, 100.0];
/// Most back-off steps.
pub const MAX_BACK_OFF: usize = 12;

/// Starting parameters for a design stage.
#[derive(Clone, Debug)]
pub struct StartingPoint {
    /// The parameters.
    pub params: Params,
    /// How the design stage differs from the reference.
    pub scale: crate::control::scaling::StageScale,
    /// What was done to make each loop hold (one sentence per controller changed).
    pub notes: Vec<String>,
}

/// The parameters to design from `design` with when no parameter file is given: the paper's
/// for the reference stage, else [`starting_params`] (and how they were made).
///
/// # Errors
/// As [`starting_params`].
pub fn default_params(design: &StageConfig) -> Result<(Params, Option<StartingPoint>)> {
    if *design == StageConfig::reference() {
        Ok((Params::paper(), None))
    } else {
        let s = starting_params(&Params::paper(), design)?;
        Ok((s.params.clone(), Some(s)))
    }
}

/// The paper's parameters for `design` when none are given: unchanged for the reference
/// stage; for any other, scaled from its first mode and gain
/// ([`Params::scaled_for`](crate::control::Params::scaled_for)), then each loop checked on
/// `design` (and its [`robust_variants`]) and backed off by its own rule
/// ([`ControllerSpec::back_off`](crate::control::ControllerSpec::back_off)) until it holds: a
/// linear controller until its linearised loop has every closed-loop pole inside the unit
/// circle at every hysteresis slope, a sliding-mode controller until triangles at
/// [`HOLD_CHECK_FREQS_HZ`] run without diverging. A loop that still does not hold
/// is left as scaled and said so.
///
/// # Errors
/// A variant of `design` is not a valid stage ([`robust_variants`]).
pub fn starting_params(base: &Params, design: &StageConfig) -> Result<StartingPoint> {
    let (mut params, scale) = base.scaled_for(design);
    let mut notes = Vec::new();
    if *design == StageConfig::reference() {
        return Ok(StartingPoint {
            params,
            scale,
            notes,
        });
    }
    let variants = robust_variants(design)?;
    for kind in ControllerKind::ALL {
        // the design stage and its robustness variants: a start that a robust tuning accepts
        let plants: Vec<StageConfig> = std::iter::once(design.clone())
            .chain(variants.iter().cloned())
            .collect();
        let holds = |p: &Params| -> bool {
            match kind.spec().feedback(p, design) {
                Ok(Some(k)) => plants.iter().all(|st| {
                    crate::analysis::analyse_over_hysteresis(st, &k)
                        .is_ok_and(|r| r.iter().all(|x| x.stable()))
                }),
                Ok(None) => plants.iter().all(|st| {
                    LoopBuilder::new(kind, p, st)
                        .design_stage(design)
                        .build()
                        .is_ok_and(|lp| {
                            HOLD_CHECK_FREQS_HZ
                                .iter()
                                .all(|&f| lp.run(&RunSpec::triangle(&p.reference, f)).is_ok())
                        })
                }),
                Err(_) => false,
            }
        };
        let mut steps = 0;
        let mut rule = String::new();
        while !holds(&params) && steps < MAX_BACK_OFF {
            steps += 1;
            rule = kind.spec().back_off(&mut params, steps);
        }
        let label = kind.name();
        if !holds(&params) {
            notes.push(format!(
                "{label}: no loop that holds on the design stage after {MAX_BACK_OFF} back-off \
                 steps; its figures will say so"
            ));
        } else if steps > 0 {
            notes.push(format!(
                "{label}: backed off {steps} step(s) ({rule}) until the loop holds on the design \
                 stage"
            ));
        }
    }
    Ok(StartingPoint {
        params,
        scale,
        notes,
    })
}
