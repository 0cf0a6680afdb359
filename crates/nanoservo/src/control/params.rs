//! Controller parameters (TOML): the paper's printed values plus the choices it leaves open.
//!
//! [`Params`](super::Params) is one section per controller (each defined, with its validation, in that
//! controller's file), the shared sliding-mode choices (`[smc]`) and the reference protocol
//! (`[reference]`). A file overrides the embedded defaults field by field; every section is
//! validated whichever controller is run.

use super::{ControllerKind, Params};
use crate::error::{Error, Result};
use crate::util::field_check::FieldCheck;
use std::path::Path;

/// The embedded default: the paper's parameters (see `data/default_parameters.toml`).
pub const DEFAULT_PARAMETERS_TOML: &str = include_str!("../../data/default_parameters.toml");

impl Params {
    /// The embedded defaults (the paper's values).
    pub fn paper() -> Self {
        Self::from_toml_str(DEFAULT_PARAMETERS_TOML, "embedded default parameters")
            .expect("the embedded parameters are valid (checked by tests)")
    }

    /// Parse a complete parameter set; `origin` names the source in errors.
    ///
    /// # Errors
    /// Syntax, a missing, unknown or mistyped field, or a value out of its range.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self> {
        let p: Params = crate::util::file_io::parse_toml(text, origin)?;
        p.validate(origin)?;
        Ok(p)
    }

    /// Read a parameter file: its values override the paper's, so a file may give only the
    /// fields it changes (a file written by `tune` gives them all).
    ///
    /// # Errors
    /// As [`Params::from_overrides`], or the file cannot be read.
    pub fn from_file(path: &Path) -> Result<Self> {
        crate::util::file_io::load(path, Self::from_overrides)
    }

    /// Parse `text` as overrides of the embedded defaults; `origin` names it in errors.
    /// Unknown or misspelt fields are errors, as in a complete file.
    ///
    /// # Errors
    /// Syntax, an unknown or mistyped field (its dotted path named), or a value out of range.
    pub fn from_overrides(text: &str, origin: &str) -> Result<Self> {
        let mut merged: toml::Table = crate::util::file_io::parse_toml(DEFAULT_PARAMETERS_TOML, "")
            .expect("the embedded parameters are TOML");
        let overrides: toml::Table = crate::util::file_io::parse_toml(text, origin)?;
        merge(&mut merged, overrides);
        // the path of a mistyped value (`proposed.alpha`) survives into the message
        let p: Params = serde_path_to_error::deserialize(toml::Value::Table(merged)).map_err(
            |e: serde_path_to_error::Error<toml::de::Error>| Error::Parse {
                file: origin.to_string(),
                message: format!("`{}`: {}", e.path(), e.inner().message()),
            },
        )?;
        p.validate(origin)?;
        Ok(p)
    }

    /// The whole set as TOML (what the `tune` command writes).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("plain numbers and arrays serialise")
    }

    /// Every controller's section against `stage` (what depends on the sampling rate
    /// and the stage, e.g. a derivative corner or a damping corner below Nyquist), whichever
    /// controller is run: a file with a section that cannot be built is wrong even where that
    /// section is unused. `origin` names the parameters in errors.
    ///
    /// # Errors
    /// [`Error::Param`] naming the file and the section.
    pub fn check_against(&self, stage: &crate::stage::StageConfig, origin: &str) -> Result<()> {
        ControllerKind::ALL
            .into_iter()
            .try_for_each(|k| k.spec().check_against(self, stage))
            .map_err(|e| match e {
                Error::Param { context, source } => Error::Param {
                    context: format!(
                        "{origin}: section [{context}] (every section is checked against the \
                         stage, whichever controller runs)"
                    ),
                    source,
                },
                other => other,
            })
    }

    /// Every section, whichever controller is run.
    fn validate(&self, file: &str) -> Result<()> {
        for kind in ControllerKind::ALL {
            kind.spec().validate(self, file)?;
        }
        let c = FieldCheck::new(file);
        self.reference.validate(&c)?;
        self.smc.validate(&c, self.proposed.p.len())
    }
}

/// Recursively overwrite `base` with `over` (tables merge, everything else replaces).
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}
