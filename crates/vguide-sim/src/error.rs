//! Errors of scenario configuration and simulation inputs.

use std::path::PathBuf;

use thiserror::Error;
use vguide_core::error::CoreError;
use vguide_core::range::{Range, RangeError, check};

/// An invalid scenario, input file or parameter. Every variant names where the problem is.
#[derive(Debug, Error)]
pub enum SimError {
    /// A config key has a value outside its range.
    #[error("{key} = {value}: must be {range}")]
    OutOfRange {
        /// The config key, as `table.key`.
        key: String,
        /// The rejected value, as written.
        value: String,
        /// The valid range in words.
        range: String,
    },
    /// A required key is missing for the chosen kind.
    #[error("{key} is required when {context}")]
    MissingKey {
        /// The missing key.
        key: String,
        /// Why it is needed.
        context: String,
    },
    /// The TOML could not be parsed.
    #[error("{path}: {message}")]
    Parse {
        /// The config file.
        path: PathBuf,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A data file (polyline or hand-force CSV) is malformed.
    #[error("{path}:{line}: {message}")]
    DataFile {
        /// The file.
        path: PathBuf,
        /// 1-based line number (0 when the problem is the whole file).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A guide file could not be used.
    #[error(transparent)]
    Guide(#[from] vguide_demo::DemoError),
    /// The configured sampled loop is unstable (with the change that fixes it).
    #[error("{0}")]
    Unstable(String),
    /// A core object rejected its parameters.
    #[error("{context}: {source}")]
    Core {
        /// Which table or object.
        context: String,
        /// The core error.
        source: vguide_core::error::CoreError,
    },
}

impl From<RangeError> for SimError {
    fn from(e: RangeError) -> Self {
        SimError::OutOfRange {
            key: e.name,
            value: vguide_core::range::number(e.value),
            range: e.range,
        }
    }
}

pub(crate) fn check_positive(key: &str, v: f64) -> Result<f64, SimError> {
    Ok(check(key, v, Range::Positive)?)
}

pub(crate) fn check_non_negative(key: &str, v: f64) -> Result<f64, SimError> {
    Ok(check(key, v, Range::NonNegative)?)
}

pub(crate) fn check_within(key: &str, v: f64, lo: f64, hi: f64) -> Result<f64, SimError> {
    Ok(check(key, v, Range::Closed(lo, hi))?)
}

pub(crate) fn check_finite(key: &str, v: f64) -> Result<f64, SimError> {
    Ok(check(key, v, Range::Finite)?)
}

/// Maps a core error into a config error for the TOML table `context` (`"[fixture]"`): a
/// parameter out of range is reported under its key (`fixture.k_tau`), anything else with
/// the table named.
pub(crate) fn core(context: &str) -> impl FnOnce(CoreError) -> SimError + '_ {
    move |source| match source {
        CoreError::OutOfRange { name, value, range } => {
            let table = context
                .trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or(context);
            SimError::OutOfRange {
                key: format!("{table}.{name}"),
                value: vguide_core::range::number(value),
                range: range.to_string(),
            }
        }
        source => SimError::Core {
            context: context.into(),
            source,
        },
    }
}
