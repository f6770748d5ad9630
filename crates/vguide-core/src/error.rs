//! Errors raised when core objects are built from invalid parameters.

use thiserror::Error;

use crate::range::Range;

/// A parameter given to a core constructor or checked setter is out of range.
///
/// `name` is the parameter's name as the user knows it (for example `k_tau`), so that a
/// front end can map it to a config key.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CoreError {
    /// A scalar parameter is outside its valid range (or not finite).
    #[error("{name} = {}: must be {range}", crate::range::number(*value))]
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

fn in_range(name: &'static str, value: f64, range: Range) -> CoreResult<f64> {
    crate::range::check(name, value, range).map_err(|_| CoreError::OutOfRange {
        name,
        value,
        range: range.fixed_words().unwrap_or("in range"),
    })
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(name: &'static str, value: f64) -> CoreResult<f64> {
    in_range(name, value, Range::Positive)
}

/// Checks that `value` is finite and not negative.
pub(crate) fn non_negative(name: &'static str, value: f64) -> CoreResult<f64> {
    in_range(name, value, Range::NonNegative)
}

/// Checks that `value` is finite.
pub(crate) fn finite(name: &'static str, value: f64) -> CoreResult<f64> {
    in_range(name, value, Range::Finite)
}

/// Checks that `value` is finite, not below `lo` (above it where `lo` is excluded) and at
/// most `hi`; `range` says so in words (`"> 0 and <= 1e7"`).
pub(crate) fn bounded(
    name: &'static str,
    value: f64,
    (lo, lo_included): (f64, bool),
    hi: f64,
    range: &'static str,
) -> CoreResult<f64> {
    let above = if lo_included { value >= lo } else { value > lo };
    if value.is_finite() && above && value <= hi {
        Ok(value)
    } else {
        Err(CoreError::OutOfRange { name, value, range })
    }
}

/// Checks that `value` is in (0, 1].
pub(crate) fn unit_interval(name: &'static str, value: f64) -> CoreResult<f64> {
    in_range(name, value, Range::UnitInterval)
}
