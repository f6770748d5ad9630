//! What can go wrong starting or running the trainer.

use thiserror::Error;

/// A trainer error.
#[derive(Debug, Error)]
pub enum ServeError {
    /// An option out of range or options that do not go together.
    #[error("{0}")]
    Option(String),
    /// The session could not start or change.
    #[error(transparent)]
    Session(#[from] vguide_session::SessionError),
    /// A socket or file.
    #[error("{what}: {source}")]
    Io {
        /// What was being done.
        what: String,
        /// The OS error.
        source: std::io::Error,
    },
}
