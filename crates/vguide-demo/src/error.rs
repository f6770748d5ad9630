//! Errors of demonstration import, guide files and synthesis.

use std::path::PathBuf;

use thiserror::Error;
use vguide_core::range::{Range, check};

/// What went wrong, with the file and line where there is one.
#[derive(Debug, Error)]
pub enum DemoError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A line of a demonstration CSV is bad.
    #[error("{path}:{line}: {message}")]
    Line {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong, with the value.
        message: String,
    },
    /// The demonstration as a whole is unusable.
    #[error("{path}: {message}")]
    Demonstration {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A guide file is malformed or of an unknown version.
    #[error("guide {path}: {message}")]
    Guide {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// An option is out of range.
    #[error("{name} = {value}: must be {range}")]
    Option {
        /// The option (flag) name.
        name: &'static str,
        /// The value given.
        value: String,
        /// The valid range.
        range: String,
    },
}

fn in_range(name: &'static str, v: f64, range: Range) -> Result<f64, DemoError> {
    check(name, v, range).map_err(|e| DemoError::Option {
        name,
        value: vguide_core::range::number(v),
        range: e.range,
    })
}

pub(crate) fn check_within(name: &'static str, v: f64, lo: f64, hi: f64) -> Result<f64, DemoError> {
    in_range(name, v, Range::Closed(lo, hi))
}
