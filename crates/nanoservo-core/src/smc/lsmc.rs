//! The linear sliding-mode benchmark of section 5.3: a linear surface with the same sensing,
//! TDE, `1/B(s)` filter and inverse hysteresis as the proposed controller
//! ([`SmcCore`]), and the switching action `k_linear s + k_switch sign(s)`.

use super::MAX_ORDER;
use super::core::{SmcCore, SmcCoreParams, usable_gain};
use crate::codec::{LoadError, LoopContext, Reader, Writer};
use crate::controller::{Controller, Fault, OperatingPoint, StepInput};
use crate::error::{ParamError, non_negative, positive};

/// Parameters of the linear SMC benchmark: surface `s = sum_i c_i e^(i)` with
/// `c_i = binom(n-1, i) β^i` (all surface poles at `-1/β`, the linear part of eq. 19 with the
/// same `β`, so the comparison isolates the terminal terms and the reaching law), reaching law
/// `ds/dt = -(k_linear s + k_switch sign(s))`.
#[derive(Clone, Copy, Debug)]
pub struct LsmcParams {
    core: SmcCoreParams,
    law: LsmcLaw,
}

/// The surface and reaching law of the LSMC (what it adds to the shared core).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LsmcLaw {
    beta: f64,
    c_bar: [f64; MAX_ORDER],
    k_linear: f64,
    k_switch: f64,
}

impl LsmcParams {
    /// `beta` (s) as for the manifold; `k_linear` (1/s) and `k_switch` (position unit per
    /// second, see [`SmcCoreParams::with_position_unit`]) as printed.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::smc::design_model::DesignModel;
    /// use nanoservo_core::smc::{LsmcParams, Sensing, SmcCoreParams};
    /// use nanoservo_core::{OutputLimits, ParamError};
    ///
    /// // order 2 in µm, ideal sensing, one sample of delay
    /// let design = DesignModel::new(2, 4500.0, &[1.0, 0.016], 2.8e-6, &[], 5e-5)?;
    /// let limits = OutputLimits::new(0.0, 10.0)?;
    /// let core = SmcCoreParams::new(design, limits, Sensing::Ideal, 1, None)?;
    /// let core = core.with_position_unit(1e-6)?;
    /// let p = LsmcParams::new(core, 2e-4, 2.0, 0.05)?;
    /// let law = p.law();
    /// assert_eq!((law.beta(), law.k_linear(), law.k_switch()), (2e-4, 2.0, 0.05));
    /// assert!(matches!(
    ///     LsmcParams::new(core, 0.0, 2.0, 0.05),
    ///     Err(ParamError::NonPositive { name: "beta", .. })
    /// ));
    /// assert!(matches!(
    ///     LsmcParams::new(core, 2e-4, -2.0, 0.05),
    ///     Err(ParamError::OutOfRange { name: "k_linear", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(
        core: SmcCoreParams,
        beta: f64,
        k_linear: f64,
        k_switch: f64,
    ) -> Result<Self, ParamError> {
        positive("beta", beta)?;
        non_negative("k_linear", k_linear)?;
        non_negative("k_switch", k_switch)?;
        let n = core.design.order();
        let b = beta * core.design.time_scale();
        let mut c_bar = [0.0; MAX_ORDER];
        let mut binom = 1.0;
        for (i, c) in c_bar.iter_mut().enumerate().take(n) {
            *c = binom * libm::pow(b, i as f64);
            binom = binom * (n - 1 - i) as f64 / (i + 1) as f64;
        }
        usable_gain(c_bar[n - 1])?;
        Ok(Self {
            core,
            law: LsmcLaw {
                beta,
                c_bar,
                k_linear,
                k_switch,
            },
        })
    }
}

impl LsmcParams {
    /// Shared parameters.
    pub fn core(&self) -> &SmcCoreParams {
        &self.core
    }
    /// Surface and reaching law.
    pub fn law(&self) -> &LsmcLaw {
        &self.law
    }
}

impl LsmcLaw {
    /// `β` (s).
    pub fn beta(&self) -> f64 {
        self.beta
    }
    /// `k_linear` (1/s).
    pub fn k_linear(&self) -> f64 {
        self.k_linear
    }
    /// `k_switch` (position unit per second).
    pub fn k_switch(&self) -> f64 {
        self.k_switch
    }
}

/// Linear sliding-mode controller with equivalent control, switching action and TDE.
#[derive(Clone, Copy, Debug)]
pub struct Lsmc {
    law: LsmcLaw,
    core: SmcCore,
    s: f64,
}

impl Lsmc {
    /// Controller at rest.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::smc::design_model::DesignModel;
    /// use nanoservo_core::smc::{Lsmc, LsmcParams, Sensing, SmcCoreParams};
    /// use nanoservo_core::{Controller, OperatingPoint, OutputLimits, StepInput};
    ///
    /// // order 2 in µm, ideal sensing, one sample of delay
    /// let design = DesignModel::new(2, 4500.0, &[1.0, 0.016], 2.8e-6, &[], 5e-5)?;
    /// let limits = OutputLimits::new(0.0, 10.0)?;
    /// let core = SmcCoreParams::new(design, limits, Sensing::Ideal, 1, None)?;
    /// let core = core.with_position_unit(1e-6)?;
    /// let mut c = Lsmc::new(LsmcParams::new(core, 2e-4, 2.0, 0.05)?);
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
    /// # Ok::<(), nanoservo_core::ParamError>(())
    /// ```
    pub fn new(p: LsmcParams) -> Self {
        Self {
            law: p.law,
            core: SmcCore::new(p.core),
            s: 0.0,
        }
    }
    /// Last surface value.
    pub fn surface(&self) -> f64 {
        self.s
    }
    /// Surface and reaching law.
    pub fn law(&self) -> &LsmcLaw {
        &self.law
    }
    /// The shared core (sensing state).
    pub fn core(&self) -> &SmcCore {
        &self.core
    }
    /// Last disturbance estimate `Δ̂`.
    pub fn disturbance_estimate(&self) -> f64 {
        self.core.disturbance_estimate()
    }
    /// The observer's current disturbance estimate (measured sensing).
    pub fn observer_disturbance(&self) -> Option<f64> {
        self.core.observer_disturbance()
    }
}

/// The export image's LSMC body (layout on [`Kind`](crate::any_controller::Kind)). The
/// controller keeps its parts, not its [`LsmcParams`], so it writes them itself.
impl Lsmc {
    /// Writes the SMC core, then `beta | k_linear | k_switch`.
    pub(crate) fn write_image(&self, w: &mut Writer<'_>) {
        self.core.params().write_image(w);
        let law = self.law();
        w.f64s(&[law.beta(), law.k_linear(), law.k_switch()]);
    }
}

impl LsmcParams {
    /// Reads what [`Lsmc::write_image`] writes, through [`SmcCoreParams::read_image`] and
    /// [`LsmcParams::new`] in the loop `cx`.
    pub(crate) fn read_image(r: &mut Reader<'_>, cx: &LoopContext) -> Result<Self, LoadError> {
        let core = SmcCoreParams::read_image(r, cx)?;
        let beta = r.f64("lsmc.beta")?;
        let k_linear = r.f64("lsmc.k_linear")?;
        let k_switch = r.f64("lsmc.k_switch")?;
        Ok(Self::new(core, beta, k_linear, k_switch)?)
    }
}

impl Controller for Lsmc {
    #[inline(never)]
    fn step(&mut self, input: &StepInput<'_>) -> f64 {
        if !self.core.track(input) {
            return self.core.hold(Fault::BadInput);
        }
        let n = self.core.p.design.order();
        let e = &self.core.w.e;
        let (mut s, mut k) = (0.0, 0.0);
        for i in 0..n {
            s += self.law.c_bar[i] * e[i];
            if i + 1 < n {
                k += self.law.c_bar[i] * e[i + 1];
            }
        }
        let sign = if s > 0.0 {
            1.0
        } else if s < 0.0 {
            -1.0
        } else {
            0.0
        };
        let rate = -(self.law.k_linear * s + self.law.k_switch * sign);
        match self.core.command(rate, k, self.law.c_bar[n - 1]) {
            Some(u) => {
                self.s = s;
                u
            }
            None => self.core.hold(Fault::NonFiniteLaw),
        }
    }

    fn reset(&mut self, op: OperatingPoint) -> Result<(), Fault> {
        self.core.reset(op)?;
        self.s = 0.0;
        Ok(())
    }

    fn fault(&self) -> Option<Fault> {
        self.core.latch.fault()
    }

    fn last_step_fault(&self) -> Option<Fault> {
        self.core.latch.last_step_fault()
    }
}
