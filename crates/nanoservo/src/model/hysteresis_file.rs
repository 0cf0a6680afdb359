//! Identified Bouc-Wen element as a TOML file, written by the `identify-hysteresis` command.
//!
//! ```toml
//! d = 0.6            # V/V: y = offset_v + d u - h, u amplifier-input V, y sensor V
//! alpha1 = 0.06      # V/V   dh = alpha1 du - alpha2 |du| h - alpha3 du |h|   (eq. 2)
//! alpha2 = 0.04      # 1/V
//! alpha3 = 0.04      # 1/V
//! offset_v = 0.0     # V
//! u0_v = 5.0         # input at the record's first sample (V)
//! h0_v = 0.25        # h there (V)
//! [fit]              # informational
//! rms_error_pct = 0.01
//! max_error_pct = 0.04
//! ```

use crate::error::{Error, Result};
use nanoservo_core::ParamError;
use nanoservo_core::bouc_wen::BoucWenParams;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Fit figures stored beside the element (informational).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopFitSummary {
    /// RMS loop error (% of the output range).
    pub rms_error_pct: f64,
    /// Largest loop error (% of the output range).
    pub max_error_pct: f64,
    /// Record the element was identified from.
    pub record: String,
}

/// Largest bound of the hysteretic state `alpha1/(alpha2 + alpha3)` a file may give (record
/// units, V): a thousand times a ±10 V sensor's range.
pub(crate) const MAX_H_BOUND_V: f64 = 1e4;

/// The file's contents.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HysteresisFile {
    /// `d` (V/V).
    pub d: f64,
    /// `α1` (V/V).
    pub alpha1: f64,
    /// `α2` (1/V).
    pub alpha2: f64,
    /// `α3` (1/V).
    pub alpha3: f64,
    /// Output offset (V).
    pub offset_v: f64,
    /// Input at the record's first sample (V).
    pub u0_v: f64,
    /// Hysteretic state at the record's first sample (V).
    pub h0_v: f64,
    /// What the identification found that makes the element less trustworthy
    /// (informational).
    #[serde(default)]
    pub warnings: Vec<String>,
    /// Fit figures.
    pub fit: Option<LoopFitSummary>,
}

impl HysteresisFile {
    /// The element's parameters.
    pub fn params(&self) -> BoucWenParams {
        BoucWenParams::new(self.d, self.alpha1, self.alpha2, self.alpha3)
            .expect("validated when read or identified")
    }

    /// TOML text with a header comment.
    pub fn to_toml(&self) -> String {
        let body = toml::to_string(self).expect("plain numbers serialise");
        format!(
            "# nanoservo identified Bouc-Wen element (eq. 2) in record units: u amplifier-input V,\n\
             # y sensor V; y = offset_v + d u - h, dh = alpha1 du - alpha2 |du| h - alpha3 du |h|,\n\
             # h = h0_v at u = u0_v. d, alpha1 in V/V; alpha2, alpha3 in 1/V.\n{body}"
        )
    }

    /// Write the file.
    pub fn write(&self, path: &Path) -> Result<()> {
        crate::util::file_io::write_text(path, &self.to_toml())
    }

    /// Read and check.
    pub fn from_file(path: &Path) -> Result<Self> {
        crate::util::file_io::load(path, Self::from_toml_str)
    }

    /// Parse and check; `origin` names the source in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self> {
        let f: HysteresisFile = crate::util::file_io::parse_toml(text, origin)?;
        let bad = |field: &str, value: f64, reason: String| Error::Invalid {
            file: origin.to_string(),
            field: field.to_string(),
            value: crate::error::show(value),
            reason,
        };
        BoucWenParams::new(f.d, f.alpha1, f.alpha2, f.alpha3).map_err(|e| {
            let name = match e {
                ParamError::NonFinite { name, .. }
                | ParamError::NonPositive { name, .. }
                | ParamError::OutOfRange { name, .. }
                | ParamError::Constraint { name, .. } => name,
            };
            let value = match name {
                "d" => f.d,
                "alpha1" => f.alpha1,
                "alpha2" => f.alpha2,
                _ => f.alpha3,
            };
            bad(name, value, e.to_string())
        })?;
        if f.alpha1 >= f.d {
            return Err(bad(
                "alpha1",
                f.alpha1,
                format!(
                    "must be below d = {}: d - alpha1 is the element's slope at h = 0 (what \
                     every small reversal sees); at or below zero the identified gain \
                     vanishes or changes sign and the element has no inverse",
                    crate::error::show(f.d)
                ),
            ));
        }
        let bound = f.alpha1 / (f.alpha2 + f.alpha3);
        if !(bound.is_finite() && bound <= MAX_H_BOUND_V) {
            return Err(bad(
                "alpha2",
                f.alpha2,
                format!(
                    "alpha1/(alpha2 + alpha3), the bound of h, is {} V, above {} V: no loop \
                     within a sensor's range (alpha2 + alpha3 too small for alpha1)",
                    crate::error::show(bound),
                    crate::error::show(MAX_H_BOUND_V)
                ),
            ));
        }
        if let Some(fit) = &f.fit {
            for (field, v) in [
                ("fit.rms_error_pct", fit.rms_error_pct),
                ("fit.max_error_pct", fit.max_error_pct),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(bad(field, v, "must be finite and >= 0".into()));
                }
            }
        }
        for (field, v) in [("offset_v", f.offset_v), ("u0_v", f.u0_v), ("h0_v", f.h0_v)] {
            if !v.is_finite() {
                return Err(bad(field, v, "must be finite".into()));
            }
        }
        Ok(f)
    }
}
