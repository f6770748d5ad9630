//! A session's state on ROS 2, so rviz, Foxglove (through its ROS 2 bridge) or any node can
//! watch it: under a namespace (default `/vguide`),
//!
//! | topic | type | what |
//! |---|---|---|
//! | `proxy` | `geometry_msgs/PoseStamped` | the proxy, m |
//! | `master` | `geometry_msgs/PoseStamped` | the device's tool point, m |
//! | `fixture_cf` | `geometry_msgs/WrenchStamped` | the force sent to the device, N |
//! | `s` | `std_msgs/Float64` | the tracked arclength, m |
//! | `v_d` | `std_msgs/Float64` | the desired speed at `s`, m/s |
//! | `path` | `nav_msgs/Path` | the guide's vertices, once a second |
//! | `operating_state` | `crtk_msgs/OperatingState` | ENABLED while guiding, FAULT once a fault latched, DISABLED at the end |

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use ros2_client::Publisher;
use vguide_core::path::Point;
use vguide_device::record::TickRecord;
use vguide_device::snapshot::Snapshot;

use crate::config::CrtkConfig;
use crate::error::CrtkError;
use crate::msg::{Float64, Header, OperatingState, PathMsg, Pose, PoseStamped, WrenchStamped};
use crate::node::RosNode;

/// The namespace vguide's state goes under by default.
pub const DEFAULT_STATE_NAMESPACE: &str = "/vguide";
/// Publishing rate, Hz.
pub const STATE_RATE_HZ: f64 = 100.0;

struct Topics {
    proxy: Publisher<PoseStamped>,
    master: Publisher<PoseStamped>,
    force: Publisher<WrenchStamped>,
    s: Publisher<Float64>,
    v_d: Publisher<Float64>,
    path: Publisher<PathMsg>,
    state: Publisher<OperatingState>,
}

fn pose(p: Point, frame: &str) -> PoseStamped {
    PoseStamped {
        header: Header::now(frame),
        pose: Pose {
            position: p.into(),
            ..Pose::default()
        },
    }
}

impl Topics {
    fn open(node: &mut RosNode) -> Result<Self, CrtkError> {
        Ok(Self {
            proxy: node.writer("proxy")?,
            master: node.writer("master")?,
            force: node.writer("fixture_cf")?,
            s: node.writer("s")?,
            v_d: node.writer("v_d")?,
            path: node.writer("path")?,
            state: node.writer("operating_state")?,
        })
    }

    fn tick(&self, r: &TickRecord, frame: &str) {
        let _ = self.proxy.publish(pose(r.xp, frame));
        let _ = self.master.publish(pose(r.xm, frame));
        let _ = self.force.publish(WrenchStamped::force(r.fcm, frame));
        let _ = self.s.publish(Float64 { data: r.s });
        let _ = self.v_d.publish(Float64 { data: r.v_d });
    }

    fn state(&self, state: &str, frame: &str) {
        let _ = self.state.publish(OperatingState::now(state, frame));
    }

    fn path(&self, vertices: &[Point], frame: &str) {
        let _ = self.path.publish(PathMsg {
            header: Header::now(frame),
            poses: vertices.iter().map(|p| pose(*p, frame)).collect(),
        });
    }
}

/// A running state publisher.
pub struct StatePublisher {
    done: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl StatePublisher {
    /// Publishes the newest tick of `snapshot` at [`STATE_RATE_HZ`] until
    /// [`finish`](Self::finish); `path` is the guide's vertices in the device frame.
    pub fn start(
        config: &CrtkConfig,
        snapshot: Arc<Snapshot>,
        path: Vec<Point>,
        frame: &str,
    ) -> Result<Self, CrtkError> {
        let mut node = RosNode::open(config, "vguide_state")?;
        let topics = Topics::open(&mut node)?;
        let done = Arc::new(AtomicBool::new(false));
        let flag = done.clone();
        let frame = frame.to_string();
        let thread = std::thread::Builder::new()
            .name("vguide-ros-state".into())
            .spawn(move || run(node, topics, snapshot, path, &frame, &flag))
            .map_err(|e| CrtkError::Dds {
                what: "starting the state publisher".into(),
                detail: e.to_string(),
            })?;
        Ok(Self {
            done,
            thread: Some(thread),
        })
    }

    /// Publishes DISABLED and stops.
    pub fn finish(mut self) {
        self.stop();
    }

    fn stop(&mut self) {
        self.done.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for StatePublisher {
    fn drop(&mut self) {
        self.stop();
    }
}

fn run(
    _node: RosNode,
    topics: Topics,
    snapshot: Arc<Snapshot>,
    path: Vec<Point>,
    frame: &str,
    done: &AtomicBool,
) {
    let period = Duration::from_secs_f64(1.0 / STATE_RATE_HZ);
    let mut last_path: Option<Instant> = None;
    let mut seen = u64::MAX;
    while !done.load(Ordering::SeqCst) {
        if last_path.is_none_or(|t| t.elapsed() >= Duration::from_secs(1)) {
            topics.path(&path, frame);
            last_path = Some(Instant::now());
        }
        if let Some((record, n)) = snapshot.read() {
            if n != seen {
                topics.tick(&record, frame);
                topics.state(if record.fault { "FAULT" } else { "ENABLED" }, frame);
                seen = n;
            }
        }
        std::thread::sleep(period);
    }
    topics.state("DISABLED", frame);
    std::thread::sleep(Duration::from_millis(30));
}
