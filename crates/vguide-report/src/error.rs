//! Errors of writing reports and figures.

use std::path::PathBuf;

use thiserror::Error;

/// A report or figure could not be written.
#[derive(Debug, Error)]
pub enum ReportError {
    /// Drawing or encoding a figure failed.
    #[error("plotting {path}: {message}")]
    Plot {
        /// The figure.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// A file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The scenario could not be read or is invalid.
    #[error("in {path}: {source}")]
    Scenario {
        /// The scenario file.
        path: PathBuf,
        /// Why.
        source: vguide_sim::SimError,
    },
    /// A job larger than the sane limit, refused unless forced.
    #[error("{what}, more than {limit}: give --force to run it anyway")]
    TooBig {
        /// What the job would cost.
        what: String,
        /// The limit.
        limit: String,
    },
    /// The experiment failed.
    #[error(transparent)]
    Experiment(#[from] vguide_experiment::error::ExperimentError),
}

/// Maps an I/O error to the file it concerns.
pub(crate) fn io(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> ReportError + '_ {
    move |source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    }
}
