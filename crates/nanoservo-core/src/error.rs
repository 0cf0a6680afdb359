//! Typed parameter errors, shared by every element of the core.

use core::fmt;

/// Why a parameter set was rejected. `name` is the parameter's name as it appears in the
/// builder (and in configuration files), so the message can point at it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamError {
    /// A parameter is NaN or infinite.
    NonFinite {
        /// Parameter name.
        name: &'static str,
        /// Offending value.
        value: f64,
    },
    /// A parameter that must be strictly positive is not.
    NonPositive {
        /// Parameter name.
        name: &'static str,
        /// Offending value.
        value: f64,
    },
    /// A parameter lies outside its admissible interval.
    OutOfRange {
        /// Parameter name.
        name: &'static str,
        /// Offending value.
        value: f64,
        /// Smallest admissible value.
        min: f64,
        /// Largest admissible value.
        max: f64,
    },
    /// A relation between parameters does not hold.
    Constraint {
        /// Parameter (or group) name.
        name: &'static str,
        /// The relation that must hold.
        requirement: &'static str,
    },
}

/// A number for a message: plain when readable, in exponent form when tiny or huge (so that
/// `1e300` does not print as three hundred digits); the std crate's `error::show` is the same.
#[derive(Clone, Copy)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        let a = libm::fabs(v);
        if !v.is_finite() || a == 0.0 || (1e-4..1e9).contains(&a) {
            write!(f, "{v}")
        } else {
            write!(f, "{v:e}")
        }
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ParamError::NonFinite { name, value } => {
                write!(f, "parameter `{name}` must be finite, got {}", Num(value))
            }
            ParamError::NonPositive { name, value } => {
                write!(f, "parameter `{name}` must be > 0, got {}", Num(value))
            }
            ParamError::OutOfRange {
                name,
                value,
                min,
                max,
            } => write!(
                f,
                "parameter `{name}` = {} is outside [{}, {}]",
                Num(value),
                Num(min),
                Num(max)
            ),
            ParamError::Constraint { name, requirement } => {
                write!(f, "parameter `{name}`: {requirement}")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for ParamError {}

/// `value` must be finite.
pub fn finite(name: &'static str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ParamError::NonFinite { name, value })
    }
}

/// `value` must be finite and strictly positive.
pub fn positive(name: &'static str, value: f64) -> Result<f64, ParamError> {
    finite(name, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(ParamError::NonPositive { name, value })
    }
}

/// `value` must be finite and `>= 0`.
pub fn non_negative(name: &'static str, value: f64) -> Result<f64, ParamError> {
    finite(name, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(ParamError::OutOfRange {
            name,
            value,
            min: 0.0,
            max: f64::INFINITY,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::format;

    /// Each error names its parameter and value; numbers are plain when readable and in
    /// exponent form when tiny or huge.
    #[test]
    fn messages_name_the_parameter_and_show_the_value() {
        let e = ParamError::NonPositive {
            name: "ki",
            value: -2.5,
        };
        assert_eq!(format!("{e}"), "parameter `ki` must be > 0, got -2.5");
        let e = ParamError::OutOfRange {
            name: "delay",
            value: 1e300,
            min: 0.0,
            max: 3.0,
        };
        assert_eq!(
            format!("{e}"),
            "parameter `delay` = 1e300 is outside [0, 3]"
        );
        let shown = |v: f64| format!("{}", Num(v));
        assert_eq!(shown(1.5e-9), "1.5e-9");
        assert_eq!(shown(0.25), "0.25");
        assert_eq!(shown(0.0), "0");
        assert_eq!(shown(f64::NAN), "NaN");
    }
}
