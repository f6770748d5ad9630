//! What can go wrong with a CRTK device, and how bad it is.

use vguide_device::device::{DeviceError, ErrorKind};

/// A CRTK backend error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CrtkError {
    /// The DDS layer refused something.
    #[error("crtk: {what}: {detail}")]
    Dds {
        /// What vguide was doing.
        what: String,
        /// What RustDDS said.
        detail: String,
    },
    /// The device did not appear, or did not become ready, in time.
    #[error(
        "crtk: {what} within {timeout_s} s on domain {domain} (is the device's ROS 2 node running, on this domain, in this namespace? `vguide devices` lists the CRTK devices it sees)"
    )]
    NotReady {
        /// What was missing.
        what: String,
        /// The wait, s.
        timeout_s: f64,
        /// The domain.
        domain: u16,
    },
    /// The device reports a state in which force must be zero.
    #[error("crtk: {namespace}/operating_state is {state} (homed: {homed}); force must be zero")]
    NotEnabled {
        /// The namespace.
        namespace: String,
        /// The reported state.
        state: String,
        /// `is_homed`.
        homed: bool,
    },
    /// A slave arm starts outside its limits: nothing is commanded.
    #[error("crtk: the slave at {namespace} starts outside its limits: {why}")]
    SlaveLimit {
        /// The namespace.
        namespace: String,
        /// The limit it breaks.
        why: String,
    },
    /// A `servo_cf` write was refused (the reliable queue is full).
    #[error("crtk: writing servo_cf failed: {0}")]
    Write(String),
}

impl DeviceError for CrtkError {
    fn kind(&self) -> ErrorKind {
        match self {
            Self::Write(_) => ErrorKind::Recoverable,
            _ => ErrorKind::Fatal,
        }
    }

    fn code(&self) -> &'static str {
        match self {
            Self::Dds { .. } => "crtk: DDS error",
            Self::NotReady { .. } => "crtk: device not ready",
            Self::NotEnabled { state, .. } => match state.as_str() {
                "DISABLED" => "crtk: operating_state DISABLED",
                "FAULT" => "crtk: operating_state FAULT",
                "PAUSED" => "crtk: operating_state PAUSED",
                "ENABLED" => "crtk: operating_state ENABLED but not homed",
                _ => "crtk: operating_state unknown",
            },
            Self::SlaveLimit { .. } => "crtk: slave outside its limits",
            Self::Write(_) => "crtk: servo_cf write failed",
        }
    }
}
