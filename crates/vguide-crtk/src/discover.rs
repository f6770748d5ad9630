//! The CRTK devices on a domain: every namespace with an `operating_state` topic of
//! `crtk_msgs/OperatingState`, and the state it reports.

use std::collections::BTreeSet;
use std::time::{Duration, Instant};

use crate::config::{CrtkConfig, ReliabilityKind};
use crate::error::CrtkError;
use crate::link::{self, DeviceState};
use crate::msg::{OperatingState, RosMessage};
use crate::node::RosNode;

/// A CRTK device seen on the domain.
#[derive(Debug, Clone, PartialEq)]
pub struct FoundDevice {
    /// Its namespace, e.g. `/arm`.
    pub namespace: String,
    /// Its state, if a sample arrived while listening.
    pub state: Option<DeviceState>,
}

/// The namespace of a DDS or ROS topic name that is some namespace's `operating_state`.
pub fn namespace_of(topic: &str) -> Option<String> {
    let ros = topic.strip_prefix("rt").unwrap_or(topic);
    let ns = ros.strip_suffix("/operating_state")?;
    crate::config::valid_namespace(ns).then(|| ns.to_string())
}

/// Listens on `domain` for `listen`, then for each CRTK device found up to `listen` more
/// for its state.
pub fn discover(domain: u16, listen: Duration) -> Result<Vec<FoundDevice>, CrtkError> {
    let node = RosNode::open(&listener(domain, "/vguide_discovery")?, "vguide_devices")?;
    std::thread::sleep(listen);
    let type_name = OperatingState::dds_type_name();
    let namespaces: BTreeSet<String> = node
        .context()
        .discovered_topics()
        .into_iter()
        .filter(|t| t.type_name == type_name)
        .filter_map(|t| namespace_of(&t.name))
        .filter(|ns| ns != crate::state::DEFAULT_STATE_NAMESPACE)
        .collect();
    namespaces
        .into_iter()
        .map(|ns| {
            Ok(FoundDevice {
                state: read_state(domain, &ns, listen)?,
                namespace: ns,
            })
        })
        .collect()
}

/// A best-effort configuration (it matches any writer) in `ns`.
fn listener(domain: u16, ns: &str) -> Result<CrtkConfig, CrtkError> {
    CrtkConfig::new(
        domain.into(),
        ns,
        ReliabilityKind::BestEffort,
        1,
        false,
        1.0,
    )
    .map_err(|e| CrtkError::Dds {
        what: "discovery".into(),
        detail: e.to_string(),
    })
}

fn read_state(domain: u16, ns: &str, listen: Duration) -> Result<Option<DeviceState>, CrtkError> {
    let mut node = RosNode::open(&listener(domain, ns)?, "vguide_devices_state")?;
    let reader = node.reader::<OperatingState>("operating_state")?;
    let end = Instant::now() + listen;
    while Instant::now() < end {
        if let Ok(Some((m, _))) = reader.take() {
            return Ok(link::state_of(&m, "operating_state").ok());
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn namespaces_come_from_operating_state_topics_only() {
        assert_eq!(
            namespace_of("rt/arm/operating_state").as_deref(),
            Some("/arm")
        );
        assert_eq!(
            namespace_of("/MTML/operating_state").as_deref(),
            Some("/MTML")
        );
        assert_eq!(namespace_of("rt/arm/measured_cp"), None);
        assert_eq!(namespace_of("rt/operating_state"), None);
    }
}
