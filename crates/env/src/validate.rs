//! Configuration errors and the value rules every config struct checks with.
//!
//! Its own module so that the parts (reward, realism) and the whole (`config`) both use
//! it without either importing the other.

use omninav_world::ScenarioError;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A configuration that cannot be used, with where and why.
#[derive(Debug, Error)]
pub enum ConfigError {
    #[error("{}: cannot read: {source}", file.display())]
    Io {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}:{line}:{column}: {}{message}", file.display(), field.as_ref().map(|f| format!("field `{f}`: ")).unwrap_or_default())]
    Parse {
        file: PathBuf,
        line: usize,
        column: usize,
        /// Dotted path of the field being read when the error happened, if known.
        field: Option<String>,
        message: String,
    },
    #[error("{}: field `{field}`: {rule}", file.display())]
    Invalid {
        file: PathBuf,
        field: String,
        rule: String,
    },
}

impl ConfigError {
    /// Turns a rule broken inside a value loaded from `file` into an error naming it.
    pub fn invalid(file: &Path, field: impl Into<String>, rule: impl Into<String>) -> Self {
        ConfigError::Invalid {
            file: file.to_path_buf(),
            field: field.into(),
            rule: rule.into(),
        }
    }

    pub(crate) fn from_scenario(file: &Path, prefix: &str, e: ScenarioError) -> Self {
        match e {
            ScenarioError::Invalid { field, rule } => {
                Self::invalid(file, format!("{prefix}{field}"), rule)
            }
            other => Self::invalid(file, prefix.trim_end_matches('.'), other.to_string()),
        }
    }
}

/// Fails with a field-named error unless `v` is finite and positive.
pub(crate) fn require_positive(file: &Path, field: &str, v: f32) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            file,
            field,
            format!("must be positive and finite, got {v}"),
        ))
    }
}

/// Fails with a field-named error unless `v` is finite and not negative.
pub(crate) fn require_non_negative(file: &Path, field: &str, v: f32) -> Result<(), ConfigError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            file,
            field,
            format!("must be finite and not negative, got {v}"),
        ))
    }
}
