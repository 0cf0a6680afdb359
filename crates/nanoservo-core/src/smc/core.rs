//! What the two sliding-mode controllers share ([`SmcCore`]): sensing, time-delay estimation,
//! the `1/B(s)` filter, inverse-hysteresis feedforward and actuator handling, so that the
//! proposed controller ([`super::fotsmc`]) and the LSMC ([`super::lsmc`]) differ only in
//! surface and reaching law.
//!
//! Signal chain of one step:
//!
//! ```text
//! y ─▶ sensing (ideal: true derivatives; measured: observer) ─▶ ȳ^(k), Δ̂ (TDE, eq. 12)
//! e^(k) = y^(k) - y_d^(k) ─▶ surfaces + reaching law ─▶ e^(n)* = (R - K)/β^(n-1)
//! V̄_c = ȳ_d^(n) + ē^(n)* + Σ ā_k ȳ^(k) + Δ̂                                   (32)
//! v = (1/B) V̄_c                                                                (33)
//! u = inverse hysteresis (Fig. 3): d g u - h(g u) = d g v, then clamp to the limits
//! ```
//!
//! Everything is computed in scaled time (`τ = ω_s t`, see [`crate::smc::design_model`]); the
//! reaching law and the fractional integrals run in seconds, as the paper states them.

use super::MAX_ORDER;
use super::design_model::{DesignModel, InverseBState};
use super::observer::{MAX_OBSERVER_DIM, Observer, ObserverParams, ObserverVector};
use crate::bouc_wen::{BoucWen, BoucWenParams, InverseBoucWen};
use crate::codec::{LoadError, LoopContext, Reader, Writer};
use crate::controller::{
    Fault, FaultLatch, OperatingPoint, OutputLimits, StepInput, all_finite, finite_op,
    position_input,
};
use crate::error::{ParamError, positive};

pub use crate::limits::MAX_DELAY;

/// How the controller learns the derivatives `y^(k)`.
// By value on purpose: no allocation in the core, and the parameters are built once.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Sensing {
    /// The loop hands over the true derivative states (`StepInput::derivatives`), as in the
    /// paper's analysis and simulations.
    Ideal,
    /// Only the sampled position: a model-based observer estimates the derivatives (the
    /// lumped disturbance still comes from the TDE, eq. 12); the control is computed for the
    /// instant it takes effect
    /// (`predict_steps` samples ahead, the computational delay), using
    /// `StepInput::reference_ahead`.
    Measured {
        /// Observer matrices.
        observer: ObserverParams,
        /// Prediction horizon (samples), normally the computational delay.
        predict_steps: usize,
    },
}

/// Where the lumped disturbance `Δ̂` of eq. (32) comes from.
///
/// Under measured sensing the TDE is algebraically the observer's disturbance estimate one
/// sample old: the observer's `ȳ^(n)` row is `C Ā^n x + (V̄ - δ̂)` and Cayley-Hamilton makes
/// `C Ā^n + Σ ā_k C Ā^k` vanish, so eq. (12) returns the `δ̂` of the previous sample.
/// [`DisturbanceEstimate::Observer`] uses the current one instead (an ablation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DisturbanceEstimate {
    /// Time-delay estimation, eq. (12) (the paper's).
    #[default]
    Tde,
    /// The observer's disturbance state after this sample's correction (measured sensing
    /// only).
    Observer,
    /// None: `Δ̂ = 0` (an ablation).
    Off,
}

/// Inverse-hysteresis feedforward: the configured Bouc-Wen element sits behind an amplifier of
/// gain `amp_gain`, so the element's input is `amp_gain u`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InverseHysteresis {
    /// The element (input: amplifier output, output: any unit).
    pub element: BoucWenParams,
    /// Gain between the command and the element's input.
    pub amp_gain: f64,
}

/// What the two sliding-mode controllers share.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmcCoreParams {
    pub(super) design: DesignModel,
    limits: OutputLimits,
    sensing: Sensing,
    delay: usize,
    inverse: Option<InverseHysteresis>,
    unit_m: f64,
    disturbance: DisturbanceEstimate,
}

impl SmcCoreParams {
    /// `delay`: the loop's computational delay in samples (`<= 3`), used to pair the TDE's
    /// `V(t - T)` with `y^(n)(t - T)`.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::smc::design_model::DesignModel;
    /// use nanoservo_core::smc::{DisturbanceEstimate, Sensing, SmcCoreParams};
    /// use nanoservo_core::{OutputLimits, ParamError};
    ///
    /// let design = DesignModel::new(2, 4500.0, &[1.0, 0.016], 2.8e-6, &[], 5e-5)?;
    /// let limits = OutputLimits::new(0.0, 10.0)?;
    /// let core = SmcCoreParams::new(design, limits, Sensing::Ideal, 1, None)?;
    /// assert_eq!((core.delay(), core.limits(), core.design().order()), (1, limits, 2));
    /// assert!(core.inverse().is_none());
    /// // the TDE pairs with at most MAX_DELAY (3) samples of delay
    /// assert!(matches!(
    ///     SmcCoreParams::new(design, limits, Sensing::Ideal, 4, None),
    ///     Err(ParamError::OutOfRange { name: "delay", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn new(
        design: DesignModel,
        limits: OutputLimits,
        sensing: Sensing,
        delay: usize,
        inverse: Option<InverseHysteresis>,
    ) -> Result<Self, ParamError> {
        if delay > MAX_DELAY {
            return Err(ParamError::OutOfRange {
                name: "delay",
                value: delay as f64,
                min: 0.0,
                max: MAX_DELAY as f64,
            });
        }
        if let Some(inv) = inverse {
            positive("amp_gain", inv.amp_gain)?;
            InverseBoucWen::new(inv.element, 0.0)?;
        }
        if let Sensing::Measured {
            predict_steps,
            observer,
        } = sensing
        {
            if observer.order() != design.order() {
                return Err(ParamError::Constraint {
                    name: "observer",
                    requirement: "the observer must give the derivatives of the design order",
                });
            }
            if predict_steps > MAX_DELAY {
                return Err(ParamError::OutOfRange {
                    name: "predict_steps",
                    value: predict_steps as f64,
                    min: 0.0,
                    max: MAX_DELAY as f64,
                });
            }
        }
        Ok(Self {
            design,
            limits,
            sensing,
            delay,
            inverse,
            unit_m: 1.0,
            disturbance: DisturbanceEstimate::Tde,
        })
    }

    /// Where `Δ̂` comes from (default: the TDE, eq. 12).
    ///
    /// # Errors
    /// [`DisturbanceEstimate::Observer`] under ideal sensing (there is no observer).
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::smc::design_model::DesignModel;
    /// use nanoservo_core::smc::{DisturbanceEstimate, Sensing, SmcCoreParams};
    /// use nanoservo_core::{OutputLimits, ParamError};
    ///
    /// let design = DesignModel::new(2, 4500.0, &[1.0, 0.016], 2.8e-6, &[], 5e-5)?;
    /// let limits = OutputLimits::new(0.0, 10.0)?;
    /// let core = SmcCoreParams::new(design, limits, Sensing::Ideal, 1, None)?;
    /// assert_eq!(core.disturbance_estimate(), DisturbanceEstimate::Tde); // eq. (12) unless told
    /// let off = core.with_disturbance_estimate(DisturbanceEstimate::Off)?;
    /// assert_eq!(off.disturbance_estimate(), DisturbanceEstimate::Off);
    /// // ideal sensing has no observer to take the estimate from
    /// assert!(matches!(
    ///     core.with_disturbance_estimate(DisturbanceEstimate::Observer),
    ///     Err(ParamError::Constraint { name: "disturbance_estimate", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn with_disturbance_estimate(
        mut self,
        source: DisturbanceEstimate,
    ) -> Result<Self, ParamError> {
        if source == DisturbanceEstimate::Observer && matches!(self.sensing, Sensing::Ideal) {
            return Err(ParamError::Constraint {
                name: "disturbance_estimate",
                requirement: "the observer's estimate needs measured sensing",
            });
        }
        self.disturbance = source;
        Ok(self)
    }

    /// Where `Δ̂` comes from.
    pub fn disturbance_estimate(&self) -> DisturbanceEstimate {
        self.disturbance
    }

    /// The length unit (m) in which errors, surfaces and the reaching law are expressed
    /// (default 1: metres). The paper does not say; the terminal and `φ2` terms are not
    /// scale-invariant, so the unit is part of the parameter set.
    ///
    /// # Examples
    ///
    /// ```
    /// use nanoservo_core::smc::design_model::DesignModel;
    /// use nanoservo_core::smc::{DisturbanceEstimate, Sensing, SmcCoreParams};
    /// use nanoservo_core::{OutputLimits, ParamError};
    ///
    /// let design = DesignModel::new(2, 4500.0, &[1.0, 0.016], 2.8e-6, &[], 5e-5)?;
    /// let limits = OutputLimits::new(0.0, 10.0)?;
    /// let core = SmcCoreParams::new(design, limits, Sensing::Ideal, 1, None)?;
    /// assert_eq!(core.position_unit(), 1.0); // metres unless told
    /// assert_eq!(core.with_position_unit(1e-6)?.position_unit(), 1e-6);
    /// assert!(matches!(
    ///     core.with_position_unit(0.0),
    ///     Err(ParamError::NonPositive { name: "position_unit_m", .. })
    /// ));
    /// # Ok::<(), ParamError>(())
    /// ```
    pub fn with_position_unit(mut self, unit_m: f64) -> Result<Self, ParamError> {
        self.unit_m = positive("position_unit_m", unit_m)?;
        Ok(self)
    }

    /// Length unit of the surfaces (m).
    pub fn position_unit(&self) -> f64 {
        self.unit_m
    }
    /// The design model.
    pub fn design(&self) -> &DesignModel {
        &self.design
    }
    /// Command limits.
    pub fn limits(&self) -> OutputLimits {
        self.limits
    }
    /// How the derivatives are sensed.
    pub fn sensing(&self) -> &Sensing {
        &self.sensing
    }
    /// The loop's computational delay (samples) the TDE pairs with.
    pub fn delay(&self) -> usize {
        self.delay
    }
    /// The inverse-hysteresis feedforward, if any.
    pub fn inverse(&self) -> Option<&InverseHysteresis> {
        self.inverse.as_ref()
    }
}

/// The export image's SMC core, the first part of the LSMC's and the proposed controller's
/// bodies (layout on [`Kind`](crate::any_controller::Kind)).
impl SmcCoreParams {
    /// Writes the design model, `delay | position_unit_m`, the inverse hysteresis, the sensing
    /// and the disturbance estimate.
    pub(crate) fn write_image(&self, w: &mut Writer<'_>) {
        self.design().write_image(w);
        w.count(self.delay());
        w.f64(self.position_unit());
        write_inverse(w, self.inverse());
        self.sensing().write_image(w);
        w.u8(self.disturbance_estimate().image_tag());
    }

    /// Reads what [`SmcCoreParams::write_image`] writes, through [`DesignModel::new`],
    /// [`BoucWenParams::new`], [`ObserverParams::new`] and [`SmcCoreParams::new`] and its
    /// builders, in the loop `cx`.
    pub(crate) fn read_image(r: &mut Reader<'_>, cx: &LoopContext) -> Result<Self, LoadError> {
        let design = DesignModel::read_image(r, cx.sample_period_s)?;
        let delay = r.count("delay", 0, MAX_DELAY)?;
        let unit = r.f64("position_unit_m")?;
        let inverse = read_inverse(r)?;
        let sensing = Sensing::read_image(r, design.order())?;
        let disturbance = DisturbanceEstimate::read_image(r)?;
        Ok(Self::new(design, cx.limits, sensing, delay, inverse)?
            .with_position_unit(unit)?
            .with_disturbance_estimate(disturbance)?)
    }
}

/// `inverse u8 (0, 1) | [1: d | alpha1 | alpha2 | alpha3 | amp_gain]`.
fn write_inverse(w: &mut Writer<'_>, inverse: Option<&InverseHysteresis>) {
    match inverse {
        None => w.u8(0),
        Some(inv) => {
            w.u8(1);
            let e = &inv.element;
            w.f64s(&[e.d(), e.alpha1(), e.alpha2(), e.alpha3(), inv.amp_gain]);
        }
    }
}

fn read_inverse(r: &mut Reader<'_>) -> Result<Option<InverseHysteresis>, LoadError> {
    match r.u8("inverse")? {
        0 => Ok(None),
        1 => {
            let mut v = [0.0; 5];
            r.f64s("inverse", &mut v)?;
            Ok(Some(InverseHysteresis {
                element: BoucWenParams::new(v[0], v[1], v[2], v[3])?,
                amp_gain: v[4],
            }))
        }
        other => Err(LoadError::BadValue {
            field: "inverse",
            value: other as u32,
        }),
    }
}

impl Sensing {
    /// `sensing u8 (0 ideal, 1 measured) | [measured: predict_steps | the observer]`.
    fn write_image(&self, w: &mut Writer<'_>) {
        match self {
            Sensing::Ideal => w.u8(0),
            Sensing::Measured {
                observer,
                predict_steps,
            } => {
                w.u8(1);
                w.count(*predict_steps);
                observer.write_image(w);
            }
        }
    }

    /// Reads what [`Sensing::write_image`] writes for a design of order `n`.
    fn read_image(r: &mut Reader<'_>, n: usize) -> Result<Self, LoadError> {
        match r.u8("sensing")? {
            0 => Ok(Sensing::Ideal),
            1 => {
                let predict_steps = r.count("observer.predict_steps", 0, MAX_DELAY)?;
                let observer = ObserverParams::read_image(r, n)?;
                Ok(Sensing::Measured {
                    observer,
                    predict_steps,
                })
            }
            other => Err(LoadError::BadValue {
                field: "sensing",
                value: other as u32,
            }),
        }
    }
}

impl DisturbanceEstimate {
    /// Its byte in the image: 0 TDE, 1 observer, 2 none.
    fn image_tag(self) -> u8 {
        match self {
            DisturbanceEstimate::Tde => 0,
            DisturbanceEstimate::Observer => 1,
            DisturbanceEstimate::Off => 2,
        }
    }

    /// Reads the byte [`DisturbanceEstimate::image_tag`] gives.
    fn read_image(r: &mut Reader<'_>) -> Result<Self, LoadError> {
        match r.u8("disturbance_estimate")? {
            0 => Ok(DisturbanceEstimate::Tde),
            1 => Ok(DisturbanceEstimate::Observer),
            2 => Ok(DisturbanceEstimate::Off),
            other => Err(LoadError::BadValue {
                field: "disturbance_estimate",
                value: other as u32,
            }),
        }
    }
}

/// Sensing, TDE and actuation state shared by the sliding-mode controllers.
///
/// A step is transactional: `SmcCore::track` reads the state and leaves what the step
/// would commit in its work buffers, `SmcCore::command` computes the command and commits
/// only if everything it produced is finite; a held step leaves the core exactly as it was
/// (the work buffers are scratch, not state).
#[derive(Clone, Copy, Debug)]
pub struct SmcCore {
    pub(super) p: SmcCoreParams,
    /// the observer's state (its matrices are in `p`); unused under ideal sensing
    obs: Observer,
    inv: Option<InverseBoucWen>,
    inv_b: InverseBState,
    /// commanded V̄, newest first: v_hist[i] was computed i+1 steps ago
    v_hist: [f64; MAX_DELAY + 1],
    /// `ȳ^(n)` and `Σ ā_k ȳ^(k)` of the last sample, for eq. (12)
    prev_yn: f64,
    prev_sum_a: f64,
    delta: f64,
    pub(super) latch: FaultLatch,
    pub(super) w: Work,
}

/// A step's work: what a surface and reaching law need at the control instant (`e`, `r_n`,
/// `sum_a`, `delta`), what the step commits, and scratch. Kept in the controller so that a
/// step zeroes and copies nothing; not state (its `Debug` shows nothing).
#[derive(Clone, Copy)]
pub(super) struct Work {
    /// `(ȳ^(k) - ȳ_d^(k))/unit`, `k < n`.
    pub(super) e: [f64; MAX_ORDER],
    /// `ȳ_d^(n)`.
    r_n: f64,
    /// `Σ ā_k ȳ^(k)` at the control instant.
    sum_a: f64,
    /// `Δ̂`, eq. (12).
    delta: f64,
    /// `ȳ^(n)` and `Σ ā_k ȳ^(k)` now, for the next step's eq. (12).
    yn_now: f64,
    sum_a_now: f64,
    /// The observer's measurement update (measured sensing).
    z_corrected: ObserverVector,
    /// Scratch: derivatives now and at the control instant, scaled reference, predictions,
    /// the `1/B` filter's next state.
    now: [f64; MAX_ORDER + 1],
    at_control: [f64; MAX_ORDER + 1],
    r: [f64; MAX_ORDER + 1],
    bank: [ObserverVector; 2],
    inv_b: InverseBState,
}

impl Default for Work {
    fn default() -> Self {
        Self {
            e: [0.0; MAX_ORDER],
            r_n: 0.0,
            sum_a: 0.0,
            delta: 0.0,
            yn_now: 0.0,
            sum_a_now: 0.0,
            z_corrected: [0.0; MAX_OBSERVER_DIM],
            now: [0.0; MAX_ORDER + 1],
            at_control: [0.0; MAX_ORDER + 1],
            r: [0.0; MAX_ORDER + 1],
            bank: [[0.0; MAX_OBSERVER_DIM]; 2],
            inv_b: InverseBState::default(),
        }
    }
}

impl core::fmt::Debug for Work {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("Work { .. }")
    }
}

impl SmcCore {
    pub(super) fn new(p: SmcCoreParams) -> Self {
        let inv = p
            .inverse
            .map(|i| InverseBoucWen::new(i.element, 0.0).expect("validated"));
        Self {
            p,
            obs: Observer::new(),
            inv,
            inv_b: InverseBState::default(),
            v_hist: [0.0; MAX_DELAY + 1],
            prev_yn: 0.0,
            prev_sum_a: 0.0,
            delta: 0.0,
            latch: FaultLatch::default(),
            w: Work::default(),
        }
    }

    /// Is the input complete and finite (position, reference, and in ideal sensing the
    /// derivatives `y^(0..=n)`)?
    #[inline]
    fn input_ok(&self, input: &StepInput<'_>) -> bool {
        if position_input(input).is_none() {
            return false;
        }
        let n = self.p.design.order();
        // one test per slice: a non-finite entry makes the sum non-finite (so does a sum of
        // finite entries beyond 1e308, which no usable reference or state reaches)
        let finite = |x: &[f64]| x.iter().sum::<f64>().is_finite();
        let reference_ok = finite(&input.reference[..input.reference.len().min(n + 1)])
            && input
                .reference_ahead
                .is_none_or(|r| finite(&r[..r.len().min(n + 1)]));
        let derivatives_ok = match self.p.sensing {
            Sensing::Ideal => input
                .derivatives
                .is_some_and(|d| d.len() > n && finite(&d[..=n])),
            Sensing::Measured { .. } => true,
        };
        reference_ok && derivatives_ok
    }

    /// Fault: hold the last command; nothing else changes.
    #[inline]
    pub(super) fn hold(&mut self, f: Fault) -> f64 {
        self.latch.trip(f)
    }

    /// Sense and form the errors into the work buffers (the state is not changed); `false`
    /// when the input is incomplete or not finite.
    #[inline]
    pub(super) fn track(&mut self, input: &StepInput<'_>) -> bool {
        if !self.input_ok(input) {
            return false;
        }
        let p = &self.p;
        let w = &mut self.w;
        let m = &p.design;
        let n = m.order();
        let ws = m.time_scale();
        match &p.sensing {
            Sensing::Measured {
                observer,
                predict_steps,
            } => {
                self.obs.correct_into(observer, input.y, &mut w.z_corrected);
                Observer::derivatives(observer, &w.z_corrected, &mut w.now[..=n]);
                Observer::predicted_derivatives(
                    observer,
                    &w.z_corrected,
                    *predict_steps,
                    &mut w.bank,
                    &mut w.at_control[..=n],
                );
                w.sum_a = m.sum_a(&w.at_control);
                w.sum_a_now = m.sum_a(&w.now);
            }
            Sensing::Ideal => {
                // input_ok has checked that y^(0..=n) are there
                let d = input.derivatives.unwrap_or(&[]);
                let mut scale = 1.0;
                for (k, v) in d.iter().take(n + 1).enumerate() {
                    w.now[k] = v / scale;
                    scale *= ws;
                }
                w.sum_a = m.sum_a(&w.now);
                w.sum_a_now = w.sum_a;
            }
        }
        // with true derivatives the control instant is now
        let at_control = match p.sensing {
            Sensing::Measured { .. } => &w.at_control,
            Sensing::Ideal => &w.now,
        };
        w.yn_now = w.now[n];
        // eq. (12): Δ̂(t) = V(t-T) - y^(n)(t-T) - Σ a_k y^(k)(t-T). The derivatives of the last
        // sample carry y^(n) with the command in force at that instant: with a delay d >= 1 the
        // one applied from it on (computed d samples before it), with no delay the one applied
        // until it (computed one sample before it).
        w.delta = match (p.disturbance, &p.sensing) {
            (DisturbanceEstimate::Observer, Sensing::Measured { observer, .. }) => (0..observer
                .dim())
                .map(|i| observer.disturbance[i] * w.z_corrected[i])
                .sum(),
            (DisturbanceEstimate::Off, _) => 0.0,
            _ => {
                let v_prev = self.v_hist[p.delay.max(1)];
                v_prev - self.prev_yn - self.prev_sum_a
            }
        };
        reference_bar(input, m, uses_prediction(&p.sensing), &mut w.r);
        for k in 0..n {
            w.e[k] = (at_control[k] - w.r[k]) / p.unit_m;
        }
        w.r_n = w.r[n];
        true
    }

    /// eq. (35)-(37): the `e^(n)` that makes `ds_{n-1}/dt = rate` (1/s), with `k` the rest of
    /// `ds_{n-1}/dτ` and `gain` the coefficient of `ē^(n)` in it; then eq. (32)-(33) to the
    /// command, for the step [`SmcCore::track`] prepared. `Some(command)` with the step
    /// committed, or `None` with the core untouched when a value on the way is not finite.
    #[inline]
    pub(super) fn command(&mut self, rate: f64, k: f64, gain: f64) -> Option<f64> {
        let w = &self.w;
        let en = self.p.unit_m * (rate / self.p.design.time_scale() - k) / gain;
        self.actuate(w.r_n + en + w.sum_a + w.delta) // eq. (32)
    }

    /// `V̄_c` → command; commits the step and returns the command (V), or `None` (nothing
    /// committed) if a value on the way is not finite.
    fn actuate(&mut self, v_bar: f64) -> Option<f64> {
        if !v_bar.is_finite() {
            return None;
        }
        let p = &self.p;
        let w = &mut self.w;
        let m = &p.design;
        let v = self.inv_b.step_into(m, v_bar, &mut w.inv_b)?;
        // the inverse hysteresis's new state (element input, h), to commit
        let (u_free, mut inv_state) = match (&self.inv, &p.inverse) {
            (Some(inv), Some(cfg)) => {
                let g = cfg.amp_gain;
                let (u_el, h) = inv.solve(cfg.element.d() * g * v);
                (u_el / g, Some((u_el, h)))
            }
            _ => (v, None),
        };
        if !u_free.is_finite() {
            return None;
        }
        let u = p.limits.clamp(u_free);
        let mut v_applied = v;
        if u != u_free {
            v_applied = match (&self.inv, &p.inverse) {
                (Some(inv), Some(cfg)) => {
                    let g = cfg.amp_gain;
                    let mut model = *inv.model();
                    let wv = model.step(g * u);
                    inv_state = Some((model.input(), model.h()));
                    wv / (cfg.element.d() * g)
                }
                _ => u,
            };
        }
        // What the plant gets, back in V̄ units. Exact when B has no zeros; with zeros it is
        // the static part of B (the 1/B state is not rewound), which only matters while the
        // command is clamped.
        let v_bar_applied = v_bar + m.b0_bar() * (v_applied - v);
        let v_bar_applied = if v_bar_applied.is_finite() {
            v_bar_applied
        } else {
            v_bar
        };
        let inv_ok = inv_state.is_none_or(|(a, b)| a.is_finite() && b.is_finite());
        if !(inv_ok && (w.delta + w.yn_now + w.sum_a_now).is_finite()) {
            return None;
        }
        if let Sensing::Measured { observer, .. } = &p.sensing {
            if !self
                .obs
                .predict_pending(observer, &w.z_corrected, v_bar_applied)
            {
                return None;
            }
            self.obs.commit();
        }
        // commit
        self.inv_b.commit(m, &w.inv_b);
        if let (Some(inv), Some((u_el, h))) = (&mut self.inv, inv_state) {
            inv.set_state(u_el, h);
        }
        for i in (1..=MAX_DELAY).rev() {
            self.v_hist[i] = self.v_hist[i - 1];
        }
        self.v_hist[0] = v_bar_applied;
        self.prev_yn = w.yn_now;
        self.prev_sum_a = w.sum_a_now;
        self.delta = w.delta;
        Some(self.latch.pass(u))
    }

    /// At rest at `op` (see [`crate::Controller::reset`]): nothing changes unless every new
    /// state is finite.
    pub(super) fn reset(&mut self, op: OperatingPoint) -> Result<(), Fault> {
        let fresh = finite_op(op).ok().and_then(|op| self.at_rest(op));
        match fresh {
            Some(()) => Ok(()),
            None => {
                self.latch.trip(Fault::BadInput);
                Err(Fault::BadInput)
            }
        }
    }

    fn at_rest(&mut self, op: OperatingPoint) -> Option<()> {
        let p = &self.p;
        let m = &p.design;
        let u = p.limits.clamp(op.u);
        let mut inv_state = None;
        let v0 = match (&self.inv, &p.inverse) {
            (Some(_), Some(cfg)) => {
                let g = cfg.amp_gain;
                let mut model = BoucWen::new(cfg.element, 0.0);
                let w = model.step(g * u);
                inv_state = Some((model.input(), model.h()));
                w / (cfg.element.d() * g)
            }
            _ => u,
        };
        let v_bar0 = m.b0_bar() * v0;
        let mut inv_b = InverseBState::default();
        inv_b.settle(m, v_bar0);
        let mut prev_y = [0.0; MAX_ORDER + 1];
        prev_y[0] = op.y;
        let prev_sum_a = m.sum_a(&prev_y);
        let delta = v_bar0 - m.a_bar()[0] * op.y;
        let mut obs = Observer::new();
        if let Sensing::Measured { observer, .. } = &p.sensing {
            if !obs.settle(observer, v_bar0, op.y) {
                return None;
            }
        }
        let inv_ok = inv_state.is_none_or(|(a, b): (f64, f64)| a.is_finite() && b.is_finite());
        if !(inv_ok && inv_b.is_finite(m) && all_finite(&[v_bar0, prev_sum_a, delta])) {
            return None;
        }
        if let (Some(inv), Some((u_el, h))) = (&mut self.inv, inv_state) {
            inv.set_state(u_el, h);
        }
        self.inv_b = inv_b;
        self.v_hist = [v_bar0; MAX_DELAY + 1];
        self.prev_yn = prev_y[m.order()];
        self.prev_sum_a = prev_sum_a;
        self.obs = obs;
        self.delta = delta;
        self.latch = FaultLatch::new(u);
        Some(())
    }

    /// Last TDE estimate `Δ̂` (scaled V̄ units).
    pub fn disturbance_estimate(&self) -> f64 {
        self.delta
    }

    /// The parameters.
    pub fn params(&self) -> &SmcCoreParams {
        &self.p
    }

    /// The observer's current disturbance estimate `δ̂` (scaled V̄ units), under measured
    /// sensing.
    pub fn observer_disturbance(&self) -> Option<f64> {
        match &self.p.sensing {
            Sensing::Measured { observer, .. } => Some(self.obs.disturbance(observer)),
            Sensing::Ideal => None,
        }
    }
}

/// Scaled reference derivatives at the control instant into `out[..=n]`.
#[inline]
fn reference_bar(
    input: &StepInput<'_>,
    m: &DesignModel,
    ahead: bool,
    out: &mut [f64; MAX_ORDER + 1],
) {
    let r = if ahead {
        input.reference_ahead.unwrap_or(input.reference)
    } else {
        input.reference
    };
    let mut scale = 1.0;
    for (k, o) in out.iter_mut().enumerate().take(m.order() + 1) {
        *o = r.get(k).copied().unwrap_or(0.0) / scale;
        scale *= m.time_scale();
    }
}

/// The coefficient `(β ω_s)^(n-1)` of `e^(n)` in `ds_{n-1}/dτ` is divided by each step: it
/// must be a normal, finite number (not under- or overflowed by an extreme `β ω_s`).
pub(super) fn usable_gain(gain: f64) -> Result<(), ParamError> {
    if gain.is_finite() && gain >= f64::MIN_POSITIVE {
        Ok(())
    } else {
        Err(ParamError::Constraint {
            name: "beta",
            requirement: "(beta * time_scale)^(n-1) must be a finite, normal number",
        })
    }
}

fn uses_prediction(s: &Sensing) -> bool {
    matches!(s, Sensing::Measured { predict_steps, .. } if *predict_steps > 0)
}
