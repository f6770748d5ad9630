//! ROS 2 and CRTK for vguide, in pure Rust over DDS (`ros2-client` over RustDDS): nothing
//! of ROS needs to be installed.
//!
//! - [`device::CrtkDevice`]: a CRTK device (a dVRK MTM, sawSensablePhantom's Omni) as a
//!   vguide [`HapticDevice`](vguide_device::device::HapticDevice).
//! - [`slave::CrtkSlave`]: a CRTK arm (a dVRK PSM) as the slave of teleoperation through
//!   the proxy, on `servo_cp` or `servo_cf`, within limits of its own.
//! - [`peer`]: any vguide device served as a CRTK device (`vguide crtk-sim`).
//! - [`discover`]: the CRTK devices on a domain (`vguide devices`).
//! - [`state`]: a session's state published as standard messages, for rviz or Foxglove.
//! - [`msg`]: the ROS 2 message types, CDR-encoded as ROS 2 encodes them.

pub mod config;
pub mod device;
pub mod discover;
pub mod error;
pub mod link;
mod link_thread;
pub mod msg;
pub mod node;
pub mod peer;
pub mod slave;
pub mod state;

pub use config::{CrtkConfig, ReliabilityKind};
pub use device::CrtkDevice;
pub use error::CrtkError;
