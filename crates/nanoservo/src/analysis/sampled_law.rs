//! The sampled loop of a sliding-mode law, linearised about the reference: its closed-loop
//! poles at the loop's rate, on the design model or on the stage, with exact states or with the
//! observer, with or without the prediction over the computational delay.
//!
//! The linearisation is the law as the core runs it, with what has no slope at `e = 0` left
//! out: the terminal terms `α sig(s_j)^(p/q)` (`p/q > 1`: zero slope) and the switching terms
//! (`φ2 D^-μ2 sig(s)^(λ3/λ4)` of the proposed law, `k_switch sign(s)` of the LSMC: infinite
//! slope, no linearisation; they act as bounded, chattering inputs). What remains is linear:
//!
//! ```text
//! s = Σ c_i ē^(i),  c_i = binom(n-1, i) (β ω_s)^i        (19) without the terminal terms
//! rate = -φ1 D^-μ1 s   (proposed; Oustaloup sections as run; D^0 for the integer-order law)
//!      = -k_linear s   (LSMC)
//! ē^(n)* = (rate/ω_s - Σ c_i ē^(i+1)) / c_(n-1)          (35)-(37)
//! V̄ = ē^(n)* + Σ ā_k ȳ^(k) + Δ̂,  v = (1/b̄0) (1/B) V̄      (32), (33)
//! Δ̂ = V̄(t-2T) - [ȳ^(n) + Σ ā_k ȳ^(k)](t-T)                (12), the core's pairing
//! ```
//!
//! The plant is the continuous model from the linearised command `v` to the position, held
//! over each sample (exact ZOH), behind the stage's computational delay: the design model of
//! the law's order (all-pole; what the law was designed for) or the stage's whole chain
//! (amplifier, ten mechanical poles, sensor). With the inverse hysteresis on, the
//! inverse and the element cancel exactly (the element's output is `d g v`), so the plant is
//! linear at the slope `d`; without it, at the slope `d - α1` of the centred loop.
//!
//! - **Exact states**: the plant's true `ȳ^(0..=n)` (its relative degree must be at least `n`);
//!   "delay compensated" means a perfect prediction, i.e. the loop without computational
//!   delay.
//! - **Observer**: the measured-sensing observer (Kalman gain, disturbance state, delay line) on
//!   the sampled measured position; "delay compensated" is its one-step prediction.
//!
//! The closed loop is one linear map of the stacked state (plant, input line, observer, TDE
//! memory, Oustaloup sections, `1/B`); its matrix is built column by column by applying one
//! step of the loop to each unit state, so the step reads like the core's code. Under first-mode
//! shifts the plant moves and the controller stays designed for the nominal stage.

use crate::control::smc::{
    self, DesignSpec, DisturbanceChoice, ObserverMatrices, core_design_model, observer_matrices,
    observer_tuning, stage_design,
};
use crate::control::{ControllerKind, Params, fotsmc::ReachingLawChoice};
use crate::error::{Error, Result, Setting};
use crate::lti::{C64, Section, StateSpace, zoh};
use crate::stage::StageConfig;
use nalgebra::{DMatrix, DVector};
use nanoservo_core::filter::fractional::OustaloupParams;
use std::f64::consts::PI;

/// The plant the law is closed around.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LawPlant {
    /// The all-pole design model of the law's order, built from the (shifted) stage.
    DesignModel,
    /// The stage's whole linear chain: amplifier, mechanics, sensor.
    Stage,
}

/// What the law knows of the plant's state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LawSensing {
    /// The true derivatives `y^(0..=n)` (ideal sensing).
    ExactStates,
    /// The measured-sensing observer on the sampled position.
    Observer,
}

/// One sampled loop to analyse.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledLaw {
    /// [`ControllerKind::Fotsmc`] or [`ControllerKind::Lsmc`].
    pub controller: ControllerKind,
    /// Design order `n`.
    pub order: usize,
    /// `β` of the surfaces (s).
    pub beta_s: f64,
    /// The plant.
    pub plant: LawPlant,
    /// The sensing.
    pub sensing: LawSensing,
    /// Predict over the computational delay (exact states: perfectly).
    pub delay_compensated: bool,
    /// First-mode frequency and damping shift of the plant (%; the design stays nominal).
    pub mode1_shift_pct: f64,
}

/// A closed-loop pole as a frequency and a damping.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PoleInfo {
    /// `|ln z|/(2π T)` (Hz).
    pub freq_hz: f64,
    /// `-Re(ln z)/|ln z|` (negative: growing).
    pub zeta: f64,
    /// `|z|`.
    pub magnitude: f64,
}

/// The closed-loop poles of one sampled loop.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SampledLawReport {
    /// Controller.
    pub controller: ControllerKind,
    /// Design order.
    pub order: usize,
    /// `β` (s).
    pub beta_s: f64,
    /// Plant.
    pub plant: LawPlant,
    /// Sensing.
    pub sensing: LawSensing,
    /// Loop rate (Hz).
    pub rate_hz: f64,
    /// The stage's computational delay (samples).
    pub delay_samples: usize,
    /// Predicted over the delay.
    pub delay_compensated: bool,
    /// First-mode shift of the plant (%).
    pub mode1_shift_pct: f64,
    /// Largest closed-loop pole magnitude.
    pub spectral_radius: f64,
    /// `spectral_radius < 1`.
    pub stable: bool,
    /// The least damped complex poles (up to four with `ζ < 0.1`), least damped first.
    pub least_damped: Vec<PoleInfo>,
    /// States of the closed loop.
    pub states: usize,
}

/// Exact-states readout of the plant: `ȳ^(k) = C Ā^k x + in_k u` (scaled time).
struct Readout {
    rows: Vec<DMatrix<f64>>,
    input: Vec<f64>,
}

/// The plant from `v` (V) to `[position (m); measured position (m)]`, continuous, physical time.
fn plant_model(
    params: &Params,
    stage: &StageConfig,
    kind: LawPlant,
    n: usize,
) -> Result<StateSpace> {
    let lti = |source| Error::Lti {
        context: "sampled-loop plant".into(),
        source,
    };
    let d = stage
        .bouc_wen_params()
        .map_err(crate::control::param_err("stage hysteresis"))?
        .d();
    let slope = if params.smc.inverse_hysteresis {
        d
    } else {
        stage.hysteresis_slopes().1
    };
    match kind {
        LawPlant::DesignModel => {
            let spec = stage_design(stage, n)?;
            let ss = spec.model.realise().map_err(lti)?.scaled(slope / d);
            let c = DMatrix::from_fn(2, ss.order(), |_, j| ss.c[(0, j)]);
            Ok(StateSpace {
                c,
                d: DMatrix::zeros(2, 1),
                ..ss
            })
        }
        LawPlant::Stage => {
            let wa = 2.0 * PI * stage.amplifier.bandwidth_hz;
            let amp = Section {
                num: [0.0, 0.0, stage.amplifier.gain_v_per_v * wa * slope],
                den: [0.0, 1.0, wa],
            }
            .realise()
            .map_err(lti)?;
            let chain = amp.series(&stage.mechanics_and_sensor()).map_err(lti)?;
            let mut c = chain.c.clone();
            let s = stage.sensor_v_per_m();
            for j in 0..c.ncols() {
                c[(1, j)] /= s;
            }
            Ok(StateSpace { c, ..chain })
        }
    }
}

/// The true `ȳ^(0..=n)` of output 0 in scaled time, or an error if the plant's relative degree
/// is below `n` (its `n`-th derivative would carry impulses of the held input).
fn readout(p: &StateSpace, n: usize, ws: f64) -> Result<Readout> {
    let a = &p.a / ws;
    let b = &p.b / ws;
    let mut row = p.c.rows(0, 1).into_owned();
    let mut rows = Vec::with_capacity(n + 1);
    let mut input = vec![0.0; n + 1];
    let scale = row.norm() * b.norm();
    for k in 0..=n {
        rows.push(row.clone());
        let markov = (&row * &b)[(0, 0)];
        if k + 1 < n && markov.abs() > 1e-9 * scale.max(f64::MIN_POSITIVE) {
            return Err(Error::Argument {
                setting: Setting::DesignOrder,
                value: n.to_string(),
                reason: format!(
                    "exact states of order {n} need a plant of relative degree >= {n}; this \
                     one's is {}",
                    k + 1
                ),
            });
        }
        if k == n - 1 {
            input[n] = markov;
        }
        row = &row * &a;
    }
    Ok(Readout { rows, input })
}

/// A cascade of the core's sections as one discrete state-space model.
fn cascade(sections: &[nanoservo_core::filter::Biquad]) -> StateSpace {
    sections.iter().fold(StateSpace::gain(1.0), |acc, s| {
        acc.series(&StateSpace::from_biquad(s))
            .expect("SISO sections")
    })
}

/// The closed loop of `case` as one linear map `X_(k+1) = M X_k`.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledLoop {
    /// `M`.
    pub matrix: DMatrix<f64>,
    /// The row reading the true position (m) from `X`.
    pub position: DMatrix<f64>,
    /// States of the plant: the first ones of `X`, in the realisation of
    /// [`Zpk::realise`](crate::lti::Zpk::realise) of the plant's model (for the design model,
    /// [`DesignSpec::model`](crate::control::smc::DesignSpec)).
    pub plant_states: usize,
}

/// The closed-loop poles of `case` on `stage` (the design stage; the plant is `stage` with the
/// case's first-mode shift).
///
/// # Errors
/// As [`sampled_loop`].
pub fn sampled_law(
    params: &Params,
    stage: &StageConfig,
    case: &SampledLaw,
) -> Result<SampledLawReport> {
    let t = stage.sample_period_s();
    let m = sampled_loop(params, stage, case)?;
    let eig: Vec<C64> = m.matrix.complex_eigenvalues().iter().copied().collect();
    let spectral_radius = eig.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let mut poles: Vec<PoleInfo> = eig
        .iter()
        .filter(|z| z.im > 0.0 && z.norm() > 1e-9)
        .map(|z| {
            let s = z.ln() / t;
            PoleInfo {
                freq_hz: s.norm() / (2.0 * PI),
                zeta: -s.re / s.norm(),
                magnitude: z.norm(),
            }
        })
        .filter(|p| p.zeta < 0.1)
        .collect();
    poles.sort_by(|a, b| a.zeta.total_cmp(&b.zeta));
    poles.truncate(4);
    Ok(SampledLawReport {
        controller: case.controller,
        order: case.order,
        beta_s: case.beta_s,
        plant: case.plant,
        sensing: case.sensing,
        rate_hz: stage.timing.sample_rate_hz,
        delay_samples: stage.timing.computational_delay_samples as usize,
        delay_compensated: case.delay_compensated,
        mode1_shift_pct: case.mode1_shift_pct,
        spectral_radius,
        stable: spectral_radius < 1.0,
        least_damped: poles,
        states: m.matrix.nrows(),
    })
}

/// The closed loop of `case` on `stage` as one matrix.
///
/// # Errors
/// A controller without a sliding-mode law, an order the design cannot give, exact states on a
/// plant of too low a relative degree, a shift out of range, or a design that fails.
pub fn sampled_loop(
    params: &Params,
    stage: &StageConfig,
    case: &SampledLaw,
) -> Result<SampledLoop> {
    let n = case.order;
    let t = stage.sample_period_s();
    let delay = stage.timing.computational_delay_samples as usize;
    // the law, designed for the nominal stage
    let spec = stage_design(stage, n)?;
    let design = core_design_model(&spec, t)?;
    let ws = design.time_scale();
    let a_bar = design.a_bar().to_vec();
    let b0 = design.b0_bar();
    let inv_b = cascade(design.inverse_b_sections());
    let (reach_gain, reach) = reaching_law(params, case.controller, t)?;
    let c = surface_coefficients(n, case.beta_s * ws);
    let gain = c[n - 1];
    // the plant, shifted
    let plant_stage = if case.mode1_shift_pct != 0.0 {
        stage.with_mode1_shift(case.mode1_shift_pct)?
    } else {
        stage.clone()
    };
    let plant_c = plant_model(params, &plant_stage, case.plant, n)?;
    let plant = zoh(&plant_c, t).map_err(|source| Error::Lti {
        context: "sampled-loop plant".into(),
        source,
    })?;
    let Sensing {
        exact,
        obs,
        obs_predict,
        plant_delay,
    } = sensing(params, stage, case, &spec, &plant_c, ws)?;
    let np = plant.ss.order();
    let at = StateLayout::new(
        np,
        delay,
        obs.as_ref().map_or(0, |o| o.phi.nrows()),
        reach.order(),
        inv_b.order(),
    );
    let step = LoopStep {
        n,
        ws,
        a_bar,
        b0,
        inv_b,
        reach_gain,
        reach,
        c,
        gain,
        plant: plant.ss,
        exact,
        obs,
        obs_predict,
        plant_delay,
        disturbance: params.smc.disturbance_estimate,
        at,
    };
    let dim = step.at.dim;
    let mut m = DMatrix::zeros(dim, dim);
    for j in 0..dim {
        let mut e = DVector::zeros(dim);
        e[j] = 1.0;
        m.set_column(j, &step.step(&e));
    }
    let mut position = DMatrix::zeros(1, dim);
    position
        .view_mut((0, 0), (1, np))
        .copy_from(&step.plant.c.rows(0, 1));
    Ok(SampledLoop {
        matrix: m,
        position,
        plant_states: np,
    })
}

/// What the law reads of the plant: exact states or the observer (with its prediction over
/// the delay when compensated), and the samples between the command and the plant.
struct Sensing {
    exact: Option<Readout>,
    obs: Option<ObserverMatrices>,
    obs_predict: Option<DMatrix<f64>>,
    plant_delay: usize,
}

/// The sensing of `case`: the exact-states readout of `plant_c` or the observer designed for
/// `spec`; the observer's disturbance estimate needs the observer.
fn sensing(
    params: &Params,
    stage: &StageConfig,
    case: &SampledLaw,
    spec: &DesignSpec,
    plant_c: &StateSpace,
    ws: f64,
) -> Result<Sensing> {
    let (n, t) = (case.order, stage.sample_period_s());
    let delay = stage.timing.computational_delay_samples as usize;
    let exact = match case.sensing {
        LawSensing::ExactStates => Some(readout(plant_c, n, ws)?),
        LawSensing::Observer => None,
    };
    let obs = match case.sensing {
        LawSensing::Observer => Some(observer_matrices(
            spec,
            t,
            delay,
            &observer_tuning(stage, &params.smc),
        )?),
        LawSensing::ExactStates => None,
    };
    if params.smc.disturbance_estimate == DisturbanceChoice::Observer && obs.is_none() {
        return Err(Error::Argument {
            setting: Setting::Sensing,
            value: "exact states".into(),
            reason: "smc.disturbance_estimate = \"observer\" needs the observer".into(),
        });
    }
    let predict = match (case.sensing, case.delay_compensated) {
        (LawSensing::Observer, true) => delay,
        _ => 0,
    };
    let plant_delay = match (case.sensing, case.delay_compensated) {
        (LawSensing::ExactStates, true) => 0,
        _ => delay,
    };
    let obs_predict = obs.as_ref().map(|o| {
        let mut m = o.deriv.clone();
        for _ in 0..predict {
            m = &m * &o.phi;
        }
        m
    });
    Ok(Sensing {
        exact,
        obs,
        obs_predict,
        plant_delay,
    })
}

/// The reaching law's linear part: its gain and the filter on `s` (the proposed law's
/// `φ1 D^-μ1` as Oustaloup sections, or 1 for the integer-order law; the LSMC's `k_linear`).
fn reaching_law(params: &Params, controller: ControllerKind, t: f64) -> Result<(f64, StateSpace)> {
    match controller {
        ControllerKind::Fotsmc => {
            let rp = crate::control::fotsmc::reaching_params(params)?;
            let filter = match params.proposed.reaching_law {
                ReachingLawChoice::Integer => StateSpace::gain(1.0),
                ReachingLawChoice::Fractional => {
                    let [lo, hi] = params.smc.oustaloup_band_hz;
                    let o = OustaloupParams::new(-rp.mu1(), lo, hi, params.smc.oustaloup_n, t)
                        .map_err(crate::control::param_err("D^-mu1"))?;
                    cascade(o.sections())
                }
            };
            Ok((rp.phi1(), filter))
        }
        ControllerKind::Lsmc => Ok((params.lsmc.k_linear, StateSpace::gain(1.0))),
        other => Err(Error::Argument {
            setting: Setting::Controller,
            value: other.name().into(),
            reason: "the sampled-loop analysis is for the sliding-mode laws (fotsmc, lsmc)".into(),
        }),
    }
}

/// The surface's coefficients `c_i = binom(n-1, i) bw^i`, `i = 0..n` (`bw = β ω_s`).
fn surface_coefficients(n: usize, bw: f64) -> Vec<f64> {
    let mut c = vec![0.0; n];
    let mut binom = 1.0;
    for (i, ci) in c.iter_mut().enumerate() {
        *ci = binom * bw.powi(i as i32);
        binom = binom * (n - 1 - i) as f64 / (i + 1) as f64;
    }
    c
}

/// Where each part of the closed loop's stacked state starts: plant, input line, observer,
/// `V̄(t-T)`, `V̄(t-2T)`, the TDE's `P(t-T)`, reaching filter, `1/B`.
#[derive(Clone, Copy)]
struct StateLayout {
    /// Input line length (at least 1).
    line: usize,
    dim_o: usize,
    nr: usize,
    nb: usize,
    i_line: usize,
    i_obs: usize,
    i_v1: usize,
    i_v2: usize,
    i_p: usize,
    i_r: usize,
    i_b: usize,
    /// Dimension of the stacked state.
    dim: usize,
}

impl StateLayout {
    /// The layout for `np` plant states, `delay` samples of input line, `dim_o` observer
    /// states, `nr` reaching-filter and `nb` `1/B` states.
    fn new(np: usize, delay: usize, dim_o: usize, nr: usize, nb: usize) -> Self {
        let line = delay.max(1);
        let i_line = np;
        let i_obs = i_line + line;
        let i_v1 = i_obs + dim_o;
        let (i_v2, i_p) = (i_v1 + 1, i_v1 + 2);
        let i_r = i_p + 1;
        let i_b = i_r + nr;
        let dim = i_b + nb;
        StateLayout {
            line,
            dim_o,
            nr,
            nb,
            i_line,
            i_obs,
            i_v1,
            i_v2,
            i_p,
            i_r,
            i_b,
            dim,
        }
    }
}

/// One step of the linearised sampled loop: the law as the core runs it, the input line and
/// the held plant.
struct LoopStep {
    /// Design order.
    n: usize,
    /// Time scale `ω_s`.
    ws: f64,
    a_bar: Vec<f64>,
    b0: f64,
    /// `1/B` as a state-space model.
    inv_b: StateSpace,
    reach_gain: f64,
    /// The reaching law's filter on `s`.
    reach: StateSpace,
    /// Surface coefficients and the last one.
    c: Vec<f64>,
    gain: f64,
    /// The held plant (outputs: position, measured position).
    plant: StateSpace,
    exact: Option<Readout>,
    obs: Option<ObserverMatrices>,
    obs_predict: Option<DMatrix<f64>>,
    /// Samples between the command and the plant.
    plant_delay: usize,
    disturbance: DisturbanceChoice,
    at: StateLayout,
}

impl LoopStep {
    /// `Σ ā_k y_k`.
    fn sum_a(&self, y: &[f64]) -> f64 {
        self.a_bar.iter().zip(y).map(|(a, v)| a * v).sum()
    }

    /// The law's `ȳ^(0..=n)` at the instant and as the control uses them (predicted over the
    /// delay), and the observer's corrected state (empty with exact states).
    fn states(&self, x: &DVector<f64>, y_meas: f64) -> (Vec<f64>, Vec<f64>, DVector<f64>) {
        let n = self.n;
        let (i_line, i_obs, dim_o) = (self.at.i_line, self.at.i_obs, self.at.dim_o);
        let dot = |row: &DMatrix<f64>, x: &DVector<f64>, from: usize| -> f64 {
            (0..row.ncols()).map(|j| row[(0, j)] * x[from + j]).sum()
        };
        let mut now = vec![0.0; n + 1];
        let mut ctl = vec![0.0; n + 1];
        let mut z_c = DVector::zeros(dim_o);
        if let Some(r) = &self.exact {
            // the input in force at the instant (the core's convention)
            let u_force = x[i_line + self.plant_delay.max(1) - 1];
            for k in 0..=n {
                now[k] = dot(&r.rows[k], x, 0) + r.input[k] * u_force;
            }
            ctl.clone_from(&now);
        }
        if let (Some(o), Some(op)) = (&self.obs, &self.obs_predict) {
            let z = x.rows(i_obs, dim_o).into_owned();
            let innov = y_meas - (&o.c * &z)[(0, 0)];
            z_c = &z + &o.gain * innov;
            for k in 0..=n {
                now[k] = (o.deriv.rows(k, 1) * &z_c)[(0, 0)];
                ctl[k] = (op.rows(k, 1) * &z_c)[(0, 0)];
            }
        }
        (now, ctl, z_c)
    }

    /// The next stacked state from `x`.
    fn step(&self, x: &DVector<f64>) -> DVector<f64> {
        let n = self.n;
        let StateLayout {
            line,
            dim_o,
            nr,
            nb,
            i_line,
            i_obs,
            i_v1,
            i_v2,
            i_p,
            i_r,
            i_b,
            dim,
        } = self.at;
        let np = self.plant.order();
        let (reach, inv_b, plant) = (&self.reach, &self.inv_b, &self.plant);
        let mut out = DVector::zeros(dim);
        let xp = x.rows(0, np).into_owned();
        let y_meas = (plant.c.rows(1, 1) * &xp)[(0, 0)];
        let (now, ctl, z_c) = self.states(x, y_meas);
        let p_now = now[n] + self.sum_a(&now);
        let delta = match (self.disturbance, &self.obs) {
            (DisturbanceChoice::Observer, Some(o)) => (&o.disturbance * &z_c)[(0, 0)],
            (DisturbanceChoice::Off, _) => 0.0,
            _ => x[i_v2] - x[i_p],
        };
        let c = &self.c;
        let s: f64 = (0..n).map(|i| c[i] * ctl[i]).sum();
        let k_rest: f64 = (0..n - 1).map(|i| c[i] * ctl[i + 1]).sum();
        let xi = x.rows(i_r, nr).into_owned();
        let filtered = (&reach.c * &xi)[(0, 0)] + reach.d[(0, 0)] * s;
        out.rows_mut(i_r, nr)
            .copy_from(&(&reach.a * &xi + &reach.b * s));
        let rate = -self.reach_gain * filtered;
        let en = (rate / self.ws - k_rest) / self.gain;
        let v_bar = en + self.sum_a(&ctl) + delta;
        let beta = x.rows(i_b, nb).into_owned();
        let v = ((&inv_b.c * &beta)[(0, 0)] + inv_b.d[(0, 0)] * v_bar) / self.b0;
        out.rows_mut(i_b, nb)
            .copy_from(&(&inv_b.a * &beta + &inv_b.b * v_bar));
        if let Some(o) = &self.obs {
            out.rows_mut(i_obs, dim_o)
                .copy_from(&(&o.phi * &z_c + &o.gamma * v_bar));
        }
        out[i_v1] = v_bar;
        out[i_v2] = x[i_v1];
        out[i_p] = p_now;
        let u_applied = if self.plant_delay == 0 {
            v
        } else {
            x[i_line + self.plant_delay - 1]
        };
        out.rows_mut(0, np)
            .copy_from(&(&plant.a * &xp + &plant.b * u_applied));
        out[i_line] = v;
        for j in 1..line {
            out[i_line + j] = x[i_line + j - 1];
        }
        out
    }
}

/// The printed order-10 law (`β` as printed) and the shipped measured-sensing design (order
/// `smc.measured_order`, `smc.measured_beta`), as `(name, order, β)`.
pub(crate) fn law_designs(params: &Params) -> [(&'static str, usize, f64); 2] {
    [
        (
            "printed",
            smc::design_order(params, crate::control::SensingMode::Ideal),
            params.proposed.beta,
        ),
        (
            "shipped",
            params.smc.measured_order,
            params.smc.measured_beta,
        ),
    ]
}

/// The cases `analyze` and the report show, as `(law name, case)`: the proposed controller's
/// printed order-10 law and shipped measured design, each on its design model and on the stage,
/// with exact states (where the plant's relative degree allows) and with the observer, with and
/// without the delay compensated; then under each first-mode shift in `shifts_pct`, the
/// printed law on its design model with exact states and the shipped design on the stage with
/// the observer, both compensated (as they run).
pub fn standard_cases(
    params: &Params,
    stage: &StageConfig,
    shifts_pct: &[f64],
) -> Vec<(&'static str, SampledLaw)> {
    let m = &stage.mechanics;
    // the position's relative degree: the amplifier's pole and the mechanics' excess poles
    let stage_relative_degree = 1 + 2 * (m.modes.len() - m.antiresonances.len());
    let case = |(name, order, beta): (&'static str, usize, f64), plant, sensing, comp, shift| {
        (
            name,
            SampledLaw {
                controller: ControllerKind::Fotsmc,
                order,
                beta_s: beta,
                plant,
                sensing,
                delay_compensated: comp,
                mode1_shift_pct: shift,
            },
        )
    };
    let mut out = Vec::new();
    let [printed, shipped] = law_designs(params);
    for law in [printed, shipped] {
        for plant in [LawPlant::DesignModel, LawPlant::Stage] {
            for sensing in [LawSensing::ExactStates, LawSensing::Observer] {
                // exact states of order n need a relative degree of at least n
                if plant == LawPlant::Stage
                    && sensing == LawSensing::ExactStates
                    && law.1 > stage_relative_degree
                {
                    continue;
                }
                for comp in [true, false] {
                    out.push(case(law, plant, sensing, comp, 0.0));
                }
            }
        }
    }
    for &shift in shifts_pct {
        out.push(case(
            printed,
            LawPlant::DesignModel,
            LawSensing::ExactStates,
            true,
            shift,
        ));
        out.push(case(
            shipped,
            LawPlant::Stage,
            LawSensing::Observer,
            true,
            shift,
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The stage plant's measured row is the linearised stage of the margins' analysis (built
    /// another way: amplifier and sensor sections around the mechanics), per metre; its
    /// position row is that without the sensor's low-pass.
    #[test]
    fn the_stage_plant_is_the_linearised_stage() {
        let params = Params::paper();
        let stage = StageConfig::reference();
        let p = plant_model(&params, &stage, LawPlant::Stage, 2).unwrap();
        let d = stage.bouc_wen_params().unwrap().d();
        let lin = stage.linearised(d);
        let s = stage.sensor_v_per_m();
        let ws = 2.0 * PI * stage.sensor.bandwidth_hz;
        for f in [10.0, 716.0, 3000.0, 9000.0] {
            let jw = C64::new(0.0, 2.0 * PI * f);
            let row = |r: usize| StateSpace {
                c: p.c.rows(r, 1).into_owned(),
                d: DMatrix::zeros(1, 1),
                ..p.clone()
            };
            let measured = row(1).eval(jw).unwrap();
            let want = lin.eval(jw).unwrap() / s;
            assert!((measured / want - 1.0).norm() < 1e-9, "{f} Hz");
            let position = row(0).eval(jw).unwrap();
            let sensor = C64::new(ws, 0.0) / (jw + ws);
            assert!((position * sensor / want - 1.0).norm() < 1e-9, "{f} Hz");
        }
    }
}
