//! Identified linear model as a TOML file, written by the `identify` command and read back
//! as a controller-design model.
//!
//! ```toml
//! sample_rate_hz = 20000.0        # record's sample rate
//! delay_samples = 1               # u_k reaches the DAC at sample k + delay_samples
//! fmin_hz = 10.0                  # band identified on
//! fmax_hz = 1500.0
//! gain = 1.2e24                   # G(s) = gain prod(s - zeros) / prod(s - poles), s in rad/s
//! poles = [[-36.0, 4498.6], [-36.0, -4498.6], ...]   # [re, im] rad/s, conjugates listed
//! zeros = [[...], ...]
//! warnings = []                   # what the identification's checks found (informational)
//! [fit]                           # informational, not read back
//! median_rel_error = 0.0004
//! ```
//!
//! `G` maps the held command (amplifier input, V) to the sensor output (V); the sampled-data
//! plant is `z^-delay_samples ZOH{G}`.

use crate::error::Result;
use crate::lti::{C64, Zpk};
use crate::util::field_check::FieldCheck;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Most poles a model file may give (`identify` fits at most 40; a file written by other
/// tools may have a few more, not thousands).
pub(crate) const MAX_POLES: usize = 64;

/// Fit figures stored beside the model (informational).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitSummary {
    /// Median relative error against the estimate over the band.
    pub median_rel_error: f64,
    /// Largest relative error against the estimate over the band.
    pub max_rel_error: f64,
    /// Record the model was identified from.
    pub record: String,
}

/// The file's contents.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Sample rate of the record (Hz).
    pub sample_rate_hz: f64,
    /// Samples of computational delay before the hold.
    pub delay_samples: u32,
    /// Band identified on (Hz).
    pub fmin_hz: f64,
    /// Band identified on (Hz).
    pub fmax_hz: f64,
    /// `k` of `G(s) = k prod(s - z)/prod(s - p)`.
    pub gain: f64,
    /// Poles `[re, im]` (rad/s), conjugates listed.
    pub poles: Vec<[f64; 2]>,
    /// Zeros `[re, im]` (rad/s), conjugates listed.
    pub zeros: Vec<[f64; 2]>,
    /// RMS of the output at rest in the record (V; sensor noise and quantisation), if it had a
    /// rest: `stage build` takes the sensor noise from it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_noise_rms_v: Option<f64>,
    /// What the identification found that makes the model less trustworthy (informational).
    #[serde(default)]
    pub warnings: Vec<String>,
    /// Fit figures.
    pub fit: Option<FitSummary>,
}

/// Roots as `[re, im]` pairs, the file's layout.
pub(crate) fn pairs(roots: &[C64]) -> Vec<[f64; 2]> {
    roots.iter().map(|r| [r.re, r.im]).collect()
}

impl ModelFile {
    /// The model as zeros, poles and gain.
    pub fn zpk(&self) -> Zpk {
        let c = |v: &[[f64; 2]]| v.iter().map(|r| C64::new(r[0], r[1])).collect::<Vec<_>>();
        Zpk::new(c(&self.zeros), c(&self.poles), self.gain)
            .expect("validated when the file was read or the model identified")
    }

    /// TOML text with a header comment.
    pub fn to_toml(&self) -> String {
        let body = toml::to_string(self).expect("plain numbers and arrays serialise");
        format!(
            "# nanoservo identified model: G(s) = gain * prod(s - zeros) / prod(s - poles),\n\
             # s in rad/s, roots as [re, im] with conjugates listed; from the amplifier input (V)\n\
             # to the sensor output (V). Sampled-data plant: z^-delay_samples * ZOH{{G}}.\n{body}"
        )
    }

    /// Write the file.
    pub fn write(&self, path: &Path) -> Result<()> {
        crate::util::file_io::write_text(path, &self.to_toml())
    }

    /// Read and check a model file.
    pub fn from_file(path: &Path) -> Result<Self> {
        crate::util::file_io::load(path, Self::from_toml_str)
    }

    /// Parse and check; `origin` names the source in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self> {
        let m: ModelFile = crate::util::file_io::parse_toml(text, origin)?;
        m.validate(origin)?;
        Ok(m)
    }

    /// Check every value; errors name the field.
    ///
    /// # Errors
    /// [`Error::Invalid`](crate::Error::Invalid) naming the first field at fault.
    pub fn validate(&self, file: &str) -> Result<()> {
        let check = FieldCheck::new(file);
        self.validate_band(&check)?;
        self.validate_roots(&check)
    }

    /// The sample rate, the band below Nyquist and the gain.
    fn validate_band(&self, check: &FieldCheck) -> Result<()> {
        let show = crate::error::show;
        let bad = |field: &str, value: String, reason: &str| check.invalid(field, value, reason);
        if !(self.sample_rate_hz.is_finite() && self.sample_rate_hz > 0.0) {
            return Err(bad(
                "sample_rate_hz",
                show(self.sample_rate_hz),
                "must be finite and > 0",
            ));
        }
        let nyq = 0.5 * self.sample_rate_hz;
        if !(self.fmin_hz.is_finite() && self.fmin_hz > 0.0 && self.fmin_hz < self.fmax_hz) {
            return Err(bad(
                "fmin_hz",
                show(self.fmin_hz),
                "must satisfy 0 < fmin_hz < fmax_hz",
            ));
        }
        if !(self.fmax_hz.is_finite() && self.fmax_hz < nyq) {
            return Err(bad(
                "fmax_hz",
                show(self.fmax_hz),
                &format!("must be below Nyquist ({} Hz)", show(nyq)),
            ));
        }
        if !(self.gain.is_finite() && self.gain != 0.0) {
            return Err(bad("gain", show(self.gain), "must be finite and non-zero"));
        }
        Ok(())
    }

    /// The numbers of poles and zeros, finite roots, stable poles, conjugate pairs.
    fn validate_roots(&self, check: &FieldCheck) -> Result<()> {
        let show = crate::error::show;
        let bad = |field: &str, value: String, reason: &str| check.invalid(field, value, reason);
        if self.poles.is_empty() {
            return Err(bad("poles", "[]".into(), "at least one pole is needed"));
        }
        if self.poles.len() > MAX_POLES {
            return Err(bad(
                "poles",
                format!("{} roots", self.poles.len()),
                &format!(
                    "at most {MAX_POLES} poles (a stage model of that order is a fit failure)"
                ),
            ));
        }
        if self.zeros.len() >= self.poles.len() {
            return Err(bad(
                "zeros",
                format!("{} roots", self.zeros.len()),
                &format!("need fewer zeros than poles ({})", self.poles.len()),
            ));
        }
        for (field, roots) in [("poles", &self.poles), ("zeros", &self.zeros)] {
            for (i, r) in roots.iter().enumerate() {
                if !(r[0].is_finite() && r[1].is_finite()) {
                    return Err(bad(
                        &format!("{field}[{i}]"),
                        format!("[{}, {}]", show(r[0]), show(r[1])),
                        "must be finite",
                    ));
                }
            }
        }
        if let Some((i, r)) = self.poles.iter().enumerate().find(|(_, r)| r[0] >= 0.0) {
            return Err(bad(
                &format!("poles[{i}]"),
                format!("[{}, {}]", show(r[0]), show(r[1])),
                "a stage model needs every pole in the left half-plane (re < 0); an unstable or \
                 integrating pole is a fit failure: refit with another order or band",
            ));
        }
        let c = |v: &[[f64; 2]]| v.iter().map(|r| C64::new(r[0], r[1])).collect::<Vec<_>>();
        Zpk::new(c(&self.zeros), c(&self.poles), self.gain).map_err(|e| {
            let field = match e {
                crate::lti::LtiError::Unpaired { what, .. } => what,
                _ => "poles",
            };
            bad(field, "(roots)".into(), &e.to_string())
        })?;
        Ok(())
    }
}
