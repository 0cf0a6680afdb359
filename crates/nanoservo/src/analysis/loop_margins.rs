//! Linear analysis of the sampled loop: gain and phase margins and closed-loop poles.
//!
//! Generic over any linear controller `K(z)` ([`crate::control::ControllerSpec::feedback`]).
//! The plant is the stage linearised about a hysteresis slope (see
//! [`StageConfig::linearised`]), discretised exactly (ZOH) at the control rate, with the
//! computational delay `z^-d`. The controller is the exact discrete transfer function the core
//! runs, rebuilt from its sections. Signals are in sensor volts at the loop break (the plant
//! input), `L(z) = K(z) P(z)`.

use crate::control::{ControllerKind, Params};
use crate::error::{Error, Result};
use crate::lti::{C64, Discretised, StateSpace, zoh};
use crate::stage::StageConfig;

/// Discrete plant from command (V) to sensor output (V), with the computational delay.
pub fn discrete_plant(stage: &StageConfig, hysteresis_slope_m_per_v: f64) -> Result<Discretised> {
    let lin = stage.linearised(hysteresis_slope_m_per_v);
    let d = zoh(&lin, stage.sample_period_s()).map_err(|source| Error::Lti {
        context: "plant discretisation".into(),
        source,
    })?;
    let delayed = StateSpace::delay(stage.timing.computational_delay_samples as usize)
        .series(&d.ss)
        .expect("SISO");
    Ok(Discretised {
        ss: delayed,
        sample_period_s: d.sample_period_s,
    })
}

/// Margins and closed-loop stability of one linearised loop.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct LoopReport {
    /// Hysteresis slope used for the linearisation (m/V).
    pub hysteresis_slope_m_per_v: f64,
    /// Static loop-plant gain, sensor V per command V.
    pub plant_dc_gain: f64,
    /// Smallest upward gain margin over phase crossovers with |L| < 1 (dB); `None` if none.
    pub gain_margin_db: Option<f64>,
    /// Frequency of that phase crossover (Hz).
    pub gain_margin_hz: Option<f64>,
    /// Smallest phase margin over gain crossovers (deg).
    pub phase_margin_deg: Option<f64>,
    /// Frequency of that gain crossover (Hz).
    pub phase_margin_hz: Option<f64>,
    /// Largest closed-loop pole magnitude (< 1 means stable).
    pub spectral_radius: f64,
}

impl LoopReport {
    /// Closed loop asymptotically stable.
    pub fn stable(&self) -> bool {
        self.spectral_radius < 1.0
    }
}

/// Analyse `K` on the stage linearised at `slope`.
pub fn analyse(stage: &StageConfig, controller: &StateSpace, slope: f64) -> Result<LoopReport> {
    analyse_plant(&discrete_plant(stage, slope)?, controller, slope)
}

fn lti_error(source: crate::lti::LtiError) -> Error {
    Error::Lti {
        context: "loop analysis".into(),
        source,
    }
}

/// Largest closed-loop pole magnitude of `controller` on the discrete `plant` (`< 1`: stable),
/// from the eigenvalues of the closed-loop state matrix.
///
/// # Errors
/// The plant is not strictly proper.
pub(crate) fn closed_loop_spectral_radius(
    plant: &Discretised,
    controller: &StateSpace,
) -> Result<f64> {
    let acl = StateSpace::negative_feedback_matrix(&plant.ss, controller).map_err(lti_error)?;
    Ok(acl
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max))
}

/// [`analyse`] on a plant already discretised (at hysteresis slope `slope`, m/V).
///
/// # Errors
/// The loop cannot be evaluated on the unit circle or the plant is not strictly proper.
pub fn analyse_plant(
    plant: &Discretised,
    controller: &StateSpace,
    slope: f64,
) -> Result<LoopReport> {
    let t = plant.sample_period_s;
    let lti = lti_error;
    let loop_at = |f: f64| -> Result<C64> {
        let w = 2.0 * std::f64::consts::PI * f * t;
        let z = C64::new(w.cos(), w.sin());
        Ok(controller.eval(z).map_err(lti)? * plant.ss.eval(z).map_err(lti)?)
    };
    let nyq = 0.5 / t;
    let n = 6000;
    let f_lo: f64 = 0.1;
    let freqs: Vec<f64> = (0..n)
        .map(|i| f_lo * (0.999 * nyq / f_lo).powf(i as f64 / (n - 1) as f64))
        .collect();
    let vals: Vec<C64> = freqs.iter().map(|&f| loop_at(f)).collect::<Result<_>>()?;
    let (mut gm, mut gm_f, mut pm, mut pm_f): (Option<f64>, Option<f64>, Option<f64>, Option<f64>) =
        (None, None, None, None);
    for i in 1..n {
        let (a, b) = (vals[i - 1], vals[i]);
        // gain crossover |L| = 1
        if (a.norm() - 1.0) * (b.norm() - 1.0) <= 0.0 {
            let f = bisect(freqs[i - 1], freqs[i], |f| {
                loop_at(f).map(|l| l.norm() - 1.0)
            })?;
            let l = loop_at(f)?;
            let margin = 180.0 - l.arg().to_degrees().abs();
            if pm.is_none_or(|m| margin < m) {
                pm = Some(margin);
                pm_f = Some(f);
            }
        }
        // phase crossover: L crosses the negative real axis
        if a.im * b.im <= 0.0 && (a.re < 0.0 || b.re < 0.0) {
            let f = bisect(freqs[i - 1], freqs[i], |f| loop_at(f).map(|l| l.im))?;
            let l = loop_at(f)?;
            if l.re < 0.0 && l.norm() < 1.0 {
                let margin = -20.0 * l.norm().log10();
                if gm.is_none_or(|m| margin < m) {
                    gm = Some(margin);
                    gm_f = Some(f);
                }
            }
        }
    }
    let rho = closed_loop_spectral_radius(plant, controller)?;
    Ok(LoopReport {
        hysteresis_slope_m_per_v: slope,
        plant_dc_gain: plant.ss.eval(C64::new(1.0, 0.0)).map_err(lti)?.re,
        gain_margin_db: gm,
        gain_margin_hz: gm_f,
        phase_margin_deg: pm,
        phase_margin_hz: pm_f,
        spectral_radius: rho,
    })
}

fn bisect(mut lo: f64, mut hi: f64, g: impl Fn(f64) -> Result<f64>) -> Result<f64> {
    let glo = g(lo)?;
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        let gm = g(mid)?;
        if (gm <= 0.0) == (glo <= 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// The stage's sampled plant at the three hysteresis slopes (lowest, at `h = 0`, highest `d`),
/// discretised once, for checking many controllers on the same stage (tuning).
#[derive(Clone, Debug)]
pub(crate) struct SlopePlants {
    /// `(slope m/V, plant)`, lowest slope first.
    plants: [(f64, Discretised); 3],
}

impl SlopePlants {
    /// Discretise `stage` at its three hysteresis slopes.
    ///
    /// # Errors
    /// A discretisation fails.
    pub(crate) fn new(stage: &StageConfig) -> Result<Self> {
        let (lo, mid, hi) = stage.hysteresis_slopes();
        Ok(Self {
            plants: [
                (lo, discrete_plant(stage, lo)?),
                (mid, discrete_plant(stage, mid)?),
                (hi, discrete_plant(stage, hi)?),
            ],
        })
    }

    /// Closed-loop pole radius of `controller` at each slope, lowest slope first.
    ///
    /// # Errors
    /// The plant is not strictly proper.
    pub(crate) fn spectral_radii(&self, controller: &StateSpace) -> Result<[f64; 3]> {
        let r = |i: usize| closed_loop_spectral_radius(&self.plants[i].1, controller);
        Ok([r(0)?, r(1)?, r(2)?])
    }

    /// Every closed-loop pole inside the unit circle at every slope: the stability test of
    /// [`LoopReport::stable`] without the margin sweep.
    pub(crate) fn stable(&self, controller: &StateSpace) -> bool {
        self.spectral_radii(controller)
            .is_ok_and(|r| r.iter().all(|&rho| rho < 1.0))
    }

    /// Margins and poles at each slope, lowest slope first.
    ///
    /// # Errors
    /// The loop cannot be evaluated on the unit circle.
    pub(crate) fn reports(&self, controller: &StateSpace) -> Result<[LoopReport; 3]> {
        let r = |i: usize| analyse_plant(&self.plants[i].1, controller, self.plants[i].0);
        Ok([r(0)?, r(1)?, r(2)?])
    }
}

/// Every closed-loop pole of `K` on the linearised stage inside the unit circle at the three
/// hysteresis slopes ([`SlopePlants::stable`] for one controller).
///
/// # Errors
/// The stage cannot be discretised.
pub(crate) fn stable_over_hysteresis(stage: &StageConfig, controller: &StateSpace) -> Result<bool> {
    Ok(SlopePlants::new(stage)?.stable(controller))
}

/// Loop reports at the three hysteresis slopes: lowest, at `h = 0`, and highest (`d`).
///
/// # Errors
/// A discretisation fails or the loop cannot be evaluated on the unit circle.
pub(crate) fn analyse_over_hysteresis(
    stage: &StageConfig,
    controller: &StateSpace,
) -> Result<[LoopReport; 3]> {
    SlopePlants::new(stage)?.reports(controller)
}

/// Loop reports of controller `kind` on `stage` at the three hysteresis slopes; `None` for a
/// controller without a linear feedback (the sliding-mode controllers).
///
/// # Errors
/// The controller cannot be built for the stage, or the analysis fails.
pub fn controller_margins(
    kind: ControllerKind,
    params: &Params,
    stage: &StageConfig,
) -> Result<Option<[LoopReport; 3]>> {
    controller_margins_on(kind, params, stage, stage)
}

/// [`controller_margins`] of the controller designed from `design`, in the loop with `plant`.
///
/// # Errors
/// The controller cannot be built for the design stage, or the analysis fails.
pub fn controller_margins_on(
    kind: ControllerKind,
    params: &Params,
    design: &StageConfig,
    plant: &StageConfig,
) -> Result<Option<[LoopReport; 3]>> {
    match kind.spec().feedback(params, design)? {
        Some(k) => analyse_over_hysteresis(plant, &k).map(Some),
        None => Ok(None),
    }
}
