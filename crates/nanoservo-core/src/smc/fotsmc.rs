//! The paper's fractional-order fast terminal sliding-mode controller (eq. 19-33): the
//! recursive terminal manifold (19)-(22), the fractional fast fixed-time reaching law (23) and
//! the shared sensing, TDE and actuation of [`SmcCore`].

use super::core::{SmcCore, SmcCoreParams, usable_gain};
use super::manifold::{ManifoldParams, ManifoldWork};
use super::reaching::ReachingLaw;
use crate::codec::{LoadError, LoopContext, Reader, Writer};
use crate::controller::{Controller, Fault, OperatingPoint, StepInput};
use crate::error::ParamError;

/// Parameters of the paper's controller.
#[derive(Clone, Copy, Debug)]
pub struct FotsmcParams {
    core: SmcCoreParams,
    manifold: ManifoldParams,
    reaching: ReachingLaw,
}

impl FotsmcParams {
    /// The manifold's order must equal the design model's.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::filter::OustaloupParams;
    /// use nanoservo_core::smc::manifold::ManifoldParams;
    /// use nanoservo_core::smc::reaching::{ReachingKind, ReachingLaw, ReachingParams};
    /// use nanoservo_core::smc::design_model::DesignModel;
    /// use nanoservo_core::smc::{FotsmcParams, Sensing, SmcCoreParams};
    /// use nanoservo_core::{OutputLimits, ParamError};
    ///
    /// // order 2 in µm, ideal sensing, one sample of delay
    /// let design = DesignModel::new(2, 4500.0, &[1.0, 0.016], 2.8e-6, &[], 5e-5)?;
    /// let limits = OutputLimits::new(0.0, 10.0)?;
    /// let core = SmcCoreParams::new(design, limits, Sensing::Ideal, 1, None)?;
    /// let core = core.with_position_unit(1e-6)?;
    /// let p = ReachingParams::new(820.0, 40.0, 0.0, [6, 115], [4, 115], [5, 3, 3, 7])?;
    /// let d = |mu: f64, t| OustaloupParams::new(-mu, 1.0, 2000.0, 4, t);
    /// let law = |t| -> Result<ReachingLaw, ParamError> {
    ///     let kind = ReachingKind::FractionalFastFixedTime;
    ///     ReachingLaw::new(kind, p, d(p.mu1(), t)?, d(p.mu2(), t)?)
    /// };
    /// let manifold = ManifoldParams::new(2, 0.005, 1.25e-4, &[25], &[13])?;
    /// let p = FotsmcParams::new(core, manifold, law(5e-5)?)?;
    /// assert_eq!(p.manifold().order(), p.core().design().order());
    /// // a manifold of another order than the design model, operators at another period: refused
    /// let order3 = ManifoldParams::new(3, 0.005, 1.25e-4, &[39, 25], &[13, 13])?;
    /// assert!(matches!(
    ///     FotsmcParams::new(core, order3, law(5e-5)?),
    ///     Err(ParamError::Constraint { name: "n", .. })
    /// ));
    /// assert!(matches!(
    ///     FotsmcParams::new(core, manifold, law(1e-4)?),
    ///     Err(ParamError::Constraint { name: "sample_period_s", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(
        core: SmcCoreParams,
        manifold: ManifoldParams,
        reaching: ReachingLaw,
    ) -> Result<Self, ParamError> {
        if manifold.order() != core.design.order() {
            return Err(ParamError::Constraint {
                name: "n",
                requirement: "the manifold and the design model must have the same order",
            });
        }
        let (t_law, t_loop) = (reaching.sample_period_s(), core.design.sample_period_s());
        if libm::fabs(t_law - t_loop) > 1e-12 * t_loop {
            return Err(ParamError::Constraint {
                name: "sample_period_s",
                requirement: "the fractional operators must be discretised at the loop's period",
            });
        }
        let gain = libm::pow(
            manifold.beta() * core.design.time_scale(),
            (manifold.order() - 1) as f64,
        );
        usable_gain(gain)?;
        Ok(Self {
            core,
            manifold,
            reaching,
        })
    }
    /// The manifold.
    pub fn manifold(&self) -> &ManifoldParams {
        &self.manifold
    }
    /// Shared parameters.
    pub fn core(&self) -> &SmcCoreParams {
        &self.core
    }
}

/// The paper's fractional-order fast terminal sliding-mode controller with TDE.
#[derive(Clone, Copy, Debug)]
pub struct Fotsmc {
    manifold: ManifoldParams,
    reaching: ReachingLaw,
    core: SmcCore,
    work: ManifoldWork,
}

impl Fotsmc {
    /// Controller at rest (call [`Controller::reset`] before use).
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::filter::OustaloupParams;
    /// use nanoservo_core::smc::manifold::ManifoldParams;
    /// use nanoservo_core::smc::reaching::{ReachingKind, ReachingLaw, ReachingParams};
    /// use nanoservo_core::smc::design_model::DesignModel;
    /// use nanoservo_core::smc::{Fotsmc, FotsmcParams, Sensing, SmcCoreParams};
    /// use nanoservo_core::{Controller, OperatingPoint, OutputLimits, ParamError, StepInput};
    ///
    /// // order 2 in µm, ideal sensing, one sample of delay
    /// let design = DesignModel::new(2, 4500.0, &[1.0, 0.016], 2.8e-6, &[], 5e-5)?;
    /// let limits = OutputLimits::new(0.0, 10.0)?;
    /// let core = SmcCoreParams::new(design, limits, Sensing::Ideal, 1, None)?;
    /// let core = core.with_position_unit(1e-6)?;
    /// let p = ReachingParams::new(820.0, 40.0, 0.0, [6, 115], [4, 115], [5, 3, 3, 7])?;
    /// let d = |mu: f64, t| OustaloupParams::new(-mu, 1.0, 2000.0, 4, t);
    /// let law = |t| -> Result<ReachingLaw, ParamError> {
    ///     let kind = ReachingKind::FractionalFastFixedTime;
    ///     ReachingLaw::new(kind, p, d(p.mu1(), t)?, d(p.mu2(), t)?)
    /// };
    /// let manifold = ManifoldParams::new(2, 0.005, 1.25e-4, &[25], &[13])?;
    /// let mut c = Fotsmc::new(FotsmcParams::new(core, manifold, law(5e-5)?)?);
    /// // at rest at 14 µm holding 6 V (where the model needs 5) on a still reference, ideal
    /// // sensing: the law sits at s = 0, the TDE carries the static disturbance b0 u - a0 y
    /// // and the command holds
    /// let op = OperatingPoint { y: 1.4e-5, u: 6.0 };
    /// assert_eq!(c.reset(op), Ok(()));
    /// let r = [op.y, 0.0, 0.0];
    /// for _ in 0..20 {
    ///     let u = c.step(&StepInput {
    ///         reference: &r,
    ///         y: op.y,
    ///         reference_ahead: Some(&r),
    ///         derivatives: Some(&r),
    ///     });
    ///     assert!((u - op.u).abs() < 1e-12, "{u}");
    /// }
    /// let want = 2.8e-6 * op.u - 1.0 * op.y;
    /// assert!((c.disturbance_estimate() - want).abs() < 1e-12 * want);
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(p: FotsmcParams) -> Self {
        Self {
            manifold: p.manifold,
            reaching: p.reaching,
            core: SmcCore::new(p.core),
            work: ManifoldWork::default(),
        }
    }
    /// Surfaces `s_0 .. s_{n-1}` of the last step.
    pub fn surfaces(&self) -> &[f64] {
        &self.work.committed()[..self.manifold.order()]
    }
    /// Last TDE estimate.
    pub fn disturbance_estimate(&self) -> f64 {
        self.core.disturbance_estimate()
    }
    /// The shared core (parameters and sensing state).
    pub fn core(&self) -> &SmcCore {
        &self.core
    }
    /// The manifold.
    pub fn manifold(&self) -> &ManifoldParams {
        &self.manifold
    }
    /// The reaching law with its fractional memory.
    pub fn reaching(&self) -> &ReachingLaw {
        &self.reaching
    }
    /// The observer's current disturbance estimate (measured sensing).
    pub fn observer_disturbance(&self) -> Option<f64> {
        self.core.observer_disturbance()
    }
}

/// The export image's body of the proposed controller (layout on
/// [`Kind`](crate::any_controller::Kind)). The controller keeps its parts, not its
/// [`FotsmcParams`], so it writes them itself.
impl Fotsmc {
    /// Writes the SMC core, the manifold and the reaching law.
    pub(crate) fn write_image(&self, w: &mut Writer<'_>) {
        self.core.params().write_image(w);
        self.manifold().write_image(w);
        self.reaching().write_image(w);
    }
}

impl FotsmcParams {
    /// Reads what [`Fotsmc::write_image`] writes, through [`SmcCoreParams::read_image`],
    /// [`ManifoldParams::read_image`], [`ReachingLaw::read_image`] and [`FotsmcParams::new`]
    /// in the loop `cx`.
    pub(crate) fn read_image(r: &mut Reader<'_>, cx: &LoopContext) -> Result<Self, LoadError> {
        let core = SmcCoreParams::read_image(r, cx)?;
        let manifold = ManifoldParams::read_image(r, core.design().order())?;
        let law = ReachingLaw::read_image(r, cx.sample_period_s)?;
        Ok(Self::new(core, manifold, law)?)
    }
}

impl Controller for Fotsmc {
    #[inline(never)]
    fn step(&mut self, input: &StepInput<'_>) -> f64 {
        if !self.core.track(input) {
            return self.core.hold(Fault::BadInput);
        }
        let n = self.manifold.order();
        let (k, gain) = self.manifold.evaluate_into(
            &self.core.w.e[..n],
            self.core.p.design.time_scale(),
            &mut self.work,
        ); // eq. (19)-(22)
        let s_last = self.work.pending()[n - 1];
        if !(s_last.is_finite() && k.is_finite()) {
            // the terminal terms overflowed: keep NaN out of the fractional integrals
            return self.core.hold(Fault::NonFiniteLaw);
        }
        let rate = self.reaching.rate_pending(s_last); // eq. (23)
        if !rate.is_finite() {
            return self.core.hold(Fault::NonFiniteLaw);
        }
        match self.core.command(rate, k, gain) {
            Some(u) => {
                self.reaching.commit();
                self.work.commit();
                u
            }
            None => self.core.hold(Fault::NonFiniteLaw),
        }
    }

    fn reset(&mut self, op: OperatingPoint) -> Result<(), Fault> {
        self.core.reset(op)?;
        self.reaching.reset();
        self.work.reset();
        Ok(())
    }

    fn fault(&self) -> Option<Fault> {
        self.core.latch.fault()
    }

    fn last_step_fault(&self) -> Option<Fault> {
        self.core.latch.last_step_fault()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::OutputLimits;
    use crate::filter::fractional::OustaloupParams;
    use crate::smc::core::Sensing;
    use crate::smc::design_model::DesignModel;
    use crate::smc::reaching::{ReachingKind, ReachingParams};

    const T: f64 = 5e-5;

    /// Order 2 in scaled time (`ω_s = 4500 rad/s`): `ȳ'' + 0.016 ȳ' + ȳ = v`, no zeros.
    fn core() -> SmcCoreParams {
        let design = DesignModel::new(2, 4500.0, &[1.0, 0.016], 1.0, &[], T).unwrap();
        let limits = OutputLimits::new(-10.0, 10.0).unwrap();
        SmcCoreParams::new(design, limits, Sensing::Ideal, 1, None).unwrap()
    }

    fn law(t: f64) -> ReachingLaw {
        let p = ReachingParams::new(820.0, 40.0, 0.0, [6, 115], [4, 115], [5, 3, 3, 7]).unwrap();
        let d1 = OustaloupParams::new(-p.mu1(), 1.0, 2000.0, 4, t).unwrap();
        let d2 = OustaloupParams::new(-p.mu2(), 1.0, 2000.0, 4, t).unwrap();
        ReachingLaw::new(ReachingKind::FractionalFastFixedTime, p, d1, d2).unwrap()
    }

    fn manifold() -> ManifoldParams {
        ManifoldParams::new(2, 0.005, 1.25e-4, &[25], &[13]).unwrap()
    }

    #[test]
    fn fractional_operators_must_run_at_the_loop_period() {
        assert!(FotsmcParams::new(core(), manifold(), law(T)).is_ok());
        assert!(matches!(
            FotsmcParams::new(core(), manifold(), law(2.0 * T)),
            Err(ParamError::Constraint {
                name: "sample_period_s",
                ..
            })
        ));
    }

    #[test]
    fn missing_derivatives_under_ideal_sensing_are_a_fault_not_zeros() {
        let mut c = Fotsmc::new(FotsmcParams::new(core(), manifold(), law(T)).unwrap());
        c.reset(OperatingPoint { y: 0.0, u: 1.0 }).unwrap();
        let r = [0.0; 3];
        let d = [0.0; 3];
        let ok = StepInput {
            reference: &r,
            y: 0.0,
            reference_ahead: None,
            derivatives: Some(&d),
        };
        let u = c.step(&ok);
        assert!(u.is_finite());
        assert_eq!(c.fault(), None);
        for bad in [
            StepInput {
                derivatives: None,
                ..ok
            },
            StepInput {
                derivatives: Some(&d[..2]),
                ..ok
            },
        ] {
            assert_eq!(c.step(&bad), u);
            assert_eq!(c.fault(), Some(Fault::BadInput));
        }
    }
}
