//! The ROS 2 messages vguide exchanges, as serde types whose CDR encoding is the ROS 2
//! wire format: the field order and types of the `.msg` definitions, and the DDS type names
//! ROS 2 gives them (`geometry_msgs::msg::dds_::PoseStamped_`). Lengths, positions and
//! velocities are SI, as CRTK defines them.

use std::time::{Duration, SystemTime, UNIX_EPOCH};

use ros2_client::{Message, MessageTypeName};
use serde::{Deserialize, Serialize};
use vguide_core::path::{Point, Vector};

/// A message with its ROS 2 package and type name.
pub trait RosMessage: Message + Clone + Send + 'static {
    /// The ROS 2 package (`geometry_msgs`).
    const PACKAGE: &'static str;
    /// The ROS 2 type (`PoseStamped`).
    const NAME: &'static str;

    /// The type name for a topic.
    fn type_name() -> MessageTypeName {
        MessageTypeName::new(Self::PACKAGE, Self::NAME)
    }

    /// The DDS type name on the wire: `pkg::msg::dds_::Name_`.
    fn dds_type_name() -> String {
        format!("{}::msg::dds_::{}_", Self::PACKAGE, Self::NAME)
    }
}

macro_rules! ros_message {
    ($ty:ty, $pkg:literal, $name:literal) => {
        impl Message for $ty {}
        impl RosMessage for $ty {
            const PACKAGE: &'static str = $pkg;
            const NAME: &'static str = $name;
        }
    };
}

/// `builtin_interfaces/Time`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds, 0 to 1e9 - 1.
    pub nanosec: u32,
}

impl Time {
    /// The system clock now (ROS time).
    pub fn now() -> Self {
        Self::from_unix(
            SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .unwrap_or_default(),
        )
    }

    /// A time since the Unix epoch (seconds past 2038 saturate).
    pub fn from_unix(d: Duration) -> Self {
        Self {
            sec: i32::try_from(d.as_secs()).unwrap_or(i32::MAX),
            nanosec: d.subsec_nanos(),
        }
    }

    /// Seconds since the Unix epoch.
    pub fn as_secs_f64(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }
}

/// `std_msgs/Header`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// When the data was taken.
    pub stamp: Time,
    /// The frame the data are in.
    pub frame_id: String,
}

impl Header {
    /// A header stamped now.
    pub fn now(frame_id: &str) -> Self {
        Self {
            stamp: Time::now(),
            frame_id: frame_id.to_string(),
        }
    }
}

/// `geometry_msgs/Point` and `Vector3` (the same three float64).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

impl Vector3 {
    /// As a vector.
    pub fn to_vector(self) -> Vector {
        Vector::new(self.x, self.y, self.z)
    }
    /// As a point.
    pub fn to_point(self) -> Point {
        Point::new(self.x, self.y, self.z)
    }
}

impl From<Vector> for Vector3 {
    fn from(v: Vector) -> Self {
        Self {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

impl From<Point> for Vector3 {
    fn from(p: Point) -> Self {
        p.coords.into()
    }
}

/// `geometry_msgs/Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Default for Quaternion {
    /// The identity rotation.
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// `geometry_msgs/Pose`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position, m.
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

/// `geometry_msgs/PoseStamped`: `measured_cp`, and the proxy vguide publishes.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    /// Header.
    pub header: Header,
    /// Pose.
    pub pose: Pose,
}
ros_message!(PoseStamped, "geometry_msgs", "PoseStamped");

/// `geometry_msgs/Twist`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    /// m/s.
    pub linear: Vector3,
    /// rad/s.
    pub angular: Vector3,
}

/// `geometry_msgs/TwistStamped`: `measured_cv`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TwistStamped {
    /// Header.
    pub header: Header,
    /// Twist.
    pub twist: Twist,
}
ros_message!(TwistStamped, "geometry_msgs", "TwistStamped");

/// `geometry_msgs/Wrench`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Wrench {
    /// N.
    pub force: Vector3,
    /// N m.
    pub torque: Vector3,
}

/// `geometry_msgs/WrenchStamped`: `servo_cf`, `setpoint_cf`, the fixture force.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct WrenchStamped {
    /// Header.
    pub header: Header,
    /// Wrench.
    pub wrench: Wrench,
}
ros_message!(WrenchStamped, "geometry_msgs", "WrenchStamped");

impl WrenchStamped {
    /// A pure force, N, stamped now.
    pub fn force(force_n: Vector, frame_id: &str) -> Self {
        Self {
            header: Header::now(frame_id),
            wrench: Wrench {
                force: force_n.into(),
                torque: Vector3::default(),
            },
        }
    }
}

/// `crtk_msgs/OperatingState`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct OperatingState {
    /// Header.
    pub header: Header,
    /// `DISABLED`, `ENABLED`, `PAUSED` or `FAULT`.
    pub state: String,
    /// Homed (devices that need no homing report true).
    pub is_homed: bool,
    /// Busy with a state change.
    pub is_busy: bool,
}
ros_message!(OperatingState, "crtk_msgs", "OperatingState");

impl OperatingState {
    /// A state stamped now, homed and not busy (what vguide and `crtk-sim` report).
    pub fn now(state: &str, frame_id: &str) -> Self {
        Self {
            header: Header::now(frame_id),
            state: state.to_string(),
            is_homed: true,
            is_busy: false,
        }
    }
}

/// `crtk_msgs/StringStamped`: `state_command` (`enable`, `disable`, `home`, `pause`,
/// `resume`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StringStamped {
    /// Header.
    pub header: Header,
    /// The text.
    pub string: String,
}
ros_message!(StringStamped, "crtk_msgs", "StringStamped");

/// `std_msgs/Float64`: the tracked arclength `s` and the desired speed `v_d`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Float64 {
    /// The value.
    pub data: f64,
}
ros_message!(Float64, "std_msgs", "Float64");

/// `nav_msgs/Path`: the guide, for rviz.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PathMsg {
    /// Header.
    pub header: Header,
    /// The vertices.
    pub poses: Vec<PoseStamped>,
}
ros_message!(PathMsg, "nav_msgs", "Path");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dds_type_names_follow_ros2() {
        assert_eq!(
            PoseStamped::dds_type_name(),
            "geometry_msgs::msg::dds_::PoseStamped_"
        );
        assert_eq!(
            OperatingState::dds_type_name(),
            "crtk_msgs::msg::dds_::OperatingState_"
        );
    }

    #[test]
    fn time_round_trips_through_seconds() {
        let t = Time::from_unix(Duration::new(1_700_000_000, 250_000_000));
        assert_eq!(t.sec, 1_700_000_000);
        assert_eq!(t.nanosec, 250_000_000);
        assert!((t.as_secs_f64() - 1_700_000_000.25).abs() < 1e-6);
    }
}
