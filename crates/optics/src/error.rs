use thiserror::Error;

/// Everything that can go wrong while reading, validating or evaluating a camera.
///
/// Every variant that comes from user input names the offending field, so that a front end can print it on one
/// line.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum OpticsError {
    /// A field has a value outside its allowed range, is not finite, or cannot be parsed.
    #[error("{field}: {reason}")]
    InvalidField { field: String, reason: String },
    /// A length or distance carries a unit wfiris does not know.
    #[error("{field}: unknown unit '{unit}' (use one of: {known})")]
    UnknownUnit {
        field: String,
        unit: String,
        known: &'static str,
    },
    /// No built-in camera of that name.
    #[error("unknown camera preset '{name}' (built-in: {known})")]
    UnknownPreset { name: String, known: String },
    /// A camera file could not be read.
    #[error("{path}: {reason}")]
    Io { path: String, reason: String },
    /// The request would need more memory than the budget (`wfiris_config::budget`).
    #[error(transparent)]
    Budget(#[from] wfiris_config::BudgetError),
    /// A camera file is not valid TOML or does not have the expected fields.
    #[error("{origin}: {reason}")]
    Parse { origin: String, reason: String },
}

impl OpticsError {
    pub(crate) fn field(field: impl Into<String>, reason: impl Into<String>) -> Self {
        OpticsError::InvalidField {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

pub type Result<T, E = OpticsError> = std::result::Result<T, E>;

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(field: &str, value: f64) -> Result<f64> {
    finite(field, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(OpticsError::field(
            field,
            format!("must be > 0, got {value}"),
        ))
    }
}

/// Checks that `value` is finite and in `lo..=hi` (`unit` for the message).
pub(crate) fn within(field: &str, value: f64, lo: f64, hi: f64, unit: &str) -> Result<f64> {
    finite(field, value)?;
    if (lo..=hi).contains(&value) {
        Ok(value)
    } else {
        Err(OpticsError::field(
            field,
            format!(
                "must be in {lo}..={hi}{unit}, got {}",
                crate::units::readable(value)
            ),
        ))
    }
}

/// Checks that `value` is a finite number.
pub(crate) fn finite(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(OpticsError::field(
            field,
            format!("must be a finite number, got {value}"),
        ))
    }
}
