//! Stage description (TOML). Field names carry their units; [`StageSections::validate`] checks
//! every value and names the field in its error.

use crate::error::{Error, Result, Setting};
use crate::lti::{C64, Section, StateSpace, Zpk};
use nanoservo_core::bouc_wen::BoucWenParams;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::path::Path;

/// Loop rate of ideal sensing (Hz), see [`StageConfig::idealised_timing`].
pub const IDEAL_SENSING_RATE_HZ: f64 = 1.0e6;

/// The embedded reference stage (see `data/reference_stage.toml` for every value's reason).
pub const REFERENCE_STAGE_TOML: &str = include_str!("../../data/reference_stage.toml");

/// Example stages that are not the paper's hardware, `(name, TOML)`: `data/stages/*.toml`,
/// each file's header says what it exercises (the identification tests run on them).
pub const EXAMPLE_STAGES_TOML: [(&str, &str); 3] = [
    ("stage_b", include_str!("../../data/stages/stage_b.toml")),
    ("stage_c", include_str!("../../data/stages/stage_c.toml")),
    ("stage_d", include_str!("../../data/stages/stage_d.toml")),
];

/// A complete stage, validated: converters, amplifier, hysteresis, mechanics, sensor. Its
/// sections are read through [`StageSections`] (`stage.timing.sample_rate_hz`); it is made
/// only by validation ([`StageConfig::from_toml_str`], [`StageSections::validate`],
/// [`StageConfig::with`]), so every model derived from it exists.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(transparent)]
pub struct StageConfig {
    sections: StageSections,
}

impl std::ops::Deref for StageConfig {
    type Target = StageSections;
    /// The sections, to read (a validated stage is changed only through
    /// [`StageConfig::with`]).
    fn deref(&self) -> &StageSections {
        &self.sections
    }
}

/// A stage's sections as a file has them, not yet validated: what [`StageConfig::with`]
/// hands to change, and what [`StageSections::validate`] turns into a [`StageConfig`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StageSections {
    /// Sampling and timing.
    pub timing: Timing,
    /// Digital-to-analogue converter driving the amplifier.
    pub dac: Converter,
    /// Voltage amplifier.
    pub amplifier: Amplifier,
    /// Bouc-Wen hysteresis of the stack, eq. (2), driven by the stack voltage.
    pub hysteresis: Hysteresis,
    /// Linear mechanics from free stroke to displacement.
    pub mechanics: Mechanics,
    /// Capacitive displacement sensor.
    pub sensor: Sensor,
    /// Analogue-to-digital converter reading the sensor.
    pub adc: Converter,
    /// Where the loop starts.
    pub operating_point: OperatingPointConfig,
}

/// Sampling and timing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Timing {
    /// Control sampling rate (Hz).
    pub sample_rate_hz: f64,
    /// Samples between reading the ADC and the command reaching the DAC.
    pub computational_delay_samples: u32,
    /// Integration sub-steps per sample for the amplifier and hysteresis (>= 1).
    pub substeps: u32,
}

/// A data converter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Converter {
    /// Resolution (bits, 1..=24).
    pub bits: u32,
    /// Lower end of the range (V).
    pub min_v: f64,
    /// Upper end of the range (V).
    pub max_v: f64,
}

/// Voltage amplifier: first-order low-pass with output limits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Amplifier {
    /// Voltage gain (V/V).
    pub gain_v_per_v: f64,
    /// -3 dB bandwidth into the stack's capacitance (Hz); `inf`: no lag of its own (a stage
    /// built from an identified model, whose poles hold the amplifier's lag).
    pub bandwidth_hz: f64,
    /// Lowest output (V).
    pub min_output_v: f64,
    /// Highest output (V).
    pub max_output_v: f64,
}

/// Bouc-Wen parameters at the stack (input: stack volts, output: free stroke in µm).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hysteresis {
    /// Piezo constant `d` (µm/V).
    pub d_um_per_v: f64,
    /// `α1` (µm/V).
    pub alpha1_um_per_v: f64,
    /// `α2` (1/V).
    pub alpha2_per_v: f64,
    /// `α3` (1/V).
    pub alpha3_per_v: f64,
}

/// A lightly damped pole or zero pair.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mode {
    /// Natural frequency (Hz).
    pub freq_hz: f64,
    /// Damping ratio (0 < zeta < 1).
    pub zeta: f64,
}

/// Linear mechanics `G(s) = k prod(zeros) / prod(poles)`, normalised to `dc_gain`: pole
/// pairs (modes), zero pairs (anti-resonances), and real poles and zeros (a stage built from
/// an identified model has them: the lumped lag of the amplifier, sensor and high modes).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mechanics {
    /// Static displacement per unit free stroke (m/m).
    pub dc_gain: f64,
    /// Resonances (pole pairs). The lowest is "the first mode".
    pub modes: Vec<Mode>,
    /// Anti-resonances (zero pairs); a negative damping ratio is a right-half-plane pair.
    #[serde(default)]
    pub antiresonances: Vec<Mode>,
    /// Real poles at `s = -2π f` (Hz, > 0).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub real_poles_hz: Vec<f64>,
    /// Real zeros at `s = -2π f` (Hz; a negative `f` is a right-half-plane zero). Zeros in all
    /// fewer than poles.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub real_zeros_hz: Vec<f64>,
    /// Highest frequency the lists above are known to (Hz): for a stage built from an
    /// identified model (a twin), the top of the model's band. Above it the hardware may have
    /// modes the file does not list, and tuning on the stage checks the loop against one
    /// ([`crate::tune::robust_variants`]). `None`: the description is complete (a stage's own
    /// file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub known_to_hz: Option<f64>,
}

/// Capacitive sensor: first-order low-pass, white noise at the sampling instant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sensor {
    /// Output per displacement (V/µm).
    pub sensitivity_v_per_um: f64,
    /// -3 dB bandwidth (Hz); `inf`: no lag of its own (see [`Amplifier::bandwidth_hz`]).
    pub bandwidth_hz: f64,
    /// RMS noise referred to displacement (nm).
    pub noise_rms_nm: f64,
}

/// Operating point the loop starts from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatingPointConfig {
    /// DC command at the amplifier input, applied long before `t = 0` (V).
    pub bias_v: f64,
}

fn invalid(file: &str, field: &str, value: impl ToString, reason: &str) -> Error {
    Error::Invalid {
        file: file.to_string(),
        field: field.to_string(),
        value: value.to_string(),
        reason: reason.to_string(),
    }
}

/// `lo <= v <= hi`: the physical range of a field, wide enough for any real stage and narrow
/// enough that the models built from it stay finite.
fn check_range(file: &str, field: &str, v: f64, lo: f64, hi: f64) -> Result<()> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(invalid(
            file,
            field,
            crate::error::show(v),
            &format!(
                "must lie in [{}, {}]",
                crate::error::show(lo),
                crate::error::show(hi)
            ),
        ))
    }
}

/// Frequencies (Hz) of modes, anti-resonances and bandwidths.
const FREQ_RANGE_HZ: (f64, f64) = (1e-1, 1e8);

/// A bandwidth in [`FREQ_RANGE_HZ`], or `inf` (no lag of its own).
fn check_bandwidth(file: &str, field: &str, v: f64) -> Result<()> {
    if v == f64::INFINITY {
        return Ok(());
    }
    check_range(file, field, v, FREQ_RANGE_HZ.0, FREQ_RANGE_HZ.1).map_err(|e| match e {
        Error::Invalid {
            file,
            field,
            value,
            reason,
        } => Error::Invalid {
            file,
            field,
            value,
            reason: format!("{reason}, or inf (no lag of its own)"),
        },
        other => other,
    })
}

/// `2π f` of a bandwidth, `None` for `inf`.
fn corner_rad_s(bandwidth_hz: f64) -> Option<f64> {
    bandwidth_hz.is_finite().then_some(2.0 * PI * bandwidth_hz)
}

impl StageConfig {
    /// The embedded example stage `name` (`"stage_b"`, `"stage_c"`, `"stage_d"`), if there is
    /// one.
    pub fn example(name: &str) -> Option<Self> {
        EXAMPLE_STAGES_TOML
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(n, text)| {
                Self::from_toml_str(text, &format!("embedded data/stages/{n}.toml"))
                    .expect("the embedded example stages are valid (checked by tests)")
            })
    }

    /// The embedded reference stage.
    pub fn reference() -> Self {
        Self::from_toml_str(REFERENCE_STAGE_TOML, "embedded reference stage")
            .expect("the embedded reference stage is valid (checked by tests)")
    }

    /// Parse and validate; `origin` names the source in error messages.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self> {
        let sections: StageSections = crate::util::file_io::parse_toml(text, origin)?;
        sections.validate(origin)
    }

    /// Read, parse and validate a stage file.
    pub fn from_file(path: &Path) -> Result<Self> {
        crate::util::file_io::load(path, Self::from_toml_str)
    }

    /// The timing of ideal sensing: the same stage with its loop fast enough to stand for the
    /// continuous-time setting of the paper's analysis (controller and converters at
    /// [`IDEAL_SENSING_RATE_HZ`], no computational delay). At 20 kHz the paper's order-10 law
    /// (nine surface poles at `1/β = 28.6 krad/s`, `ω T = 1.4`) holds on its design model with
    /// exact states only with the computational delay compensated, barely damped (a pair near
    /// 900 Hz at `ζ ≈ 0.02`), and is unstable with one sample of delay (spectral radius 1.18)
    /// or a first mode 5 % stiffer: `nanoservo analyze`, [`crate::analysis::sampled_law`].
    pub fn idealised_timing(&self) -> StageConfig {
        // a faster loop without delay and with one sub-step: every value stays in its range
        let mut s = self.sections();
        s.timing.sample_rate_hz = IDEAL_SENSING_RATE_HZ;
        s.timing.computational_delay_samples = 0;
        s.timing.substeps = 1;
        StageConfig { sections: s }
    }

    /// The paper's robustness "disturbance increment" (section 5.4): the first mode's frequency
    /// and damping both multiplied by `1 + pct/100`, `-50 < pct <= 50`. The static gain is kept.
    pub fn with_mode1_shift(&self, pct: f64) -> Result<Self> {
        if !(pct.is_finite() && pct > -50.0 && pct <= 50.0) {
            return Err(Error::Argument {
                setting: Setting::Mode1Shift,
                value: crate::error::show(pct),
                reason: "must satisfy -50 < PCT <= 50".into(),
            });
        }
        let mut out = self.sections();
        let i = self.first_mode_index();
        let f = 1.0 + pct / 100.0;
        out.mechanics.modes[i].freq_hz *= f;
        out.mechanics.modes[i].zeta *= f;
        if out.mechanics.modes[i].zeta >= 1.0 {
            return Err(Error::Argument {
                setting: Setting::Mode1Shift,
                value: crate::error::show(pct),
                reason: "the shifted first-mode damping would reach 1".into(),
            });
        }
        out.validate("the stage with its first mode shifted")
    }

    /// Mechanics as zeros/poles/gain (rad/s), from free stroke (m) to displacement (m).
    pub fn mechanics_zpk(&self) -> Zpk {
        self.try_mechanics_zpk()
            .expect("validated mechanics form a proper model with finite DC gain")
    }

    /// The whole linear chain from amplifier input (V) to sensor output (V) with the hysteresis
    /// replaced by slope `d` (m/V), as zeros/poles/gain: amplifier pole, mechanics, sensor pole.
    pub fn chain_zpk(&self, hysteresis_slope_m_per_v: f64) -> Zpk {
        let m = self.mechanics_zpk();
        let mut poles = m.poles().to_vec();
        for w in [
            corner_rad_s(self.amplifier.bandwidth_hz),
            corner_rad_s(self.sensor.bandwidth_hz),
        ]
        .into_iter()
        .flatten()
        {
            poles.push(C64::new(-w, 0.0));
        }
        let dc = self.amplifier.gain_v_per_v
            * hysteresis_slope_m_per_v
            * self.mechanics.dc_gain
            * self.sensor_v_per_m();
        Zpk::with_dc_gain(m.zeros().to_vec(), poles, dc).expect("validated chain")
    }

    /// Continuous model from free stroke (m) to `[true displacement (m); sensor output (V)]`.
    /// The first output row is the mechanics, the second adds the sensor's low-pass and gain.
    pub fn mechanics_and_sensor(&self) -> StateSpace {
        let mech = self.mechanics_zpk().realise().expect("validated mechanics");
        let sensor = match corner_rad_s(self.sensor.bandwidth_hz) {
            Some(ws) => Section {
                num: [0.0, 0.0, self.sensor_v_per_m() * ws],
                den: [0.0, 1.0, ws],
            }
            .realise()
            .expect("first-order section"),
            None => StateSpace::gain(self.sensor_v_per_m()),
        };
        let chain = mech.series(&sensor).expect("SISO series");
        // stack the true displacement as a second output
        let n = chain.order();
        let mut c = nalgebra::DMatrix::zeros(2, n);
        c.view_mut((0, 0), (1, mech.order())).copy_from(&mech.c);
        c.view_mut((1, 0), (1, n)).copy_from(&chain.c);
        StateSpace {
            c,
            d: nalgebra::DMatrix::zeros(2, 1),
            ..chain
        }
    }

    /// Small-signal model from the amplifier input (V) to the sensor output (V), with the
    /// hysteresis replaced by the local slope `dw/dv` (m/V) of its output against stack voltage.
    pub fn linearised(&self, hysteresis_slope_m_per_v: f64) -> StateSpace {
        let k = self.amplifier.gain_v_per_v * hysteresis_slope_m_per_v;
        let amp = match corner_rad_s(self.amplifier.bandwidth_hz) {
            Some(wa) => Section {
                num: [0.0, 0.0, k * wa],
                den: [0.0, 1.0, wa],
            }
            .realise()
            .expect("first-order section"),
            None => StateSpace::gain(k),
        };
        let ms = self.mechanics_and_sensor();
        let sensor_only = StateSpace {
            c: ms.c.rows(1, 1).into_owned(),
            d: nalgebra::DMatrix::zeros(1, 1),
            ..ms
        };
        amp.series(&sensor_only).expect("SISO series")
    }

    /// Range of the hysteresis slope `dw/dv = d - dh/dv` over the bounded state set (m/V):
    /// `(d - 2 α1 α2/(α2+α3), d)`, and its value `d - α1` at `h = 0`.
    pub fn hysteresis_slopes(&self) -> (f64, f64, f64) {
        let p = self.bouc_wen_params().expect("validated");
        let lo = p.min_slope();
        (lo, p.d() - p.alpha1(), p.d())
    }

    /// Its sections, to change and validate again ([`StageSections::validate`]).
    pub fn sections(&self) -> StageSections {
        self.sections.clone()
    }

    /// This stage with `change` made to its sections, validated again; `origin` names the
    /// result in errors (`"the stage without sensor noise"`).
    ///
    /// ```
    /// use nanoservo::stage::StageConfig;
    ///
    /// let quiet = StageConfig::reference().with("the quiet stage", |s| s.sensor.noise_rms_nm = 0.0)?;
    /// assert_eq!(quiet.sensor.noise_rms_nm, 0.0);
    /// let bad = StageConfig::reference().with("the broken stage", |s| s.timing.sample_rate_hz = -1.0);
    /// assert!(bad.unwrap_err().to_string().contains("timing.sample_rate_hz"));
    /// # Ok::<(), nanoservo::Error>(())
    /// ```
    ///
    /// # Errors
    /// The changed sections are not a valid stage, as [`StageSections::validate`].
    pub fn with(&self, origin: &str, change: impl FnOnce(&mut StageSections)) -> Result<Self> {
        let mut s = self.sections();
        change(&mut s);
        s.validate(origin)
    }
}

impl StageSections {
    /// These sections as a validated stage; `file` names them in errors.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the file, the dotted field and the value.
    pub fn validate(self, file: &str) -> Result<StageConfig> {
        self.check(file)?;
        Ok(StageConfig { sections: self })
    }

    /// Check every value; errors name the field.
    ///
    /// # Errors
    /// As [`StageSections::validate`].
    pub fn check(&self, file: &str) -> Result<()> {
        self.validate_timing(file)?;
        self.validate_converters(file)?;
        self.validate_amplifier(file)?;
        self.validate_hysteresis(file)?;
        self.validate_mechanics(file)?;
        self.validate_sensor(file)?;
        let b = self.operating_point.bias_v;
        let (lo, hi) = self.command_range();
        if !(b.is_finite() && b > lo && b < hi) {
            return Err(invalid(
                file,
                "operating_point.bias_v",
                b,
                &format!("must lie inside the usable command range ({lo} V, {hi} V)"),
            ));
        }
        // the models the simulator builds from these values must exist
        self.try_mechanics_zpk()
            .and_then(|z| z.realise())
            .map_err(|e| {
                invalid(
                    file,
                    "mechanics",
                    "modes and anti-resonances",
                    &e.to_string(),
                )
            })?;
        Ok(())
    }

    /// `[timing]`: the rate, the delay and the sub-steps.
    fn validate_timing(&self, file: &str) -> Result<()> {
        let t = &self.timing;
        check_range(file, "timing.sample_rate_hz", t.sample_rate_hz, 100.0, 1e7)?;
        if t.computational_delay_samples > 16 {
            return Err(invalid(
                file,
                "timing.computational_delay_samples",
                t.computational_delay_samples,
                "must be <= 16",
            ));
        }
        if !(1..=64).contains(&t.substeps) {
            return Err(invalid(
                file,
                "timing.substeps",
                t.substeps,
                "must be in 1..=64",
            ));
        }
        Ok(())
    }

    /// `[dac]` and `[adc]`: bits and a range with `min_v < max_v`.
    fn validate_converters(&self, file: &str) -> Result<()> {
        for (name, c) in [("dac", &self.dac), ("adc", &self.adc)] {
            if !(1..=24).contains(&c.bits) {
                return Err(invalid(
                    file,
                    &format!("{name}.bits"),
                    c.bits,
                    "must be in 1..=24",
                ));
            }
            check_range(file, &format!("{name}.min_v"), c.min_v, -1e3, 1e3)?;
            check_range(file, &format!("{name}.max_v"), c.max_v, -1e3, 1e3)?;
            if c.min_v >= c.max_v {
                return Err(invalid(
                    file,
                    &format!("{name}.min_v"),
                    c.min_v,
                    "need min_v < max_v",
                ));
            }
        }
        Ok(())
    }

    /// `[amplifier]`: gain, bandwidth and an output range with `min < max`.
    fn validate_amplifier(&self, file: &str) -> Result<()> {
        let a = &self.amplifier;
        check_range(file, "amplifier.gain_v_per_v", a.gain_v_per_v, 1e-3, 1e4)?;
        check_bandwidth(file, "amplifier.bandwidth_hz", a.bandwidth_hz)?;
        for (field, v, lo, hi) in [
            ("amplifier.min_output_v", a.min_output_v, -1e5, 1e5),
            ("amplifier.max_output_v", a.max_output_v, -1e5, 1e5),
        ] {
            check_range(file, field, v, lo, hi)?;
        }
        if a.min_output_v >= a.max_output_v {
            return Err(invalid(
                file,
                "amplifier.min_output_v",
                a.min_output_v,
                "need min_output_v < max_output_v",
            ));
        }
        Ok(())
    }

    /// `[hysteresis]`: the ranges, the core's Bouc-Wen class, and `alpha1 < d`.
    fn validate_hysteresis(&self, file: &str) -> Result<()> {
        let h = &self.hysteresis;
        for (field, v, lo, hi) in [
            ("hysteresis.d_um_per_v", h.d_um_per_v, 1e-6, 1e3),
            ("hysteresis.alpha1_um_per_v", h.alpha1_um_per_v, -1e3, 1e3),
            ("hysteresis.alpha2_per_v", h.alpha2_per_v, -1e3, 1e3),
            ("hysteresis.alpha3_per_v", h.alpha3_per_v, -1e3, 1e3),
        ] {
            check_range(file, field, v, lo, hi)?;
        }
        self.bouc_wen_params().map_err(|e| {
            let field = match e {
                nanoservo_core::ParamError::NonFinite { name, .. }
                | nanoservo_core::ParamError::NonPositive { name, .. }
                | nanoservo_core::ParamError::OutOfRange { name, .. }
                | nanoservo_core::ParamError::Constraint { name, .. } => name,
            };
            let (field, value) = match field {
                "d" => ("hysteresis.d_um_per_v", h.d_um_per_v),
                "alpha1" => ("hysteresis.alpha1_um_per_v", h.alpha1_um_per_v),
                "alpha2" => ("hysteresis.alpha2_per_v", h.alpha2_per_v),
                _ => ("hysteresis.alpha3_per_v", h.alpha3_per_v),
            };
            invalid(file, field, crate::error::show(value), &e.to_string())
        })?;
        if h.alpha1_um_per_v >= h.d_um_per_v {
            return Err(invalid(
                file,
                "hysteresis.alpha1_um_per_v",
                crate::error::show(h.alpha1_um_per_v),
                &format!(
                    "must be below hysteresis.d_um_per_v = {}: d - alpha1 is the slope of the \
                     stroke against the stack voltage at h = 0 (every small reversal sees it); \
                     at or below zero the stage's small-signal gain vanishes or changes sign \
                     and no loop holds it",
                    crate::error::show(h.d_um_per_v)
                ),
            ));
        }
        Ok(())
    }

    /// `[mechanics]`: gain, strictly proper orders, the pairs, the real roots and the band.
    fn validate_mechanics(&self, file: &str) -> Result<()> {
        let m = &self.mechanics;
        let (f_lo, f_hi) = FREQ_RANGE_HZ;
        check_range(file, "mechanics.dc_gain", m.dc_gain, 1e-3, 1e3)?;
        if m.modes.is_empty() {
            return Err(invalid(
                file,
                "mechanics.modes",
                "[]",
                "at least one mode is needed",
            ));
        }
        let zeros = 2 * m.antiresonances.len() + m.real_zeros_hz.len();
        let poles = 2 * m.modes.len() + m.real_poles_hz.len();
        if zeros >= poles {
            return Err(invalid(
                file,
                "mechanics.antiresonances",
                m.antiresonances.len(),
                "need fewer zeros (2 per anti-resonance, 1 per real zero) than poles (2 per \
                 mode, 1 per real pole): strictly proper mechanics",
            ));
        }
        for (list, modes) in [("modes", &m.modes), ("antiresonances", &m.antiresonances)] {
            for (i, md) in modes.iter().enumerate() {
                let field = format!("mechanics.{list}[{i}].freq_hz");
                check_range(file, &field, md.freq_hz, f_lo, f_hi)?;
                // a zero pair may sit in the right half-plane; poles must not
                let lo = if list == "modes" { 0.0 } else { -1.0 };
                if !(md.zeta.is_finite() && md.zeta > lo && md.zeta < 1.0 && md.zeta != 0.0) {
                    return Err(invalid(
                        file,
                        &format!("mechanics.{list}[{i}].zeta"),
                        md.zeta,
                        if list == "modes" {
                            "must be in (0, 1)"
                        } else {
                            "must be in (-1, 1), not 0 (negative: a right-half-plane pair)"
                        },
                    ));
                }
            }
        }
        for (i, &f) in m.real_poles_hz.iter().enumerate() {
            check_range(
                file,
                &format!("mechanics.real_poles_hz[{i}]"),
                f,
                f_lo,
                f_hi,
            )?;
        }
        for (i, &f) in m.real_zeros_hz.iter().enumerate() {
            check_range(
                file,
                &format!("mechanics.real_zeros_hz[{i}]"),
                f.abs(),
                f_lo,
                f_hi,
            )?;
        }
        if let Some(f) = m.known_to_hz {
            check_range(file, "mechanics.known_to_hz", f, f_lo, f_hi)?;
        }
        Ok(())
    }

    /// `[sensor]`: sensitivity, bandwidth and noise.
    fn validate_sensor(&self, file: &str) -> Result<()> {
        let s = &self.sensor;
        check_range(
            file,
            "sensor.sensitivity_v_per_um",
            s.sensitivity_v_per_um,
            1e-4,
            1e3,
        )?;
        check_bandwidth(file, "sensor.bandwidth_hz", s.bandwidth_hz)?;
        check_range(file, "sensor.noise_rms_nm", s.noise_rms_nm, 0.0, 1e6)
    }

    /// Sample period (s).
    pub fn sample_period_s(&self) -> f64 {
        1.0 / self.timing.sample_rate_hz
    }

    /// Sensor sensitivity (V/m).
    pub fn sensor_v_per_m(&self) -> f64 {
        self.sensor.sensitivity_v_per_um * 1e6
    }

    /// Command range at the amplifier input that is both inside the DAC range and inside the
    /// amplifier's linear output range (V).
    pub fn command_range(&self) -> (f64, f64) {
        let a = &self.amplifier;
        let lo = (a.min_output_v / a.gain_v_per_v).max(self.dac.min_v);
        let hi = (a.max_output_v / a.gain_v_per_v).min(self.dac.max_v);
        (lo, hi)
    }

    /// Bouc-Wen parameters in SI output units (input V, output m).
    pub fn bouc_wen_params(
        &self,
    ) -> std::result::Result<BoucWenParams, nanoservo_core::ParamError> {
        let h = &self.hysteresis;
        BoucWenParams::new(
            h.d_um_per_v * 1e-6,
            h.alpha1_um_per_v * 1e-6,
            h.alpha2_per_v,
            h.alpha3_per_v,
        )
    }

    /// The Bouc-Wen element in record units (amplifier-input V to sensor V at DC): `d` and `α1`
    /// times the amplifier gain, the mechanics' static gain and the sensor sensitivity, `α2`
    /// and `α3` times the amplifier gain.
    ///
    /// # Errors
    /// The element is not in the bounded class.
    pub fn element_in_record_units(
        &self,
    ) -> std::result::Result<BoucWenParams, nanoservo_core::ParamError> {
        let p = self.bouc_wen_params()?;
        let g = self.amplifier.gain_v_per_v;
        let s = self.sensor_v_per_m() * self.mechanics.dc_gain;
        BoucWenParams::new(
            g * s * p.d(),
            g * s * p.alpha1(),
            g * p.alpha2(),
            g * p.alpha3(),
        )
    }

    /// Index of the first (lowest-frequency) mode.
    pub fn first_mode_index(&self) -> usize {
        let m = &self.mechanics.modes;
        (0..m.len())
            .min_by(|&i, &j| m[i].freq_hz.total_cmp(&m[j].freq_hz))
            .unwrap_or(0)
    }

    fn try_mechanics_zpk(&self) -> std::result::Result<Zpk, crate::lti::LtiError> {
        let pairs = |modes: &[Mode]| -> Vec<C64> {
            modes
                .iter()
                .flat_map(|m| Zpk::pair(2.0 * PI * m.freq_hz, m.zeta))
                .collect()
        };
        let m = &self.mechanics;
        let real = |f: &[f64]| {
            f.iter()
                .map(|f| C64::new(-2.0 * PI * f, 0.0))
                .collect::<Vec<_>>()
        };
        let mut zeros = pairs(&m.antiresonances);
        zeros.extend(real(&m.real_zeros_hz));
        let mut poles = pairs(&m.modes);
        poles.extend(real(&m.real_poles_hz));
        Zpk::with_dc_gain(zeros, poles, m.dc_gain)
    }
}
