//! The link thread: it owns the ROS 2 node of a [`CrtkDevice`](crate::CrtkDevice) or a
//! [`CrtkSlave`](crate::slave::CrtkSlave), takes every sample as it arrives and leaves the
//! newest in lock-free cells ([`Shared`]), and publishes each command the servo loop hands
//! it over a bounded channel: a force on `servo_cf`, or a position on `servo_cp`.
//!
//! What it sends on its own differs by command. A force: a zero wrench when the loop falls
//! silent holding a force, and a last one when the device is dropped. A position: a last
//! `servo_cp` at the arm's newest measured position when dropped (hold where it is, never
//! a jump), and nothing on silence, for a position-controlled arm holds its last set-point.

use std::sync::atomic::{AtomicBool, AtomicU8, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use ros2_client::{Publisher, Subscription};
use vguide_core::path::{Point, Vector};
use vguide_device::clock::{Clock, MonotonicClock};
use vguide_device::probe::VectorCell;
use vguide_device::slave::ArmCommand;

use crate::config::CrtkConfig;
use crate::error::CrtkError;
use crate::link::{self, DeviceState, LinkStats, SentStamps};
use crate::msg::{
    Header, OperatingState, Pose, PoseStamped, RosMessage, StringStamped, Time, TwistStamped,
    Wrench, WrenchStamped,
};
use crate::node::RosNode;

/// Most samples taken from one topic per wake (the rest wait for the next).
pub(crate) const DRAIN_LIMIT: usize = 64;
/// How long a zero wrench is given to leave before the node is torn down.
pub(crate) const FLUSH: Duration = Duration::from_millis(30);
/// Forces waiting for the link thread; a full queue is a recoverable write error.
pub(crate) const COMMAND_QUEUE: usize = 64;
/// The link thread polls the topics at least this often.
pub(crate) const POLL: Duration = Duration::from_micros(500);
/// When the servo loop has handed over no force for this long (it stalled), the link
/// thread publishes a zero wrench of its own: the device must not go on holding a force
/// computed for where it was.
pub const SILENCE: Duration = Duration::from_millis(10);
/// `received_ns` before the first sample.
pub(crate) const NEVER: u64 = u64::MAX;

/// The operating states, as stored in an atomic.
pub(crate) const STATES: [&str; 5] = ["not reported", "DISABLED", "ENABLED", "PAUSED", "FAULT"];
/// Any other state string.
pub(crate) const OTHER_STATE: u8 = 5;

/// What the link thread leaves for the servo loop: lock-free.
pub(crate) struct Shared {
    pub(crate) position: VectorCell,
    pub(crate) received_ns: AtomicU64,
    pub(crate) velocity: VectorCell,
    pub(crate) state: AtomicU8,
    pub(crate) homed: AtomicBool,
    pub(crate) rtt_ns: AtomicU64,
    pub(crate) stats: Mutex<LinkStats>,
}

impl Default for Shared {
    fn default() -> Self {
        Self {
            position: VectorCell::default(),
            received_ns: AtomicU64::new(NEVER),
            velocity: VectorCell::default(),
            state: AtomicU8::new(0),
            homed: AtomicBool::new(false),
            rtt_ns: AtomicU64::new(NEVER),
            stats: Mutex::new(LinkStats::default()),
        }
    }
}

impl Shared {
    /// The link's counts, locked (a panicked holder leaves them as they were).
    pub(crate) fn stats(&self) -> std::sync::MutexGuard<'_, LinkStats> {
        self.stats.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub(crate) fn store_state(&self, s: &DeviceState) {
        let code = STATES
            .iter()
            .skip(1)
            .position(|n| *n == s.state)
            .map_or(OTHER_STATE, |i| i as u8 + 1);
        self.homed.store(s.homed, Ordering::Release);
        self.state.store(code, Ordering::Release);
    }

    pub(crate) fn state(&self) -> Option<DeviceState> {
        let code = self.state.load(Ordering::Acquire);
        (code != 0).then(|| DeviceState {
            state: STATES
                .get(usize::from(code))
                .copied()
                .unwrap_or("unknown")
                .into(),
            homed: self.homed.load(Ordering::Acquire),
        })
    }

    pub(crate) fn position(&self) -> Option<(Point, Duration)> {
        let ns = self.received_ns.load(Ordering::Acquire);
        (ns != NEVER).then(|| (Point::from(self.position.load()), Duration::from_nanos(ns)))
    }
}

/// The command publisher.
pub(crate) enum Servo {
    Force(Publisher<WrenchStamped>),
    Position(Publisher<PoseStamped>),
}

/// The DDS side: the node and its topics, owned by the link thread once connected.
pub(crate) struct Link {
    pub(crate) node: RosNode,
    pub(crate) measured_cp: Subscription<PoseStamped>,
    pub(crate) measured_cv: Subscription<TwistStamped>,
    pub(crate) operating_state: Subscription<OperatingState>,
    pub(crate) setpoint_cf: Subscription<WrenchStamped>,
    pub(crate) servo: Servo,
    pub(crate) state_command: Publisher<StringStamped>,
    pub(crate) clock: MonotonicClock,
    pub(crate) frame_id: String,
    pub(crate) sent: SentStamps,
    pub(crate) shared: Arc<Shared>,
    pub(crate) topics: [String; 4],
}

/// Takes up to [`DRAIN_LIMIT`] samples, counting the undecodable ones, and calls `each`
/// with the rest.
fn drain<M: RosMessage>(
    sub: &Subscription<M>,
    stats: &mut LinkStats,
    topic: &str,
    mut each: impl FnMut(M, &mut LinkStats),
) {
    for _ in 0..DRAIN_LIMIT {
        match sub.take() {
            Ok(Some((m, _info))) => each(m, stats),
            Ok(None) => break,
            Err(e) => stats.reject((
                link::Rejection::Malformed,
                format!("{topic}: malformed sample: {e:?}"),
            )),
        }
    }
}

impl Link {
    pub(crate) fn open(config: &CrtkConfig, command: ArmCommand) -> Result<Self, CrtkError> {
        let mut node = RosNode::open(config, "vguide")?;
        let ns = config.namespace();
        let servo = match command {
            ArmCommand::Force => Servo::Force(node.writer("servo_cf")?),
            ArmCommand::Position => Servo::Position(node.writer("servo_cp")?),
        };
        Ok(Self {
            measured_cp: node.reader("measured_cp")?,
            measured_cv: node.reader("measured_cv")?,
            operating_state: node.reader("operating_state")?,
            setpoint_cf: node.reader("setpoint_cf")?,
            servo,
            state_command: node.writer("state_command")?,
            node,
            clock: MonotonicClock::default(),
            frame_id: String::new(),
            sent: SentStamps::default(),
            shared: Arc::new(Shared::default()),
            topics: [
                "measured_cp",
                "measured_cv",
                "operating_state",
                "setpoint_cf",
            ]
            .map(|t| format!("{ns}/{t}")),
        })
    }

    pub(crate) fn config(&self) -> &CrtkConfig {
        self.node.config()
    }

    /// Takes what has arrived on every topic and leaves it in the shared cells.
    pub(crate) fn poll(&mut self) {
        let now = self.clock.now();
        let shared = self.shared.clone();
        let mut stats = shared.stats();
        let [cp, cv, st, sp] = &self.topics;
        let mut newest = None;
        drain(
            &self.measured_cp,
            &mut stats,
            cp,
            |m, stats| match link::position_of(&m, cp) {
                Ok(p) => {
                    stats.accepted += 1;
                    newest = Some((p, m.header.frame_id));
                }
                Err(why) => stats.reject(why),
            },
        );
        if let Some((p, frame)) = newest {
            shared.position.store(&p.coords);
            shared
                .received_ns
                .store(now.as_nanos() as u64, Ordering::Release);
            if self.frame_id != frame {
                self.frame_id = frame;
            }
        }
        drain(
            &self.measured_cv,
            &mut stats,
            cv,
            |m, stats| match link::velocity_of(&m, cv) {
                Ok(v) => {
                    stats.accepted += 1;
                    shared.velocity.store(&v);
                }
                Err(why) => stats.reject(why),
            },
        );
        drain(
            &self.operating_state,
            &mut stats,
            st,
            |m, stats| match link::state_of(&m, st) {
                Ok(s) => {
                    stats.accepted += 1;
                    shared.store_state(&s);
                }
                Err(why) => stats.reject(why),
            },
        );
        let sent = &self.sent;
        drain(&self.setpoint_cf, &mut stats, sp, |m, stats| {
            if let Some(at) = sent.sent_at(m.header.stamp) {
                let rtt = now.saturating_sub(at).as_nanos() as u64;
                shared.rtt_ns.store(rtt, Ordering::Release);
                stats.echoes += 1;
            }
        });
    }

    /// Publishes a command: a force (N) on `servo_cf` or a position (m) on `servo_cp`.
    pub(crate) fn publish(&mut self, value: Vector) {
        let stamp = Time::now();
        self.sent.push(stamp, self.clock.now());
        let header = Header {
            stamp,
            frame_id: self.frame_id.clone(),
        };
        let ok = match &self.servo {
            Servo::Force(w) => w
                .publish(WrenchStamped {
                    header,
                    wrench: Wrench {
                        force: value.into(),
                        torque: Default::default(),
                    },
                })
                .is_ok(),
            Servo::Position(w) => w
                .publish(PoseStamped {
                    header,
                    pose: Pose {
                        position: value.into(),
                        ..Pose::default()
                    },
                })
                .is_ok(),
        };
        let mut stats = self.shared.stats();
        stats.commands += 1;
        stats.write_failures += u64::from(!ok);
    }

    /// The command that leaves the device safe: a zero wrench, or a hold at the newest
    /// measured position (none before the first).
    pub(crate) fn safe_command(&self) -> Option<Vector> {
        match self.servo {
            Servo::Force(_) => Some(Vector::zeros()),
            Servo::Position(_) => self.shared.position().map(|(p, _)| p.coords),
        }
    }

    fn publish_safe(&mut self) {
        if let Some(v) = self.safe_command() {
            self.publish(v);
        }
    }

    pub(crate) fn send_state_command(&mut self, command: &str) {
        let msg = StringStamped {
            header: Header::now(""),
            string: command.to_string(),
        };
        if self.state_command.publish(msg).is_err() {
            let mut stats = self.shared.stats();
            stats.write_failures += 1;
        }
    }

    /// Waits up to the connect timeout for `ready`, polling every millisecond.
    pub(crate) fn wait_for(&mut self, ready: impl Fn(&Shared) -> bool) -> bool {
        let deadline = self.clock.now() + self.config().connect_timeout();
        loop {
            self.poll();
            if ready(&self.shared) {
                return true;
            }
            if self.clock.now() >= deadline {
                return false;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    pub(crate) fn not_ready(&self, what: String) -> CrtkError {
        CrtkError::NotReady {
            what,
            timeout_s: self.config().connect_timeout().as_secs_f64(),
            domain: self.config().domain_id(),
        }
    }

    pub(crate) fn wait_until_enabled(&mut self) -> Result<(), CrtkError> {
        let ns = self.config().namespace().to_string();
        let require = self.config().require_homed();
        if !self.wait_for(|s| s.position().is_some() && s.state().is_some()) {
            let missing = match (self.shared.position(), self.shared.state()) {
                (None, None) => "measured_cp and operating_state",
                (None, Some(_)) => "measured_cp",
                _ => "operating_state",
            };
            return Err(self.not_ready(format!("no {missing} from {ns}")));
        }
        if let Some(s) = self.shared.state() {
            if s.state != "ENABLED" {
                self.send_state_command("enable");
            }
            if require && !s.homed {
                self.send_state_command("home");
            }
        }
        if !self.wait_for(|s| s.state().is_some_and(|s| s.allows_force(require))) {
            let state = self.shared.state().map_or("nothing".into(), |s| {
                format!("{} (homed: {})", s.state, s.homed)
            });
            let homed = if require { " and homed" } else { "" };
            return Err(self.not_ready(format!(
                "{ns} did not become ENABLED{homed} after state_command enable (it reports {state})"
            )));
        }
        self.publish_safe();
        Ok(())
    }

    /// Starts the link thread under `name`: the sender for the servo loop's commands
    /// (bounded at [`COMMAND_QUEUE`]) and the thread's handle.
    pub(crate) fn spawn(
        self,
        name: &str,
    ) -> Result<
        (
            std::sync::mpsc::SyncSender<Vector>,
            std::thread::JoinHandle<()>,
        ),
        CrtkError,
    > {
        let (tx, rx) = std::sync::mpsc::sync_channel(COMMAND_QUEUE);
        let thread = std::thread::Builder::new()
            .name(name.into())
            .spawn(move || self.run(rx))
            .map_err(|e| CrtkError::Dds {
                what: format!("starting the link thread {name}"),
                detail: e.to_string(),
            })?;
        Ok((tx, thread))
    }

    /// The link thread: publishes each command handed over, polls the topics between, and
    /// ends with the safe command when the device is dropped.
    pub(crate) fn run(mut self, commands: Receiver<Vector>) {
        let mut last_command = self.clock.now();
        // Silence matters only while a non-zero force is held.
        let mut silenced = true;
        let forces = matches!(self.servo, Servo::Force(_));
        loop {
            match commands.recv_timeout(POLL) {
                Ok(value) => {
                    self.publish(value);
                    last_command = self.clock.now();
                    silenced = !forces || value == Vector::zeros();
                }
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
            if !silenced && self.clock.now().saturating_sub(last_command) > SILENCE {
                self.publish(Vector::zeros());
                self.shared.stats().silences += 1;
                silenced = true;
            }
            self.poll();
        }
        self.publish_safe();
        std::thread::sleep(FLUSH);
    }
}
