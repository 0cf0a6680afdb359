//! A digital twin from identified data: a stage file from an identified linear model
//! (`identify --out`) and Bouc-Wen element (`identify-hysteresis --out`), both in record units
//! (amplifier-input V to sensor V), with the datasheet numbers the records cannot separate.
//!
//! The records fix the chain from the command to the sensor; they cannot say how it splits
//! into amplifier gain, stack, mechanics and sensor sensitivity. With the amplifier gain `g`
//! and the sensor's `S` (V/µm) from the datasheet (defaults: the reference stage's):
//!
//! - hysteresis at the stack: `d = d_r/(g S)`, `α1 = α1_r/(g S)` (µm/V), `α2 = α2_r/g`,
//!   `α3 = α3_r/g` (1/V), from the element's record-unit `d_r, α1_r, α2_r, α3_r`;
//! - mechanics: the model's poles and zeros (pole pairs as modes, zero pairs as
//!   anti-resonances, real roots as real roots; near-cancelling pairs dropped), with the static
//!   gain `κ = G(0)/(d_r - α1_r)` so that the twin's small-signal gain on the centred minor loop
//!   is the chirp's `G(0)`;
//! - the amplifier's and sensor's own lags: none (`inf`), the model's poles hold them;
//! - the loop delay: the model's record delay; the sample rate: the model's;
//! - the sensor noise: the model's output noise at rest, less the ADC's quantisation;
//! - the bias: the hysteresis record's first input.
//!
//! Every value is written with where it came from; the file is read back and validated.

use super::config::StageConfig;
use crate::error::{Error, Result, Setting};
use crate::lti::{C64, CANCELLATION_THRESHOLD};
use crate::model::{HysteresisFile, ModelFile};
use nanoservo_core::ParamError;
use std::f64::consts::PI;
use std::fmt::Write as _;

/// A model band that stops below this multiple of the first mode is flagged: the loop's
/// crossover and the first mode's roll-off, where a mode the chirp did not reach acts on the
/// loop, lie within it.
pub const BAND_OVER_FIRST_MODE: f64 = 2.0;

/// A model known to `top_hz` stops short of [`BAND_OVER_FIRST_MODE`] times its first mode
/// `first_hz` (to a relative 1e-9, so that a chirp to exactly twice the mode is enough).
pub(crate) fn band_short_of_first_mode(top_hz: f64, first_hz: f64) -> bool {
    top_hz < BAND_OVER_FIRST_MODE * first_hz * (1.0 - 1e-9)
}

/// The datasheet numbers a twin needs and the records cannot give; `None`: the default.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Datasheet {
    /// Amplifier gain (V/V).
    pub amp_gain_v_per_v: Option<f64>,
    /// Amplifier output range (V).
    pub amp_range_v: Option<(f64, f64)>,
    /// Sensor sensitivity (V/µm).
    pub sensor_v_per_um: Option<f64>,
    /// Sensor noise referred to displacement (nm RMS).
    pub sensor_noise_nm: Option<f64>,
    /// Operating point: DC command at the amplifier input (V).
    pub bias_v: Option<f64>,
    /// DAC resolution (bits).
    pub dac_bits: Option<u32>,
    /// DAC range (V).
    pub dac_range_v: Option<(f64, f64)>,
    /// ADC resolution (bits).
    pub adc_bits: Option<u32>,
    /// ADC range (V).
    pub adc_range_v: Option<(f64, f64)>,
    /// Samples between reading the ADC and the command reaching the DAC in the loop.
    pub loop_delay_samples: Option<u32>,
}

/// A built twin.
#[derive(Clone, Debug, PartialEq)]
pub struct Twin {
    /// The stage (validated).
    pub stage: StageConfig,
    /// Its file, every value with its origin.
    pub toml: String,
    /// What makes it less trustworthy: the models' own warnings and inconsistencies between
    /// them.
    pub warnings: Vec<String>,
}

impl Twin {
    /// Write the stage file.
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn write(&self, path: &std::path::Path) -> Result<()> {
        crate::util::file_io::write_text(path, &self.toml)
    }
}

/// A value and where it came from.
struct Sourced<T> {
    value: T,
    from: String,
}

fn pick<T: Copy>(given: Option<T>, default: T, default_from: &str) -> Sourced<T> {
    match given {
        Some(v) => Sourced {
            value: v,
            from: "datasheet (given)".into(),
        },
        None => Sourced {
            value: default,
            from: default_from.to_string(),
        },
    }
}

fn arg(setting: Setting, value: String, reason: &str) -> Error {
    Error::Argument {
        setting,
        value,
        reason: reason.to_string(),
    }
}

fn check_range(setting: Setting, r: Option<(f64, f64)>) -> Result<()> {
    if let Some((lo, hi)) = r {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(arg(
                setting,
                format!("{lo},{hi}"),
                "must be finite with MIN < MAX",
            ));
        }
    }
    Ok(())
}

impl Datasheet {
    /// Check the given values; errors name the setting.
    ///
    /// # Errors
    /// A value that is not finite and positive (gains, sensitivity), a range with `MIN >= MAX`,
    /// converter bits outside 1..=24.
    pub fn validate(&self) -> Result<()> {
        for (setting, v) in [
            (Setting::AmpGain, self.amp_gain_v_per_v),
            (Setting::SensorSensitivity, self.sensor_v_per_um),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err(arg(
                        setting,
                        crate::error::show(v),
                        "must be finite and > 0",
                    ));
                }
            }
        }
        if let Some(v) = self.sensor_noise_nm {
            if !(v.is_finite() && v >= 0.0) {
                return Err(arg(
                    Setting::SensorNoise,
                    crate::error::show(v),
                    "must be finite and >= 0",
                ));
            }
        }
        if let Some(v) = self.bias_v {
            if !v.is_finite() {
                return Err(arg(Setting::Bias, crate::error::show(v), "must be finite"));
            }
        }
        check_range(Setting::AmpRange, self.amp_range_v)?;
        check_range(Setting::DacRange, self.dac_range_v)?;
        check_range(Setting::AdcRange, self.adc_range_v)?;
        for (setting, b) in [
            (Setting::DacBits, self.dac_bits),
            (Setting::AdcBits, self.adc_bits),
        ] {
            if let Some(b) = b {
                if !(1..=24).contains(&b) {
                    return Err(arg(setting, b.to_string(), "must be in 1..=24"));
                }
            }
        }
        if let Some(d) = self.loop_delay_samples {
            if d > 16 {
                return Err(arg(Setting::LoopDelay, d.to_string(), "must be <= 16"));
            }
        }
        Ok(())
    }
}

/// `{:?}` of an f64 is its shortest round-trip form, valid TOML (`inf` too).
fn num(v: f64) -> String {
    format!("{v:?}")
}

/// Build the twin (see the module docs); `model_name` and `element_name` name the files in
/// the stage file and in errors.
///
/// # Errors
/// A datasheet value out of range, records at different sample rates, a model with no
/// resonance or a non-positive static gain, or a stage the values do not make (named by
/// field).
pub fn build(
    model: &ModelFile,
    model_name: &str,
    element: &HysteresisFile,
    element_name: &str,
    ds: &Datasheet,
) -> Result<Twin> {
    ds.validate()?;
    let mut warnings: Vec<String> = model
        .warnings
        .iter()
        .map(|w| format!("{model_name}: {w}"))
        .chain(
            element
                .warnings
                .iter()
                .map(|w| format!("{element_name}: {w}")),
        )
        .collect();
    let c = Choices::new(model, model_name, element, element_name, ds);
    let m = TwinMechanics::new(model, model_name, element, &mut warnings)?;
    let mut t = String::new();
    write_header(&mut t, model, model_name, element_name, &m.removed);
    write_timing(&mut t, model, model_name, &c);
    write_amplifier(&mut t, &c);
    write_hysteresis(&mut t, element, element_name, &c);
    write_mechanics(&mut t, model, model_name, &m);
    write_sensor(&mut t, &c);
    let stage = StageConfig::from_toml_str(&t, "the built stage")?;
    Ok(Twin {
        stage,
        toml: t,
        warnings,
    })
}

/// The origin of a value the datasheet does not give.
const BY_REF: &str = "default: the reference stage's";

/// The twin's values from the datasheet or their defaults, each with its origin.
struct Choices {
    /// Amplifier gain.
    g: Sourced<f64>,
    /// Sensor sensitivity.
    s: Sourced<f64>,
    /// Amplifier output range and its origin.
    amp_lo: f64,
    amp_hi: f64,
    amp_from: &'static str,
    dac_bits: Sourced<u32>,
    dac_range: Sourced<(f64, f64)>,
    adc_bits: Sourced<u32>,
    adc_range: Sourced<(f64, f64)>,
    delay: Sourced<u32>,
    bias: Sourced<f64>,
    noise: Sourced<f64>,
}

impl Choices {
    /// The given datasheet values, else the reference stage's, the model's delay and the
    /// element's bias; the sensor noise from the model's output noise at rest.
    fn new(
        model: &ModelFile,
        model_name: &str,
        element: &HysteresisFile,
        element_name: &str,
        ds: &Datasheet,
    ) -> Self {
        let reference = StageConfig::reference();
        let by_ref = BY_REF;
        let g = pick(
            ds.amp_gain_v_per_v,
            reference.amplifier.gain_v_per_v,
            by_ref,
        );
        let s = pick(
            ds.sensor_v_per_um,
            reference.sensor.sensitivity_v_per_um,
            by_ref,
        );
        let (amp_lo, amp_hi) = pick(
            ds.amp_range_v,
            (
                reference.amplifier.min_output_v,
                reference.amplifier.max_output_v,
            ),
            by_ref,
        )
        .value;
        let amp_from = if ds.amp_range_v.is_some() {
            "datasheet (given)"
        } else {
            by_ref
        };
        let dac_bits = pick(ds.dac_bits, reference.dac.bits, by_ref);
        let dac_range = pick(
            ds.dac_range_v,
            (reference.dac.min_v, reference.dac.max_v),
            by_ref,
        );
        let adc_bits = pick(ds.adc_bits, reference.adc.bits, by_ref);
        let adc_range = pick(
            ds.adc_range_v,
            (reference.adc.min_v, reference.adc.max_v),
            by_ref,
        );
        let delay = pick(
            ds.loop_delay_samples,
            model.delay_samples,
            &format!("{model_name}: the record's delay"),
        );
        let bias = pick(
            ds.bias_v,
            element.u0_v,
            &format!("{element_name}: the hysteresis record's first input"),
        );
        // the sensor noise: the chirp record's noise at rest less the ADC's quantisation
        let lsb = (adc_range.value.1 - adc_range.value.0) / (1u64 << adc_bits.value) as f64;
        let noise = sensor_noise(ds, model, model_name, lsb, s.value, &reference);
        Choices {
            g,
            s,
            amp_lo,
            amp_hi,
            amp_from,
            dac_bits,
            dac_range,
            adc_bits,
            adc_range,
            delay,
            bias,
            noise,
        }
    }
}

/// The sensor noise: the given one, else the chirp record's noise at rest less the ADC's
/// quantisation `lsb` (referred to displacement by the sensitivity `s`), else the reference
/// stage's.
fn sensor_noise(
    ds: &Datasheet,
    model: &ModelFile,
    model_name: &str,
    lsb: f64,
    s: f64,
    reference: &StageConfig,
) -> Sourced<f64> {
    match (ds.sensor_noise_nm, model.output_noise_rms_v) {
        (Some(n), _) => Sourced {
            value: n,
            from: "datasheet (given)".into(),
        },
        (None, Some(v)) => Sourced {
            value: (v * v - lsb * lsb / 12.0).max(0.0).sqrt() / s * 1e3,
            from: format!(
                "{model_name}: the output's noise at rest ({} V RMS) less the ADC's quantisation",
                crate::error::sig(v)
            ),
        },
        (None, None) => Sourced {
            value: reference.sensor.noise_rms_nm,
            from: BY_REF.into(),
        },
    }
}

/// The twin's mechanics: the model's roots without its near cancellations, as modes,
/// anti-resonances and real roots, and the static gain κ.
struct TwinMechanics {
    /// The dropped pole-zero pairs (pole, zero, cancellation).
    removed: Vec<(C64, C64, f64)>,
    /// `G(0)` over the element's centred slope.
    kappa: f64,
    /// Pole pairs (Hz, damping), by frequency.
    modes: Vec<(f64, f64)>,
    /// Zero pairs (Hz, damping), by frequency.
    anti: Vec<(f64, f64)>,
    /// Real poles at `-2 pi f` (Hz).
    real_poles: Vec<f64>,
    /// Real zeros at `-2 pi f` (Hz).
    real_zeros: Vec<f64>,
}

impl TwinMechanics {
    /// The mechanics from the model and the element's slope; warnings for a gain that
    /// disagrees with the element and for a band short of the first mode.
    fn new(
        model: &ModelFile,
        model_name: &str,
        element: &HysteresisFile,
        warnings: &mut Vec<String>,
    ) -> Result<Self> {
        let zpk = model.zpk();
        let removed = zpk.near_cancellations(CANCELLATION_THRESHOLD);
        let zpk = zpk
            .without_cancellations(CANCELLATION_THRESHOLD)
            .map_err(|e| Error::Lti {
                context: format!("{model_name}: the model without its cancelling pairs"),
                source: e,
            })?;
        let g0 = zpk.eval(C64::new(0.0, 0.0)).re;
        let p = element.params();
        let slope = p.d() - p.alpha1();
        if !(g0.is_finite() && g0 > 0.0) {
            return Err(Error::Invalid {
                file: model_name.to_string(),
                field: "gain".into(),
                value: crate::error::sig(g0),
                reason:
                    "a stage model needs a positive static gain G(0) (amplifier input to sensor); \
                         refit the model (see its warnings)"
                        .into(),
            });
        }
        let kappa = g0 / slope;
        if (kappa - 1.0).abs() > 0.1 {
            warnings.push(format!(
                "consistency: the chirp's small-signal gain G(0) = {} and the hysteresis element's \
                 centred slope d - alpha1 = {} differ by {:.0} %: records at different operating \
                 points, sensor settings or amplifier gains, or an unconditioned chirp; the twin \
                 keeps the chirp's gain and scales the element's loops by {}",
                crate::error::sig(g0),
                crate::error::sig(slope),
                100.0 * (kappa - 1.0),
                crate::error::sig(kappa)
            ));
        }
        let (mut modes, real_poles) = pairs_and_reals(zpk.poles());
        let (mut anti, real_zeros) = pairs_and_reals(zpk.zeros());
        if modes.is_empty() {
            return Err(Error::Invalid {
                file: model_name.to_string(),
                field: "poles".into(),
                value: format!("{} real poles", real_poles.len()),
                reason: "a stage needs at least one resonance (a pole pair); identify with more \
                         poles or a band that covers the first mode"
                    .into(),
            });
        }
        modes.sort_by(|a, b| a.0.total_cmp(&b.0));
        anti.sort_by(|a, b| a.0.total_cmp(&b.0));
        // a band that stops short of twice the first mode leaves the loop's roll-off region (and
        // any mode there) outside the model: the tuning's probe mode stands for it, the data do not
        let first = modes[0].0;
        if band_short_of_first_mode(model.fmax_hz, first) {
            warnings.push(format!(
                "band: {model_name} is known to {} Hz, {:.2} times its first mode ({} Hz); modes \
                 above the band are not in the twin, and a controller tuned on it is checked only \
                 against probe modes there; record the chirp to at least {} Hz to see them",
                crate::error::sig(model.fmax_hz),
                model.fmax_hz / first,
                crate::error::sig(first),
                crate::error::sig((BAND_OVER_FIRST_MODE * first).min(0.4 * model.sample_rate_hz))
            ));
        }
        Ok(TwinMechanics {
            removed,
            kappa,
            modes,
            anti,
            real_poles,
            real_zeros,
        })
    }
}

/// Roots in the upper half-plane as pairs (Hz, damping) and real roots at `-2 pi f` (Hz).
fn pairs_and_reals(roots: &[C64]) -> (Vec<(f64, f64)>, Vec<f64>) {
    let mut pairs = Vec::new();
    let mut reals = Vec::new();
    for r in roots.iter().filter(|r| r.im >= 0.0) {
        if r.im > 0.0 {
            pairs.push((r.norm() / (2.0 * PI), -r.re / r.norm()));
        } else {
            reals.push(-r.re / (2.0 * PI));
        }
    }
    (pairs, reals)
}

/// The stage file's opening comments: the sources and the dropped pairs.
fn write_header(
    w: &mut String,
    model: &ModelFile,
    model_name: &str,
    element_name: &str,
    removed: &[(C64, C64, f64)],
) {
    let _ = writeln!(
        w,
        "# nanoservo stage built from identified data (a digital twin):\n#   linear model   {model_name}\n#   hysteresis     {element_name}\n# Records fix the chain from the command to the sensor; the datasheet values split it.\n# Above the model's band ({} Hz) the twin's response is the model's extrapolation.",
        num(model.fmax_hz)
    );
    for (f, _, e) in removed {
        let _ = writeln!(
            w,
            "# dropped: the pole-zero pair at {} Hz of {model_name} (they cancel to {:.1e})",
            crate::error::sig(f.norm() / (2.0 * PI)),
            e
        );
    }
}

/// The `[timing]`, `[dac]` and `[adc]` sections.
fn write_timing(w: &mut String, model: &ModelFile, model_name: &str, c: &Choices) {
    let _ = writeln!(w, "\n[timing]");
    let _ = writeln!(
        w,
        "sample_rate_hz = {}  # {model_name}: the record's sample rate",
        num(model.sample_rate_hz)
    );
    let _ = writeln!(
        w,
        "computational_delay_samples = {}  # {}",
        c.delay.value, c.delay.from
    );
    let _ = writeln!(w, "substeps = 4  # default: the reference stage's");
    for (name, bits, range) in [
        ("dac", &c.dac_bits, &c.dac_range),
        ("adc", &c.adc_bits, &c.adc_range),
    ] {
        let _ = writeln!(w, "\n[{name}]");
        let _ = writeln!(w, "bits = {}  # {}", bits.value, bits.from);
        let _ = writeln!(w, "min_v = {}  # {}", num(range.value.0), range.from);
        let _ = writeln!(w, "max_v = {}  # {}", num(range.value.1), range.from);
    }
}

/// The `[amplifier]` section.
fn write_amplifier(w: &mut String, c: &Choices) {
    let _ = writeln!(w, "\n[amplifier]");
    let _ = writeln!(w, "gain_v_per_v = {}  # {}", num(c.g.value), c.g.from);
    let _ = writeln!(
        w,
        "bandwidth_hz = inf  # no lag of its own: the identified model's poles hold it"
    );
    let _ = writeln!(w, "min_output_v = {}  # {}", num(c.amp_lo), c.amp_from);
    let _ = writeln!(w, "max_output_v = {}  # {}", num(c.amp_hi), c.amp_from);
}

/// The `[hysteresis]` section: the element at the stack.
fn write_hysteresis(w: &mut String, element: &HysteresisFile, element_name: &str, c: &Choices) {
    let p = element.params();
    let (gs, gv) = (c.g.value * c.s.value, c.g.value);
    let conv = format!(
        "{element_name} over the amplifier gain x sensor sensitivity ({})",
        crate::error::sig(gs)
    );
    let _ = writeln!(
        w,
        "\n[hysteresis]  # eq. (2) at the stack: input stack volts, output free stroke (um)"
    );
    let _ = writeln!(w, "d_um_per_v = {}  # {conv}", num(p.d() / gs));
    let _ = writeln!(w, "alpha1_um_per_v = {}  # {conv}", num(p.alpha1() / gs));
    let _ = writeln!(
        w,
        "alpha2_per_v = {}  # {element_name} over the amplifier gain",
        num(p.alpha2() / gv)
    );
    let _ = writeln!(
        w,
        "alpha3_per_v = {}  # {element_name} over the amplifier gain",
        num(p.alpha3() / gv)
    );
}

/// The `[mechanics]` section: the model's poles and zeros, normalised.
fn write_mechanics(w: &mut String, model: &ModelFile, model_name: &str, m: &TwinMechanics) {
    let _ = writeln!(
        w,
        "\n[mechanics]  # {model_name}: its poles and zeros, normalised"
    );
    let _ = writeln!(
        w,
        "dc_gain = {}  # G(0) of {model_name} over the element's centred slope d - alpha1",
        num(m.kappa)
    );
    let list = |w: &mut String, name: &str, v: &[(f64, f64)], what: &str| {
        let _ = writeln!(w, "{name} = [");
        for (f, z) in v {
            let _ = writeln!(
                w,
                "  {{ freq_hz = {}, zeta = {} }},  # {what}",
                num(*f),
                num(*z)
            );
        }
        let _ = writeln!(w, "]");
    };
    list(w, "modes", &m.modes, "pole pair");
    list(w, "antiresonances", &m.anti, "zero pair");
    let reals = |w: &mut String, name: &str, v: &[f64], what: &str| {
        if !v.is_empty() {
            let items: Vec<String> = v.iter().map(|f| num(*f)).collect();
            let _ = writeln!(w, "{name} = [{}]  # {what}", items.join(", "));
        }
    };
    let _ = writeln!(
        w,
        "known_to_hz = {}  # {model_name}: the top of its band; modes above it are unknown",
        num(model.fmax_hz)
    );
    reals(w, "real_poles_hz", &m.real_poles, "real poles at -2 pi f");
    reals(
        w,
        "real_zeros_hz",
        &m.real_zeros,
        "real zeros at -2 pi f (negative: right half-plane)",
    );
}

/// The `[sensor]` and `[operating_point]` sections.
fn write_sensor(w: &mut String, c: &Choices) {
    let _ = writeln!(w, "\n[sensor]");
    let _ = writeln!(
        w,
        "sensitivity_v_per_um = {}  # {}",
        num(c.s.value),
        c.s.from
    );
    let _ = writeln!(
        w,
        "bandwidth_hz = inf  # no lag of its own: the identified model's poles hold it"
    );
    let _ = writeln!(
        w,
        "noise_rms_nm = {}  # {}",
        num(c.noise.value),
        c.noise.from
    );
    let _ = writeln!(w, "\n[operating_point]");
    let _ = writeln!(w, "bias_v = {}  # {}", num(c.bias.value), c.bias.from);
}

/// The other way: a stage's own chain as the files identification would write for it (the
/// exact description a twin of the stage is built from).
impl ModelFile {
    /// A stage's own small-signal chain (amplifier input V to sensor V at the hysteresis slope
    /// `d - α1` of the centred minor loop) as a model file, with its loop delay.
    pub fn of_stage(stage: &StageConfig) -> Self {
        let z = stage.chain_zpk(stage.hysteresis_slopes().1);
        let fs = stage.timing.sample_rate_hz;
        ModelFile {
            sample_rate_hz: fs,
            delay_samples: stage.timing.computational_delay_samples,
            fmin_hz: 10f64.min(0.01 * fs),
            fmax_hz: 1500f64.min(0.4 * fs),
            gain: z.gain(),
            poles: crate::model::pairs(z.poles()),
            zeros: crate::model::pairs(z.zeros()),
            output_noise_rms_v: None,
            warnings: Vec::new(),
            fit: None,
        }
    }
}

impl HysteresisFile {
    /// A stage's own element in record units ([`StageConfig::element_in_record_units`]),
    /// at its bias with no offset.
    ///
    /// # Errors
    /// The stage's element is not in the bounded class.
    pub fn of_stage(stage: &StageConfig) -> std::result::Result<Self, ParamError> {
        let p = stage.element_in_record_units()?;
        Ok(HysteresisFile {
            d: p.d(),
            alpha1: p.alpha1(),
            alpha2: p.alpha2(),
            alpha3: p.alpha3(),
            offset_v: 0.0,
            u0_v: stage.operating_point.bias_v,
            h0_v: 0.0,
            warnings: Vec::new(),
            fit: None,
        })
    }
}
