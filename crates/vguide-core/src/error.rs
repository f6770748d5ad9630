//! Errors raised when core objects are built from invalid parameters.

use thiserror::Error;

/// A parameter given to a core constructor or checked setter is out of range.
///
/// `name` is the parameter's name as the user knows it (for example `k_tau`), so that a
/// front end can map it to a config key.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CoreError {
    /// A scalar parameter is outside its valid range (or not finite).
    #[error("{name} = {value}: must be {range}")]
    OutOfRange {
        /// Parameter name.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// The valid range, in words (for example `"> 0"` or `"in (0, 1]"`).
        range: &'static str,
    },
    /// A path cannot be built from the given geometry.
    #[error("invalid path: {reason}")]
    InvalidPath {
        /// What is wrong with it.
        reason: String,
    },
    /// A speed profile cannot be built from the given data.
    #[error("invalid speed profile: {reason}")]
    InvalidSpeedProfile {
        /// What is wrong with it.
        reason: String,
    },
}

/// Result alias for core constructors.
pub type CoreResult<T> = Result<T, CoreError>;

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(name: &'static str, value: f64) -> CoreResult<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(CoreError::OutOfRange {
            name,
            value,
            range: "finite and > 0",
        })
    }
}

/// Checks that `value` is finite and not negative.
pub(crate) fn non_negative(name: &'static str, value: f64) -> CoreResult<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(CoreError::OutOfRange {
            name,
            value,
            range: "finite and >= 0",
        })
    }
}

/// Checks that `value` is finite.
pub(crate) fn finite(name: &'static str, value: f64) -> CoreResult<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(CoreError::OutOfRange {
            name,
            value,
            range: "finite",
        })
    }
}
