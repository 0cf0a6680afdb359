//! The paper's controller: fractional-order fast terminal sliding-mode control with TDE
//! (section 3), built on the shared sliding-mode design ([`super::smc::plan`]).

use super::scaling::StageScale;
use super::smc::{self, SmcConfig};
use super::{
    AnyController, Built, ControllerInfo, ControllerSpec, DesignContext, Knob, Params, knob,
    param_err,
};
use crate::error::{Error, Result, Setting};
use crate::lti::StateSpace;
use crate::stage::StageConfig;
use crate::util::field_check::{FieldCheck, toml_list};
use nanoservo_core::filter::fractional::OustaloupParams;
use nanoservo_core::smc::manifold::ManifoldParams;
use nanoservo_core::smc::reaching::{ReachingKind, ReachingLaw, ReachingParams};
use nanoservo_core::smc::{Fotsmc, FotsmcParams, MAX_ORDER};
use serde::{Deserialize, Serialize};

/// `[proposed]`: section 5.1's parameters as printed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProposedConfig {
    /// `alpha` of eq. (19).
    pub alpha: f64,
    /// `beta` of eq. (19).
    pub beta: f64,
    /// `p_j` of eq. (19) (odd).
    pub p: Vec<u32>,
    /// `q_j` of eq. (19) (odd).
    pub q: Vec<u32>,
    /// `phi1` of eq. (23).
    pub phi1: f64,
    /// `phi2` of eq. (23).
    pub phi2: f64,
    /// `mu1` as `[numerator, denominator]`.
    pub mu1: [u32; 2],
    /// `mu2` as `[numerator, denominator]`.
    pub mu2: [u32; 2],
    /// `lambda1..lambda4` of eq. (24)-(25).
    pub lambda: [u32; 4],
    /// Which reaching law: eq. (23) as printed, or its integer-order form (an ablation).
    #[serde(default)]
    pub reaching_law: ReachingLawChoice,
}

/// The proposed controller's reaching law.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ReachingLawChoice {
    /// eq. (23): `-(φ1 D^-μ1 sig^λ̌ + φ2 D^-μ2 sig^(λ3/λ4))`, `D^-μ` by Oustaloup.
    #[default]
    Fractional,
    /// eq. (23) with `μ1 = μ2 = 0`, i.e. the fast fixed-time law (28).
    Integer,
}

impl ReachingLawChoice {
    /// The core's law.
    pub fn kind(self) -> ReachingKind {
        match self {
            ReachingLawChoice::Fractional => ReachingKind::FractionalFastFixedTime,
            ReachingLawChoice::Integer => ReachingKind::FastFixedTime,
        }
    }
}

impl ProposedConfig {
    fn validate(&self, c: &FieldCheck<'_>) -> Result<()> {
        c.positive("proposed.alpha", self.alpha)?;
        c.positive("proposed.beta", self.beta)?;
        c.positive("proposed.phi1", self.phi1)?;
        // 0 switches the second term off (an ablation)
        c.non_negative("proposed.phi2", self.phi2)?;
        let max_terms = MAX_ORDER - 1;
        if self.p.is_empty() || self.p.len() > max_terms {
            return Err(c.invalid(
                "proposed.p",
                toml_list(&self.p),
                &format!("needs 1 to {max_terms} exponents (design order n - 1)"),
            ));
        }
        if self.q.len() != self.p.len() {
            return Err(c.invalid(
                "proposed.q",
                toml_list(&self.q),
                "needs as many entries as proposed.p",
            ));
        }
        for (field, v) in [("proposed.p", &self.p), ("proposed.q", &self.q)] {
            if let Some(x) = v.iter().find(|x| *x % 2 == 0) {
                return Err(c.invalid(field, x, "entries must be odd"));
            }
        }
        for (field, v) in [("proposed.mu1", self.mu1), ("proposed.mu2", self.mu2)] {
            if v[1] == 0 {
                return Err(c.invalid(field, toml_list(&v), "denominator must be >= 1"));
            }
        }
        if let Some(x) = self.lambda.iter().find(|x| **x == 0) {
            return Err(c.invalid("proposed.lambda", x, "entries must be >= 1"));
        }
        Ok(())
    }
}

/// The paper's manifold, eq. (19), for order `n`: the last `n - 1` printed exponents (they
/// satisfy `p_j/q_j > n - 1 - j` for every `n`), the printed `α`, and `beta`.
///
/// # Errors
/// An order the printed exponents cannot give, or a manifold the core refuses.
pub(crate) fn manifold_for(params: &Params, n: usize, beta: f64) -> Result<ManifoldParams> {
    let pr = &params.proposed;
    let k = pr.p.len();
    if n < 2 || n - 1 > k || pr.q.len() != k {
        return Err(Error::Argument {
            setting: Setting::DesignOrder,
            value: n.to_string(),
            reason: format!(
                "the printed manifold has {k} exponents: order must be 2..={}",
                k + 1
            ),
        });
    }
    ManifoldParams::new(
        n,
        pr.alpha,
        beta,
        &pr.p[k - (n - 1)..],
        &pr.q[k - (n - 1)..],
    )
    .map_err(param_err("proposed manifold"))
}

/// The paper's reaching-law parameters (`φ3` from the `[smc]` choices).
///
/// # Errors
/// The core refuses the exponents or gains.
pub fn reaching_params(params: &Params) -> Result<ReachingParams> {
    let pr = &params.proposed;
    ReachingParams::new(pr.phi1, pr.phi2, params.smc.phi3, pr.mu1, pr.mu2, pr.lambda)
        .map_err(param_err("proposed reaching law"))
}

/// A reaching law of `kind` with the Oustaloup operators of `choices`, discretised at
/// `sample_period_s`.
///
/// # Errors
/// The core refuses the Oustaloup band at this sample period.
pub fn reaching_law(
    kind: ReachingKind,
    rp: ReachingParams,
    choices: &SmcConfig,
    sample_period_s: f64,
) -> Result<ReachingLaw> {
    let [lo, hi] = choices.oustaloup_band_hz;
    let d1 = OustaloupParams::new(-rp.mu1(), lo, hi, choices.oustaloup_n, sample_period_s)
        .map_err(param_err("D^-mu1"))?;
    let d2 = OustaloupParams::new(-rp.mu2(), lo, hi, choices.oustaloup_n, sample_period_s)
        .map_err(param_err("D^-mu2"))?;
    ReachingLaw::new(kind, rp, d1, d2).map_err(param_err("reaching law"))
}

/// The proposed controller's specification.
pub(crate) struct FotsmcSpec;

/// The registry's entry.
pub(crate) static FOTSMC: FotsmcSpec = FotsmcSpec;

impl ControllerSpec for FotsmcSpec {
    fn info(&self) -> &'static ControllerInfo {
        &ControllerInfo {
            name: "fotsmc",
            label: "proposed",
            summary: "the paper's fractional-order fast terminal sliding-mode controller with TDE",
            paper_column: Some("proposed"),
            sliding_mode: true,
            m7_instructions_per_step: [3000, 3500],
        }
    }
    fn build(&self, ctx: &DesignContext<'_>) -> Result<Built> {
        let plan = smc::plan(ctx.params, ctx.stage, ctx.sensing)?;
        let manifold = manifold_for(ctx.params, plan.spec.order, plan.beta)?;
        let law = reaching_law(
            ctx.params.proposed.reaching_law.kind(),
            reaching_params(ctx.params)?,
            &ctx.params.smc,
            ctx.stage.sample_period_s(),
        )?;
        let p = FotsmcParams::new(plan.core, manifold, law).map_err(param_err("fotsmc"))?;
        Ok(Built {
            controller: AnyController::Fotsmc(Fotsmc::new(p)),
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
            knob!("proposed.phi1", proposed.phi1, (0.1, 10.0)),
            knob!("proposed.phi2", proposed.phi2, (0.1, 10.0)),
            smc::observer_knob(),
        ]
    }
    fn validate(&self, params: &Params, file: &str) -> Result<()> {
        params.proposed.validate(&FieldCheck::new(file))
    }
    /// Nothing of `[proposed]` depends on the stage (the shared design is checked when
    /// built).
    fn check_against(&self, _: &Params, _: &StageConfig) -> Result<()> {
        Ok(())
    }
    /// The reaching rates `φ1`, `φ2` times `r_f` (the surface's `β` is `[smc]`'s).
    fn scale(&self, params: &mut Params, sc: &StageScale, _stage: &StageConfig) {
        params.proposed.phi1 *= sc.first_mode_ratio;
        params.proposed.phi2 *= sc.first_mode_ratio;
    }
    fn back_off(&self, params: &mut Params, step: usize) -> String {
        smc::back_off(&mut params.smc, step)
    }
}
