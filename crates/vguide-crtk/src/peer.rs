//! A vguide device served as a CRTK device, as sawSensablePhantom serves an Omni: it
//! publishes `measured_cp` and `measured_cv` at the configured rate, applies the newest
//! `servo_cf` (held until the next one, as a real device holds it), echoes each applied
//! command on `setpoint_cf` with the command's own stamp, reports `operating_state`, and
//! takes `state_command` (`enable`, `disable`, `home`, `pause`, `resume`). `vguide
//! crtk-sim` serves the simulated device this way.
//!
//! With [`PeerOptions::position_commands`] it also takes `servo_cp`, as a
//! position-controlled arm (a dVRK PSM) does: the newest
//! set-point is held and followed by a PD law of the served device's own,
//! `f = k (x_cp − x) − b v`, with the state read on the tick before. The newest command
//! decides the mode: a `servo_cf` after a `servo_cp` goes back to holding a force.
//!
//! The device is made by a factory on each `enable`, so a simulated hand starts its script
//! when guidance starts.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use ros2_client::Publisher;
use vguide_core::path::{Point, Vector};
use vguide_device::clock::{Clock, MonotonicClock};
use vguide_device::device::HapticDevice;

use crate::config::CrtkConfig;
use crate::error::CrtkError;
use crate::msg::{
    Header, OperatingState, Pose, PoseStamped, Twist, TwistStamped, Vector3, WrenchStamped,
};
use crate::node::RosNode;

/// How a device is served.
#[derive(Debug, Clone, PartialEq)]
pub struct PeerOptions {
    /// `measured_cp`/`measured_cv` rate, Hz (sawSensablePhantom: 500).
    pub publish_hz: f64,
    /// The device's own loop rate, Hz (reads, applied forces).
    pub device_hz: f64,
    /// Serve this long, then stop (`None`: until stopped).
    pub duration: Option<Duration>,
    /// `frame_id` of the published samples.
    pub frame_id: String,
    /// `operating_state` is republished at this interval as well as on every change.
    pub state_interval: Duration,
    /// Take `servo_cp` set-points too (serve as a position-controlled arm). Off by
    /// default: the extra reader was measured to raise the `servo_cf` round trip's p99
    /// from about 1 ms to 6 to 10 ms on this 2-core VM.
    pub position_commands: bool,
    /// The PD law that follows `servo_cp`: stiffness, N/m.
    pub position_stiffness: f64,
    /// Its damping, N·s/m.
    pub position_damping: f64,
}

impl Default for PeerOptions {
    fn default() -> Self {
        Self {
            publish_hz: 500.0,
            device_hz: 1000.0,
            duration: None,
            frame_id: "base".into(),
            state_interval: Duration::from_millis(100),
            position_commands: false,
            // Critically damped on the simulated device's 0.06 kg: 58 rad/s.
            position_stiffness: 200.0,
            position_damping: 7.0,
        }
    }
}

/// What serving did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PeerReport {
    /// Device loop ticks.
    pub ticks: u64,
    /// `measured_cp` samples published.
    pub published: u64,
    /// `servo_cf` messages received.
    pub commands: u64,
    /// `servo_cf` messages refused (non-finite).
    pub refused: u64,
    /// `servo_cp` messages received.
    pub position_commands: u64,
    /// `servo_cp` messages refused (non-finite).
    pub position_refused: u64,
    /// Largest force applied, N.
    pub max_force_n: f64,
    /// The command held when serving ended, N: zero when the client ended cleanly.
    pub held_force_n: Vector,
    /// The `servo_cp` set-point followed when serving ended, m, if the newest command was
    /// one: where the client left the arm to hold.
    pub held_target: Option<Point>,
    /// Times the device was enabled.
    pub enables: u64,
    /// The most any tick started after its scheduled time, µs: a stall of this process.
    /// Ticks missed in a stall run back to back afterwards, so the device's motion is not
    /// the real-time one while it lasts.
    pub max_lateness_us: f64,
}

struct Topics {
    cp: Publisher<PoseStamped>,
    cv: Publisher<TwistStamped>,
    state: Publisher<OperatingState>,
    setpoint: Publisher<WrenchStamped>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Disabled,
    Enabled,
    Paused,
}

impl Mode {
    fn name(self) -> &'static str {
        match self {
            Self::Disabled => "DISABLED",
            Self::Enabled => "ENABLED",
            Self::Paused => "PAUSED",
        }
    }
}

struct Served<D, F> {
    make: F,
    device: Option<D>,
    rest: Point,
    mode: Mode,
    held: Vector,
    /// The `servo_cp` set-point followed, if the newest command was one.
    target: Option<Point>,
    /// The state read on the last tick.
    last: (Point, Vector),
    gains: (f64, f64),
    report: PeerReport,
    state_changed: bool,
}

impl<D: HapticDevice, F: FnMut() -> D> Served<D, F> {
    fn command(&mut self, text: &str) {
        match (text, self.mode) {
            ("enable", Mode::Disabled) => {
                let mut d = (self.make)();
                if d.enable().is_ok() {
                    // A fresh device: nothing held, nothing to follow yet.
                    let at = d.read().map_or(self.rest, |s| s.position);
                    self.last = (at, Vector::zeros());
                    (self.held, self.target) = (Vector::zeros(), None);
                    self.device = Some(d);
                    self.mode = Mode::Enabled;
                    self.report.enables += 1;
                }
            }
            ("disable", _) => {
                if let Some(d) = self.device.as_mut() {
                    let _ = d.disable();
                    self.rest = d.read().map_or(self.rest, |s| s.position);
                }
                self.device = None;
                self.mode = Mode::Disabled;
            }
            ("pause", Mode::Enabled) => self.mode = Mode::Paused,
            ("resume", Mode::Paused) => self.mode = Mode::Enabled,
            _ => return,
        }
        self.state_changed = true;
    }

    fn apply(&mut self, force: Vector) {
        if !force.iter().all(|c| c.is_finite()) {
            self.report.refused += 1;
            return;
        }
        self.report.commands += 1;
        self.held = force;
        self.target = None;
    }

    fn follow(&mut self, target: Point) {
        if !target.iter().all(|c| c.is_finite()) {
            self.report.position_refused += 1;
            return;
        }
        self.report.position_commands += 1;
        self.target = Some(target);
    }

    /// The force to apply while enabled: the held one, or the PD law toward the set-point.
    fn force(&self) -> Vector {
        let (x, v) = self.last;
        let (k, b) = self.gains;
        self.target
            .map_or(self.held, |target| (target - x) * k - v * b)
    }

    /// Reads the device (stepping a simulated one), with the held force applied while
    /// enabled.
    fn step(&mut self) -> (Point, Vector) {
        let force = if self.mode == Mode::Enabled {
            self.force()
        } else {
            Vector::zeros()
        };
        self.last = match self.device.as_mut() {
            Some(d) => {
                let _ = d.command_force(force);
                self.report.max_force_n = self.report.max_force_n.max(force.norm());
                match d.read() {
                    Ok(s) => (s.position, s.velocity.unwrap_or_else(Vector::zeros)),
                    Err(_) => (self.rest, Vector::zeros()),
                }
            }
            None => (self.rest, Vector::zeros()),
        };
        self.last
    }
}

fn publish_state(topics: &Topics, mode: Mode, frame: &str) {
    let _ = topics
        .state
        .publish(OperatingState::now(mode.name(), frame));
}

fn open_topics(node: &mut RosNode) -> Result<Topics, CrtkError> {
    Ok(Topics {
        cp: node.writer("measured_cp")?,
        cv: node.writer("measured_cv")?,
        state: node.writer("operating_state")?,
        setpoint: node.writer("setpoint_cf")?,
    })
}

/// Serves devices made by `make` until `stop` is set or the duration has passed. The
/// device starts DISABLED; each `enable` makes a fresh one.
pub fn serve<D: HapticDevice, F: FnMut() -> D>(
    config: &CrtkConfig,
    options: &PeerOptions,
    make: F,
    stop: &AtomicBool,
) -> Result<PeerReport, CrtkError> {
    let mut node = RosNode::open(config, "vguide_crtk_sim")?;
    let topics = open_topics(&mut node)?;
    let servo_cf = node.reader::<WrenchStamped>("servo_cf")?;
    let servo_cp = match options.position_commands {
        true => Some(node.reader::<PoseStamped>("servo_cp")?),
        false => None,
    };
    let state_command = node.reader::<crate::msg::StringStamped>("state_command")?;
    let mut make = make;
    let rest = make().read().map_or(Point::origin(), |s| s.position);
    let mut served = Served {
        make,
        device: None,
        rest,
        mode: Mode::Disabled,
        held: Vector::zeros(),
        target: None,
        last: (rest, Vector::zeros()),
        gains: (options.position_stiffness, options.position_damping),
        report: PeerReport::default(),
        state_changed: true,
    };
    let clock = MonotonicClock {
        spin: Duration::from_micros(50),
    };
    let period = Duration::from_secs_f64(1.0 / options.device_hz);
    let every = (options.device_hz / options.publish_hz).round().max(1.0) as u64;
    let start = clock.now();
    let (mut next, mut last_state) = (start, start);
    let frame = options.frame_id.as_str();
    while !stop.load(Ordering::SeqCst) && options.duration.is_none_or(|d| next - start < d) {
        while let Ok(Some((m, _))) = state_command.take() {
            served.command(m.string.trim());
        }
        while let Ok(Some((m, _))) = servo_cf.take() {
            served.apply(m.wrench.force.to_vector());
            if served.mode == Mode::Enabled {
                let _ = topics.setpoint.publish(m);
            }
        }
        while let Some(Ok(Some((m, _)))) = servo_cp.as_ref().map(|r| r.take()) {
            served.follow(m.pose.position.to_point());
        }
        let (p, v) = served.step();
        if served.report.ticks % every == 0 {
            let header = Header::now(frame);
            let pose = Pose {
                position: p.into(),
                ..Pose::default()
            };
            let twist = Twist {
                linear: v.into(),
                angular: Vector3::default(),
            };
            let _ = topics.cp.publish(PoseStamped {
                header: header.clone(),
                pose,
            });
            let _ = topics.cv.publish(TwistStamped { header, twist });
            served.report.published += 1;
        }
        if served.state_changed || next - last_state >= options.state_interval {
            publish_state(&topics, served.mode, frame);
            served.state_changed = false;
            last_state = next;
        }
        served.report.ticks += 1;
        next += period;
        clock.sleep_until(next);
        let late = clock.now().saturating_sub(next).as_secs_f64() * 1e6;
        served.report.max_lateness_us = served.report.max_lateness_us.max(late);
    }
    if let Some(d) = served.device.as_mut() {
        let _ = d.disable();
    }
    publish_state(&topics, Mode::Disabled, frame);
    std::thread::sleep(Duration::from_millis(30));
    served.report.held_force_n = served.held;
    served.report.held_target = served.target;
    Ok(served.report)
}
