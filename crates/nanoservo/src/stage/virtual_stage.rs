//! Sample-by-sample simulation of a [`StageConfig`].
//!
//! The chain is linear except for the hysteresis, and the hysteresis enters the mechanics
//! additively: `w = d v - h` (eq. 2). So the state is split into an exactly integrated linear
//! part and the rate-independent `h`:
//! - linear state `[v; x]`: amplifier output `v` (first-order lag, gain 20) and the mechanics and
//!   sensor `x`, driven by the DAC value (held over the sample: exact ZOH by the matrix
//!   exponential) and by `-h(t)`;
//! - the amplifier target is the DAC value times the gain, clamped to the output range, so `v`
//!   never leaves it and stays monotone within a sample;
//! - `h` is advanced exactly along that monotone path (closed-form Bouc-Wen in the input
//!   variable) at `M` sub-steps per sample, and enters the linear part as a piecewise-linear
//!   input (first-order-hold blocks, composed over the sub-steps).
//!
//! The only approximation is the linear interpolation of `h` between sub-steps (default
//! `M = 4`, 12.5 µs); with the hysteresis removed the stage is the exact ZOH discretisation.

use super::config::{Converter, StageConfig};
use crate::error::{Error, Result, Setting};
use crate::lti::{FohBlocks, StateSpace, foh_blocks};
use crate::util::rng::Rng;
use nalgebra::DMatrix;
use nanoservo_core::bouc_wen::{BoucWen, BoucWenParams};

/// Uniform quantiser with saturation: `2^bits` codes from `min_v` in steps of
/// `(max_v - min_v)/2^bits`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quantizer {
    min: f64,
    lsb: f64,
    top: f64,
}

impl Quantizer {
    /// From a converter description.
    pub fn new(c: &Converter) -> Self {
        let codes = (1u64 << c.bits) as f64;
        Self {
            min: c.min_v,
            lsb: (c.max_v - c.min_v) / codes,
            top: codes - 1.0,
        }
    }
    /// Quantised value and whether it was clipped.
    #[inline]
    pub fn quantize(&self, v: f64) -> (f64, bool) {
        let code = ((v - self.min) / self.lsb).round();
        let clipped = !(0.0..=self.top).contains(&code);
        (self.min + code.clamp(0.0, self.top) * self.lsb, clipped)
    }
    /// Step size (V).
    pub fn lsb(&self) -> f64 {
        self.lsb
    }
}

/// Runtime faults, counted in samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Faults {
    /// Commands outside the DAC range (clipped).
    pub dac_clipped: u64,
    /// Samples in which the amplifier target was outside its output range.
    pub amplifier_saturated: u64,
    /// ADC readings outside its range (clipped).
    pub adc_clipped: u64,
    /// Current run of consecutive clipped ADC readings.
    pub adc_clipped_run: u64,
}

/// The linear part of a plant: mechanics and sensor, and the amplifier's dynamics.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearPart {
    /// Continuous model from free stroke `w` (m) to `[true displacement (m); sensor output (V)]`.
    pub mechanics: StateSpace,
    /// Amplifier bandwidth (Hz); `None` for an instantaneous amplifier (the design-model plant
    /// of ideal sensing).
    pub amplifier_bandwidth_hz: Option<f64>,
}

impl LinearPart {
    /// The stage's own: mechanics, sensor and amplifier as configured.
    pub fn of_stage(cfg: &StageConfig) -> Self {
        Self {
            mechanics: cfg.mechanics_and_sensor(),
            amplifier_bandwidth_hz: Some(cfg.amplifier.bandwidth_hz).filter(|f| f.is_finite()),
        }
    }
}

/// Rows giving the true derivatives `y^(k) = r_k x + g_k w` of the displacement.
#[derive(Clone, Debug)]
struct DerivativeRows {
    rows: Vec<Vec<f64>>,
    input: Vec<f64>,
}

/// The virtual stage: its precomputed maps and state.
#[derive(Clone, Debug)]
pub struct VirtualStage {
    sensor_v_per_m: f64,
    // amplifier
    amp_gain: f64,
    amp_min: f64,
    amp_max: f64,
    amp_decay: f64,
    // hysteresis
    bw: BoucWen,
    // linear part, state [v; x]: x[0] is the amplifier output
    n: usize,
    phi: Vec<f64>,
    gamma_u: Vec<f64>,
    gamma_h: Vec<f64>,
    c_true: Vec<f64>,
    c_sensor: Vec<f64>,
    x: Vec<f64>,
    x_next: Vec<f64>,
    h_sub: Vec<f64>,
    instantaneous_amp: bool,
    derivative_rows: Option<DerivativeRows>,
    mech: StateSpace,
    // converters
    dac: Quantizer,
    adc: Quantizer,
    noise_v: f64,
    rng: Rng,
    // computational delay: ring buffer of commands
    delay: Vec<f64>,
    head: usize,
    faults: Faults,
    // the loop around it
    sample_period_s: f64,
    command_range_v: (f64, f64),
    bias_v: f64,
}

/// The linear part with the amplifier in front, state `[v; x]`: its matrix and the input
/// columns of the amplifier target and of the hysteresis state `h` (the mechanics `ms` driven
/// by the free stroke `d v - h`, the amplifier a first-order lag of corner `wa`).
fn augmented(ms: &StateSpace, d: f64, wa: f64) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let nm = ms.order();
    let n = nm + 1;
    let mut am = DMatrix::zeros(n, n);
    am[(0, 0)] = -wa;
    am.view_mut((1, 0), (nm, 1)).copy_from(&(&ms.b * d));
    am.view_mut((1, 1), (nm, nm)).copy_from(&ms.a);
    let mut b_target = DMatrix::zeros(n, 1);
    b_target[(0, 0)] = wa;
    let mut b_h = DMatrix::zeros(n, 1);
    b_h.view_mut((1, 0), (nm, 1)).copy_from(&(-&ms.b));
    (am, b_target, b_h)
}

/// The input weights of `h` at the `M + 1` sub-step instants of a sample (FOH blocks `f` of
/// one sub-step), flattened by instant.
fn substep_gammas(f: &FohBlocks, m: usize) -> Vec<f64> {
    let n = f.phi.nrows();
    // h over M sub-steps: Gamma_j = Phi_h^(M-1-j) G0 [j < M] + Phi_h^(M-j) G1 [j > 0]
    let mut powers = vec![DMatrix::identity(n, n)];
    for k in 1..=m {
        powers.push(&f.phi * &powers[k - 1]);
    }
    let mut gamma_h = vec![0.0; (m + 1) * n];
    for j in 0..=m {
        let mut g = DMatrix::zeros(n, 1);
        if j < m {
            g += &powers[m - 1 - j] * &f.gamma0;
        }
        if j > 0 {
            g += &powers[m - j] * &f.gamma1;
        }
        gamma_h[j * n..(j + 1) * n].copy_from_slice(g.as_slice());
    }
    gamma_h
}

impl VirtualStage {
    /// Build the stage; `seed` drives the sensor noise. Starts at rest at 0 V.
    pub fn new(cfg: &StageConfig, seed: u64) -> Result<Self> {
        Self::with_linear_part(cfg, &LinearPart::of_stage(cfg), seed)
    }

    /// A plant with the stage's converters, timing, amplifier gain and limits, hysteresis and
    /// noise, but the given linear part (e.g. the design model, for ideal sensing).
    pub fn with_linear_part(cfg: &StageConfig, linear: &LinearPart, seed: u64) -> Result<Self> {
        let t = cfg.sample_period_s();
        let m = cfg.timing.substeps as usize;
        let params: BoucWenParams = cfg.bouc_wen_params().map_err(|source| Error::Param {
            context: "stage hysteresis".into(),
            source,
        })?;
        let a = &cfg.amplifier;
        let instantaneous_amp = linear.amplifier_bandwidth_hz.is_none();
        // an instantaneous amplifier is a held state (v' = 0) set to the target each sample
        let wa = linear
            .amplifier_bandwidth_hz
            .map_or(0.0, |f| 2.0 * std::f64::consts::PI * f);
        // linear part: state [v; x], inputs [amplifier target; h]
        let ms = linear.mechanics.clone();
        if ms.c.nrows() != 2 || ms.b.ncols() != 1 {
            return Err(Error::Lti {
                context: "stage linear part".into(),
                source: crate::lti::LtiError::Dimension {
                    what: "mechanics must map w to [y_true; y_sensor]",
                },
            });
        }
        let n = ms.order() + 1;
        let (am, b_target, b_h) = augmented(&ms, params.d(), wa);
        let lti = |source| Error::Lti {
            context: "stage discretisation".into(),
            source,
        };
        let zoh_t = foh_blocks(&am, &b_target, t).map_err(lti)?;
        let f = foh_blocks(&am, &b_h, t / m as f64).map_err(lti)?;
        let gamma_h = substep_gammas(&f, m);
        let flat = |mat: &DMatrix<f64>| {
            (0..n * n)
                .map(|k| mat[(k / n, k % n)])
                .collect::<Vec<f64>>()
        };
        // a held input: gamma0 + gamma1 of the FOH blocks is the ZOH input matrix
        let g_u = &zoh_t.gamma0 + &zoh_t.gamma1;
        let row = |r: usize| -> Vec<f64> {
            (0..n)
                .map(|i| if i == 0 { 0.0 } else { ms.c[(r, i - 1)] })
                .collect()
        };
        let delay_len = cfg.timing.computational_delay_samples as usize;
        Ok(Self {
            sensor_v_per_m: cfg.sensor_v_per_m(),
            amp_gain: a.gain_v_per_v,
            amp_min: a.min_output_v,
            amp_max: a.max_output_v,
            amp_decay: (-wa * t / m as f64).exp(),
            bw: BoucWen::new(params, 0.0),
            n,
            phi: flat(&zoh_t.phi),
            gamma_u: g_u.as_slice().to_vec(),
            gamma_h,
            c_true: row(0),
            c_sensor: row(1),
            x: vec![0.0; n],
            x_next: vec![0.0; n],
            h_sub: vec![0.0; m + 1],
            instantaneous_amp,
            derivative_rows: None,
            mech: ms,
            dac: Quantizer::new(&cfg.dac),
            adc: Quantizer::new(&cfg.adc),
            noise_v: cfg.sensor.noise_rms_nm * 1e-9 * cfg.sensor_v_per_m(),
            rng: Rng::new(seed),
            delay: vec![0.0; delay_len],
            head: 0,
            faults: Faults::default(),
            sample_period_s: t,
            command_range_v: cfg.command_range(),
            bias_v: cfg.operating_point.bias_v,
        })
    }

    /// Equilibrium with the command `u` (V) held since long before: the stack was raised
    /// monotonically from 0 V (virgin loading curve of the hysteresis), the mechanics are at
    /// rest, and the delay line holds `u`.
    pub fn settle(&mut self, u: f64) {
        let (u_q, _) = self.dac.quantize(u);
        let target = (self.amp_gain * u_q).clamp(self.amp_min, self.amp_max);
        self.bw = BoucWen::new(*self.bw.params(), 0.0);
        self.bw.step(target);
        let h = self.bw.h();
        // (I - Phi) x = Gamma_u target + (sum Gamma_h) h
        let n = self.n;
        let m = self.h_sub.len();
        // the amplifier row is pinned to v = target (an instantaneous amplifier has no input
        // matrix for it)
        let lhs = DMatrix::from_fn(n, n, |i, j| {
            if i == 0 {
                f64::from(j == 0)
            } else {
                f64::from(i == j) - self.phi[i * n + j]
            }
        });
        let rhs = DMatrix::from_fn(n, 1, |i, _| {
            if i == 0 {
                target
            } else {
                self.gamma_u[i] * target + (0..m).map(|j| self.gamma_h[j * n + i]).sum::<f64>() * h
            }
        });
        if let Some(x) = lhs.lu().solve(&rhs) {
            self.x.copy_from_slice(x.as_slice());
        }
        self.x[0] = target;
        self.delay.iter_mut().for_each(|d| *d = u);
    }

    /// Hold command `u` (V, at the amplifier input) through the delay line and DAC for one sample.
    pub fn step(&mut self, u: f64) {
        let u_out = if self.delay.is_empty() {
            u
        } else {
            let out = self.delay[self.head];
            self.delay[self.head] = u;
            self.head = (self.head + 1) % self.delay.len();
            out
        };
        let (u_dac, clipped) = self.dac.quantize(u_out);
        self.faults.dac_clipped += u64::from(clipped);
        let target_raw = self.amp_gain * u_dac;
        let target = target_raw.clamp(self.amp_min, self.amp_max);
        self.faults.amplifier_saturated += u64::from(target != target_raw);

        if self.instantaneous_amp {
            // the output jumps to the target: h jumps with it and then holds
            self.x[0] = target;
            self.bw.step(target);
            let h = self.bw.h();
            self.h_sub.iter_mut().for_each(|x| *x = h);
        } else {
            // amplifier output at the sub-steps (exact), hysteresis along it (exact)
            let mut v = self.x[0];
            self.h_sub[0] = self.bw.h();
            for j in 1..self.h_sub.len() {
                v = target + (v - target) * self.amp_decay;
                self.bw.step(v);
                self.h_sub[j] = self.bw.h();
            }
        }

        let n = self.n;
        for i in 0..n {
            let row = &self.phi[i * n..(i + 1) * n];
            let mut acc = self.gamma_u[i] * target;
            for (a, x) in row.iter().zip(&self.x) {
                acc += a * x;
            }
            for (j, h) in self.h_sub.iter().enumerate() {
                acc += self.gamma_h[j * n + i] * h;
            }
            self.x_next[i] = acc;
        }
        std::mem::swap(&mut self.x, &mut self.x_next);
    }

    /// Prepare [`VirtualStage::true_derivatives`] up to order `n` (the relative degree of the
    /// linear part must be at least `n`; checked).
    pub fn enable_derivatives(&mut self, n: usize) -> Result<()> {
        let a = &self.mech.a;
        let b = &self.mech.b;
        let mut row = self.mech.c.rows(0, 1).into_owned(); // C A^k
        let mut rows = Vec::with_capacity(n + 1);
        let mut input = vec![0.0; n + 1];
        for k in 0..=n {
            rows.push(row.iter().copied().collect::<Vec<f64>>());
            if k < n {
                // y^(k+1) = C A^(k+1) x + C A^k B w
                let g = (&row * b)[(0, 0)];
                let tol = 1e-8 * row.norm() * b.norm();
                if k + 1 < n && g.abs() > tol {
                    return Err(Error::Argument {
                        setting: Setting::Sensing,
                        value: format!("design order {n}"),
                        reason: format!(
                            "the plant's relative degree is {}, below the design order",
                            k + 1
                        ),
                    });
                }
                if k + 1 == n {
                    input[n] = g;
                }
                row = &row * a;
            }
        }
        self.derivative_rows = Some(DerivativeRows { rows, input });
        Ok(())
    }

    /// True derivatives `y^(k)` (m/s^k), `k = 0..=n`, of the displacement at this sample; the
    /// last one just after it, with the command that the delay line applies next (exact with an
    /// instantaneous amplifier). Requires [`VirtualStage::enable_derivatives`].
    pub fn true_derivatives(&self, out: &mut [f64]) {
        let Some(d) = &self.derivative_rows else {
            return;
        };
        let next = if self.delay.is_empty() {
            f64::NAN
        } else {
            self.delay[self.head]
        };
        let w = if next.is_finite() {
            let (u_dac, _) = self.dac.quantize(next);
            let target = (self.amp_gain * u_dac).clamp(self.amp_min, self.amp_max);
            let mut bw = self.bw;
            let h = {
                bw.step(target);
                bw.h()
            };
            self.bw.params().d() * target - h
        } else {
            self.bw.params().d() * self.x[0] - self.bw.h()
        };
        for (k, o) in out.iter_mut().enumerate().take(d.rows.len()) {
            let r = &d.rows[k];
            let mut acc = d.input[k] * w;
            for i in 0..r.len() {
                acc += r[i] * self.x[i + 1];
            }
            *o = acc;
        }
    }

    /// Sample the sensor through the ADC (V): noise, quantisation, clipping.
    pub fn read_adc(&mut self) -> f64 {
        let mut v = self.sensor_voltage();
        if self.noise_v > 0.0 {
            v += self.noise_v * self.rng.gaussian();
        }
        let (q, clipped) = self.adc.quantize(v);
        if clipped {
            self.faults.adc_clipped += 1;
            self.faults.adc_clipped_run += 1;
        } else {
            self.faults.adc_clipped_run = 0;
        }
        q
    }

    /// Noise-free sensor output (V).
    pub fn sensor_voltage(&self) -> f64 {
        self.c_sensor.iter().zip(&self.x).map(|(c, x)| c * x).sum()
    }

    /// True displacement (m).
    pub fn position(&self) -> f64 {
        self.c_true.iter().zip(&self.x).map(|(c, x)| c * x).sum()
    }

    /// Stack voltage (V).
    pub fn stack_voltage(&self) -> f64 {
        self.x[0]
    }

    /// Hysteresis state `h` (m).
    pub fn hysteresis_state(&self) -> f64 {
        self.bw.h()
    }

    /// Nominal sensor sensitivity (V/m).
    pub fn sensor_v_per_m(&self) -> f64 {
        self.sensor_v_per_m
    }

    /// Fault counters.
    pub fn faults(&self) -> Faults {
        self.faults
    }

    /// All plant states finite.
    pub fn is_finite(&self) -> bool {
        self.x.iter().all(|v| v.is_finite()) && self.bw.h().is_finite()
    }

    /// Sample period of the loop around it (s).
    pub fn sample_period_s(&self) -> f64 {
        self.sample_period_s
    }

    /// Computational delay between reading the ADC and the command reaching the DAC (samples).
    pub fn delay_samples(&self) -> usize {
        self.delay.len()
    }

    /// Usable command range at the amplifier input (V), see [`StageConfig::command_range`].
    pub fn command_range_v(&self) -> (f64, f64) {
        self.command_range_v
    }

    /// The operating point's command (V), held since long before a run starts.
    pub fn bias_v(&self) -> f64 {
        self.bias_v
    }

    /// Highest derivative [`VirtualStage::true_derivatives`] gives, once enabled.
    pub fn derivative_order(&self) -> Option<usize> {
        self.derivative_rows.as_ref().map(|d| d.rows.len() - 1)
    }
}
