//! The linear sliding-mode benchmark of section 5.3, on the same sliding-mode design as the
//! proposed controller ([`super::smc::plan`]): surface `sum binom(n-1, i) β^i e^(i)`, switching
//! action `k_linear s + k_switch sign(s)`.

use super::scaling::StageScale;
use super::smc;
use super::{
    AnyController, Built, ControllerInfo, ControllerSpec, DesignContext, Knob, Params, knob,
    param_err,
};
use crate::error::Result;
use crate::lti::StateSpace;
use crate::stage::StageConfig;
use crate::util::field_check::FieldCheck;
use nanoservo_core::smc::{Lsmc, LsmcParams};
use serde::{Deserialize, Serialize};

/// `[lsmc]`: the switching action `k_linear s + k_switch sign(s)` as printed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LsmcConfig {
    /// Linear reaching gain (1/s).
    pub k_linear: f64,
    /// Switching gain (position unit per second).
    pub k_switch: f64,
}

impl LsmcConfig {
    fn validate(&self, c: &FieldCheck<'_>) -> Result<()> {
        c.non_negative("lsmc.k_linear", self.k_linear)?;
        c.non_negative("lsmc.k_switch", self.k_switch)
    }
}

/// The LSMC's specification.
pub(crate) struct LsmcSpec;

/// The registry's entry.
pub(crate) static LSMC: LsmcSpec = LsmcSpec;

impl ControllerSpec for LsmcSpec {
    fn info(&self) -> &'static ControllerInfo {
        &ControllerInfo {
            name: "lsmc",
            label: "LSMC",
            summary: "linear sliding-mode control with equivalent and switching action, section 5.3",
            paper_column: Some("lsmc"),
            sliding_mode: true,
            m7_instructions_per_step: [1500, 2000],
        }
    }
    fn build(&self, ctx: &DesignContext<'_>) -> Result<Built> {
        let plan = smc::plan(ctx.params, ctx.stage, ctx.sensing)?;
        let c = &ctx.params.lsmc;
        let p = LsmcParams::new(plan.core, plan.beta, c.k_linear, c.k_switch)
            .map_err(param_err("lsmc"))?;
        Ok(Built {
            controller: AnyController::Lsmc(Lsmc::new(p)),
            order: Some(plan.spec.order),
            design: Some(plan.summary),
        })
    }
    fn feedback(&self, _: &Params, _: &StageConfig) -> Result<Option<StateSpace>> {
        Ok(None)
    }
    /// No warning: nothing: the shared design refuses what cannot be built.
    fn warnings(&self, _: &Params, _: &StageConfig) -> Vec<String> {
        Vec::new()
    }
    fn knobs(&self) -> Vec<Knob> {
        vec![
            smc::beta_knob(),
            knob!("lsmc.k_linear", lsmc.k_linear, (0.01, 1000.0)),
            knob!("lsmc.k_switch", lsmc.k_switch, (0.01, 100.0)),
            smc::observer_knob(),
        ]
    }
    fn validate(&self, params: &Params, file: &str) -> Result<()> {
        params.lsmc.validate(&FieldCheck::new(file))
    }
    /// Nothing of `[lsmc]` depends on the stage (the shared design is checked when built).
    fn check_against(&self, _: &Params, _: &StageConfig) -> Result<()> {
        Ok(())
    }
    /// The reaching rate `k_linear` times `r_f` (the surface's `β` is `[smc]`'s).
    fn scale(&self, params: &mut Params, sc: &StageScale, _stage: &StageConfig) {
        params.lsmc.k_linear *= sc.first_mode_ratio;
    }
    fn back_off(&self, params: &mut Params, step: usize) -> String {
        smc::back_off(&mut params.smc, step)
    }
}
