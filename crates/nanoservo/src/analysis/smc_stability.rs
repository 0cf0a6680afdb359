//! Stability numbers of the proposed controller (section 4) and what sampling does to it.
//!
//! - Convergence region, eq. (54), and settling-time bound, eq. (56), for the printed reaching
//!   law and a TDE error bound `Δ̄` (eq. 15). `Δ̄` is either given or measured: the largest
//!   one-sample change of the TDE estimate in an ideal-sensing run, which is the TDE error
//!   `Δ(t) - Δ(t - T)` when the estimate is exact one sample late.
//! - A stand-in, kept for comparison and labelled so: the linear part of the law (surface
//!   poles at `-1/β`, reaching pole at `-φ1`) emulated by ZOH on a *chain of integrators*, with
//!   exact states ([`emulation_spectral_radius`]). It is not the loop: the law cancels the
//!   design model's own dynamics, which a chain of integrators does not have, and on the
//!   design model itself the sampled loop behaves quite differently
//!   ([`super::sampled_law`]).

use crate::control::{
    AnyController, ControllerKind, LoopBuilder, Params, SensingMode, fotsmc, smc,
};
use crate::error::{Error, Result, Setting};
use crate::lti::{StateSpace, zoh};
use crate::sim::RunSpec;
use crate::stage::StageConfig;
use nalgebra::DMatrix;
use nanoservo_core::smc::stability;

/// Section 4's numbers.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StabilityReport {
    /// Design order `n`.
    pub order: usize,
    /// `β^(n-1)` (s^(n-1)).
    pub beta_pow: f64,
    /// `φ'1` of eq. (49) for `λ̌ = 1` (|s| < 1) and `λ̌ = λ1/λ2` (|s| > 1).
    pub phi1_prime: [f64; 2],
    /// `φ2 Γ(λ3/λ4+1)/Γ(μ2+λ3/λ4+1)`, i.e. `φ'2` of eq. (50) without disturbance.
    pub phi2_prime_nominal: f64,
    /// `Δ̄` used (m/s^n).
    pub delta_bar: f64,
    /// Where `Δ̄` came from.
    pub delta_bar_source: String,
    /// Radius of `σ`, eq. (54) (m).
    pub convergence_radius_m: f64,
    /// eq. (56) without disturbance (`φ'2` nominal), `λ̌ = 1` (s).
    pub settling_time_bound_s: Option<f64>,
    /// eq. (56) with `Δ̄`, for reaching `|s| = 2^(1/(λ3/λ4+μ2)) σ` (where `φ'2` is half its
    /// nominal value) (s).
    pub settling_time_to_twice_region_s: Option<f64>,
    /// Largest `|s_{n-1}|` over the metrics window of the run that measured `Δ̄` (m), if run.
    pub observed_max_surface_m: Option<f64>,
}

/// The stand-in (not the loop; see [`super::sampled_law`] for the design model and the stage):
/// spectral radius of the ZOH emulation of the law's linear part on an `n`-integrator chain:
/// desired closed loop `(s + 1/β)^(n-1) (s + φ1)`, exact states, `delay` samples of
/// computational delay, sample period `t`. Computed in scaled time `τ = t/β`.
pub fn emulation_spectral_radius(
    n: usize,
    beta: f64,
    phi1: f64,
    t: f64,
    delay: usize,
) -> Result<f64> {
    if n < 1 {
        return Err(Error::Argument {
            setting: Setting::DesignOrder,
            value: n.to_string(),
            reason: "must be >= 1".into(),
        });
    }
    // desired polynomial in scaled time s̄ = s β: (s̄ + 1)^(n-1) (s̄ + φ1 β)
    let mut poly = vec![1.0f64];
    let mut mul = |root: f64| {
        let mut next = vec![0.0; poly.len() + 1];
        for (i, &c) in poly.iter().enumerate() {
            next[i] += c;
            next[i + 1] += c * root;
        }
        poly = next;
    };
    for _ in 0..n - 1 {
        mul(1.0);
    }
    mul(phi1 * beta);
    // chain: x_i' = x_{i+1}, x_n' = u = -sum poly[n-i] x_i
    let mut a = DMatrix::zeros(n, n);
    for i in 0..n - 1 {
        a[(i, i + 1)] = 1.0;
    }
    let mut b = DMatrix::zeros(n, 1);
    b[(n - 1, 0)] = 1.0;
    let k = DMatrix::from_fn(1, n, |_, j| -poly[n - j]);
    let ss = StateSpace {
        a,
        b,
        c: DMatrix::zeros(1, n),
        d: DMatrix::zeros(1, 1),
    };
    let d = zoh(&ss, t / beta).map_err(|source| Error::Lti {
        context: "emulation analysis".into(),
        source,
    })?;
    let (phi, gam) = (&d.ss.a, &d.ss.b);
    // state [x; u_{k-1} .. u_{k-delay}]
    let dim = n + delay;
    let mut m = DMatrix::zeros(dim, dim);
    m.view_mut((0, 0), (n, n)).copy_from(phi);
    if delay == 0 {
        m.view_mut((0, 0), (n, n)).copy_from(&(phi + gam * &k));
    } else {
        m.view_mut((0, n + delay - 1), (n, 1)).copy_from(gam);
        m.view_mut((n, 0), (1, n)).copy_from(&k);
        for j in 1..delay {
            m[(n + j, n + j - 1)] = 1.0;
        }
    }
    Ok(m.complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max))
}

/// Section 4's numbers for the paper's controller (ideal sensing, order 10). With
/// `delta_bar = None`, `Δ̄` is measured from an ideal-sensing triangle run at `probe_freq_hz`.
///
/// # Errors
/// The controller cannot be built or its run diverges, or `Δ̄` gives no finite region.
pub fn stability_report(
    params: &Params,
    stage: &StageConfig,
    delta_bar: Option<f64>,
    probe_freq_hz: f64,
) -> Result<StabilityReport> {
    let rp = fotsmc::reaching_params(params)?;
    let n = params.proposed.p.len() + 1;
    let beta_pow = params.proposed.beta.powi(n as i32 - 1);
    let (delta_bar, source, observed) = match delta_bar {
        Some(d) => (d, "given".to_string(), None),
        None => {
            let (d, s) = measure_delta_bar(params, stage, probe_freq_hz)?;
            (
                d,
                format!(
                    "largest one-sample change of the TDE estimate, ideal sensing, \
                     {probe_freq_hz} Hz triangle"
                ),
                Some(s),
            )
        }
    };
    let e = rp.lambda34() + rp.mu2();
    let c2 = stability::phi2_prime(&rp, beta_pow, 0.0, 1.0);
    let sigma = stability::convergence_radius(&rp, beta_pow, delta_bar);
    let twice = 2f64.powf(1.0 / e) * sigma;
    // without disturbance the region is the origin and (50) loses its disturbance term
    // (0/0 at |s| = 0): the bound to "twice the region" is the nominal one
    let phi2_at_twice = if delta_bar == 0.0 {
        c2
    } else {
        stability::phi2_prime(&rp, beta_pow, delta_bar, twice)
    };
    let settling = stability::settling_time_bound(&rp, 1.0, c2);
    let settling_twice = stability::settling_time_bound(&rp, 1.0, phi2_at_twice);
    let finite = [sigma, twice, phi2_at_twice].iter().all(|v| v.is_finite())
        && [settling, settling_twice]
            .iter()
            .flatten()
            .all(|v| v.is_finite());
    if !finite {
        return Err(Error::Argument {
            setting: Setting::DeltaBar,
            value: crate::error::show(delta_bar),
            reason: format!(
                "with these gains it gives no finite convergence region (54) or settling-time \
                 bound (56){}",
                if sigma.is_finite() {
                    format!(
                        ": the region's radius would be {}",
                        crate::error::show(sigma)
                    )
                } else {
                    " (the region's radius overflows)".to_string()
                },
            ),
        });
    }
    Ok(StabilityReport {
        order: n,
        beta_pow,
        phi1_prime: [
            stability::phi1_prime(&rp, 1.0),
            stability::phi1_prime(&rp, rp.lambda12()),
        ],
        phi2_prime_nominal: c2,
        delta_bar,
        delta_bar_source: source,
        convergence_radius_m: sigma,
        settling_time_bound_s: settling,
        settling_time_to_twice_region_s: settling_twice,
        observed_max_surface_m: observed,
    })
}

/// `(Δ̄ in m/s^n, max |s_{n-1}| in m)` from an ideal-sensing run of the proposed controller.
fn measure_delta_bar(params: &Params, stage: &StageConfig, freq_hz: f64) -> Result<(f64, f64)> {
    let lp = LoopBuilder::new(ControllerKind::Fotsmc, params, stage)
        .sensing(SensingMode::Ideal)
        .build()?;
    let spec = RunSpec::triangle(&params.reference, freq_hz);
    let n = lp.order.unwrap_or(10);
    let start = spec.warmup_periods as f64 / spec.freq_hz;
    let (mut prev, mut dmax, mut smax): (Option<f64>, f64, f64) = (None, 0.0, 0.0);
    let plan = smc::plan(params, lp.stage(), SensingMode::Ideal)?;
    let unit = plan.core.position_unit();
    let ws = plan.core.design().time_scale();
    lp.run_probed(&spec, &mut |t, c| {
        if let AnyController::Fotsmc(f) = c {
            let d = f.disturbance_estimate();
            if t >= start {
                if let Some(p) = prev {
                    dmax = dmax.max((d - p).abs());
                }
                smax = smax.max(f.surfaces().last().copied().unwrap_or(0.0).abs() * unit);
            }
            prev = Some(d);
        }
    })?;
    Ok((dmax * ws.powi(n as i32), smax))
}
