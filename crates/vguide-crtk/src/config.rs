//! Where a CRTK device is and how to talk to it: the DDS domain, the ROS 2 namespace and
//! the quality of service. Checked once by [`CrtkConfig::new`]; every value after that is
//! valid.

use std::time::Duration;

use ros2_client::qos::{Durability, History, Reliability, WhenFull};
use ros2_client::{Name, QosProfile};

/// The QoS reliability of vguide's readers and writers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReliabilityKind {
    /// Retransmitted until acknowledged (ROS 2's default; what the dVRK and
    /// sawSensablePhantom publishers offer).
    Reliable,
    /// Sent once. A best-effort reader matches any writer.
    BestEffort,
}

impl ReliabilityKind {
    /// The name in config files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Reliable => "reliable",
            Self::BestEffort => "best_effort",
        }
    }

    /// Parses `reliable` or `best_effort`.
    pub fn parse(name: &str) -> Result<Self, ConfigError> {
        match name {
            "reliable" => Ok(Self::Reliable),
            "best_effort" => Ok(Self::BestEffort),
            other => Err(ConfigError::Reliability(other.to_string())),
        }
    }
}

/// A CRTK configuration value out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The domain id.
    #[error("crtk domain_id {0} is out of range: ROS 2 domains are 0 to 232")]
    Domain(u32),
    /// The namespace.
    #[error(
        "crtk namespace {0:?} is not a ROS 2 namespace: it must start with '/', and each part must start with a letter and hold only letters, digits and '_' (e.g. /arm, /MTML)"
    )]
    Namespace(String),
    /// The reliability.
    #[error("crtk reliability {0:?} is not one of: reliable, best_effort")]
    Reliability(String),
    /// The history depth.
    #[error("crtk depth {0} is out of range: 1 to 1000 samples")]
    Depth(usize),
    /// The connect timeout.
    #[error("crtk connect_timeout {0} s is out of range: 0.1 to 60 s")]
    ConnectTimeout(f64),
}

/// A validated CRTK configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct CrtkConfig {
    domain_id: u16,
    namespace: String,
    reliability: ReliabilityKind,
    depth: usize,
    require_homed: bool,
    connect_timeout: Duration,
}

/// ROS 2's default domain (`ROS_DOMAIN_ID` unset).
pub const DEFAULT_DOMAIN: u16 = 0;
/// sawSensablePhantom's default arm namespace.
pub const DEFAULT_NAMESPACE: &str = "/arm";
/// ROS 2's default history depth (`rclcpp::QoS(10)`).
pub const DEFAULT_DEPTH: usize = 10;
/// How long `enable` waits for the device to appear and be enabled, s.
pub const DEFAULT_CONNECT_TIMEOUT_S: f64 = 5.0;

impl Default for CrtkConfig {
    fn default() -> Self {
        Self {
            domain_id: DEFAULT_DOMAIN,
            namespace: DEFAULT_NAMESPACE.to_string(),
            reliability: ReliabilityKind::Reliable,
            depth: DEFAULT_DEPTH,
            require_homed: true,
            connect_timeout: Duration::from_secs_f64(DEFAULT_CONNECT_TIMEOUT_S),
        }
    }
}

/// True for a ROS 2 namespace: `/`, then parts of letters, digits and `_`, each starting
/// with a letter or `_`.
pub fn valid_namespace(ns: &str) -> bool {
    let Some(rest) = ns.strip_prefix('/') else {
        return false;
    };
    !rest.is_empty()
        && rest.split('/').all(|part| {
            let mut chars = part.chars();
            chars
                .next()
                .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
                && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        })
}

impl CrtkConfig {
    /// A configuration, every value checked.
    pub fn new(
        domain_id: u32,
        namespace: &str,
        reliability: ReliabilityKind,
        depth: usize,
        require_homed: bool,
        connect_timeout_s: f64,
    ) -> Result<Self, ConfigError> {
        let domain = u16::try_from(domain_id)
            .ok()
            .filter(|d| *d <= 232)
            .ok_or(ConfigError::Domain(domain_id))?;
        let trimmed = namespace.trim_end_matches('/');
        if !valid_namespace(trimmed) {
            return Err(ConfigError::Namespace(namespace.to_string()));
        }
        if !(1..=1000).contains(&depth) {
            return Err(ConfigError::Depth(depth));
        }
        if !(0.1..=60.0).contains(&connect_timeout_s) {
            return Err(ConfigError::ConnectTimeout(connect_timeout_s));
        }
        Ok(Self {
            domain_id: domain,
            namespace: trimmed.to_string(),
            reliability,
            depth,
            require_homed,
            connect_timeout: Duration::from_secs_f64(connect_timeout_s),
        })
    }

    /// The default configuration in another namespace.
    pub fn with_namespace(namespace: &str) -> Result<Self, ConfigError> {
        let d = Self::default();
        Self::new(
            d.domain_id.into(),
            namespace,
            d.reliability,
            d.depth,
            d.require_homed,
            d.connect_timeout.as_secs_f64(),
        )
    }

    /// The DDS domain.
    pub fn domain_id(&self) -> u16 {
        self.domain_id
    }
    /// The namespace, e.g. `/arm`.
    pub fn namespace(&self) -> &str {
        &self.namespace
    }
    /// The reliability.
    pub fn reliability(&self) -> ReliabilityKind {
        self.reliability
    }
    /// The history depth.
    pub fn depth(&self) -> usize {
        self.depth
    }
    /// Force only once the device reports `is_homed`.
    pub fn require_homed(&self) -> bool {
        self.require_homed
    }
    /// How long `enable` waits.
    pub fn connect_timeout(&self) -> Duration {
        self.connect_timeout
    }

    /// The QoS of every reader and writer: volatile, keep-last `depth`.
    pub fn qos(&self) -> QosProfile {
        let reliability = match self.reliability {
            ReliabilityKind::Reliable => Reliability::Reliable {
                when_full: WhenFull::Fail,
            },
            ReliabilityKind::BestEffort => Reliability::BestEffort,
        };
        QosProfile::publisher_default()
            .reliability(reliability)
            .durability(Durability::Volatile)
            .history(History::KeepLast { depth: self.depth })
    }

    /// The ROS 2 name of a topic in the namespace (`/arm/measured_cp`).
    pub fn topic(&self, base: &str) -> Name {
        // The namespace was checked in `new` and the bases are vguide's constants.
        Name::new(&self.namespace, base).unwrap_or_else(|_| Name::new("/", base).expect("base"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn namespaces_are_checked() {
        for good in ["/arm", "/MTML", "/a/b_2", "/_x"] {
            assert!(valid_namespace(good), "{good}");
        }
        for bad in ["", "/", "arm", "/2arm", "/a b", "/a//b", "/a-b"] {
            assert!(!valid_namespace(bad), "{bad}");
        }
    }

    #[test]
    fn out_of_range_values_are_refused_with_the_range() {
        let r = ReliabilityKind::Reliable;
        let e = CrtkConfig::new(233, "/arm", r, 10, true, 5.0).unwrap_err();
        assert!(e.to_string().contains("0 to 232"), "{e}");
        assert!(CrtkConfig::new(0, "/arm", r, 0, true, 5.0).is_err());
        assert!(CrtkConfig::new(0, "/arm", r, 10, true, 0.0).is_err());
        assert!(CrtkConfig::new(0, "arm", r, 10, true, 5.0).is_err());
        assert!(ReliabilityKind::parse("sometimes").is_err());
        let ok = CrtkConfig::new(7, "/MTML/", r, 10, false, 1.0).unwrap();
        assert_eq!(ok.namespace(), "/MTML");
        assert_eq!(ok.domain_id(), 7);
    }
}
