//! What can go wrong starting, steering or ending a session.

use thiserror::Error;

/// A session error.
#[derive(Debug, Error)]
pub enum SessionError {
    /// A value out of range; names the option or key, the value and the valid range.
    #[error("{key} = {value}: must be {range}")]
    OutOfRange {
        /// The option or key.
        key: String,
        /// The bad value.
        value: String,
        /// The valid range.
        range: String,
    },
    /// A command-line style option out of range.
    #[error("{flag} {value}: must be {range}")]
    BadOption {
        /// The option, e.g. `--rate`.
        flag: &'static str,
        /// The bad value.
        value: String,
        /// The valid range.
        range: String,
    },
    /// Options that do not go together.
    #[error("{0}")]
    Conflict(String),
    /// A scenario or guide could not be read or is invalid.
    #[error("in {origin}: {source}")]
    Scenario {
        /// Where it came from.
        origin: String,
        /// Why.
        source: vguide_sim::SimError,
    },
    /// A guide could not be read.
    #[error(transparent)]
    Guide(#[from] vguide_demo::DemoError),
    /// The `[safety]` table is invalid.
    #[error("in {origin}: {source}")]
    Safety {
        /// Where it came from.
        origin: String,
        /// Why.
        source: vguide_device::safety::SafetyConfigError,
    },
    /// A vendor library or device failed.
    #[error(transparent)]
    Vendor(#[from] vguide_vendor::VendorError),
    /// The log could not be written.
    #[error(transparent)]
    Log(#[from] vguide_log::LogError),
    /// A CRTK configuration value out of range.
    #[error("in {origin}: {source}")]
    CrtkConfig {
        /// Where the value came from.
        origin: String,
        /// What is wrong.
        source: vguide_crtk::config::ConfigError,
    },
    /// The CRTK device could not be reached.
    #[error(transparent)]
    Crtk(#[from] vguide_crtk::CrtkError),
    /// File or thread trouble.
    #[error("{what}: {source}")]
    Io {
        /// What was being done.
        what: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// The command channel is full (the servo loop is not taking commands).
    #[error("the session is not taking commands (its channel is full or it has ended)")]
    CommandsFull,
}
