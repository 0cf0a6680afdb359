//! Range checks of a file's fields: errors name the file, the dotted field and the value.

use crate::error::{Error, Result};

/// Range checks of one file's fields; errors name the file, the dotted field and the value.
pub(crate) struct FieldCheck<'a> {
    file: &'a str,
}

impl<'a> FieldCheck<'a> {
    /// Checks of fields of `file` (a path, or "embedded ...").
    pub(crate) fn new(file: &'a str) -> Self {
        Self { file }
    }
}

impl FieldCheck<'_> {
    /// The error for `field` = `value`.
    pub(crate) fn invalid(&self, field: &str, value: impl ToString, reason: &str) -> Error {
        Error::Invalid {
            file: self.file.to_string(),
            field: field.to_string(),
            value: value.to_string(),
            reason: reason.to_string(),
        }
    }
    /// Finite.
    pub(crate) fn finite(&self, field: &str, v: f64) -> Result<()> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(self.invalid(field, crate::error::show(v), "must be finite"))
        }
    }
    /// Finite and `> 0`.
    pub(crate) fn positive(&self, field: &str, v: f64) -> Result<()> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(self.invalid(field, crate::error::show(v), "must be finite and > 0"))
        }
    }
    /// Finite and `>= 0`.
    pub(crate) fn non_negative(&self, field: &str, v: f64) -> Result<()> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(self.invalid(field, crate::error::show(v), "must be finite and >= 0"))
        }
    }
}

/// `values` as a TOML array, `[a, b, c]` (each by `Display`), for messages that quote a field.
pub(crate) fn toml_list<T: std::fmt::Display>(values: &[T]) -> String {
    let items: Vec<String> = values.iter().map(ToString::to_string).collect();
    format!("[{}]", items.join(", "))
}
