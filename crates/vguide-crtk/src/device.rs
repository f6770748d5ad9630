//! The CRTK device backend: a [`HapticDevice`] over ROS 2.
//!
//! DDS never runs on the servo thread. A link thread owns the node: it takes every
//! `measured_cp`, `measured_cv`, `operating_state` and `setpoint_cf` sample as it
//! arrives, and publishes each force the servo loop hands it on `servo_cf`. The two meet
//! in atomics and a bounded channel, so a read or a command costs the servo loop a few
//! loads and a non-blocking send, whatever DDS is doing (discovery of a new participant
//! has been seen to hold RustDDS for 150 ms).
//!
//! vguide's clock drives the loop and each tick uses the newest sample, stamped with the
//! time it arrived on vguide's clock: the supervisor's watchdog faults when samples stop.
//! Force is allowed only while `operating_state` says ENABLED (and homed, unless the
//! config says otherwise). A zero wrench goes out on disable and on drop, for a CRTK
//! device may hold the last command it got.

use std::sync::atomic::{AtomicBool, AtomicU8, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use ros2_client::{Publisher, Subscription};
use vguide_core::path::{Point, Vector};
use vguide_device::clock::{Clock, MonotonicClock};
use vguide_device::device::{Capabilities, DeviceSample, HapticDevice, Workspace};
use vguide_device::probe::VectorCell;

use crate::config::CrtkConfig;
use crate::error::CrtkError;
use crate::link::{self, DeviceState, LinkStats, SentStamps};
use crate::msg::{
    Header, OperatingState, PoseStamped, RosMessage, StringStamped, Time, TwistStamped, Wrench,
    WrenchStamped,
};
use crate::node::RosNode;

/// Most samples taken from one topic per wake (the rest wait for the next).
const DRAIN_LIMIT: usize = 64;
/// How long a zero wrench is given to leave before the node is torn down.
const FLUSH: Duration = Duration::from_millis(30);
/// Forces waiting for the link thread; a full queue is a recoverable write error.
const COMMAND_QUEUE: usize = 64;
/// The link thread polls the topics at least this often.
const POLL: Duration = Duration::from_micros(500);
/// When the servo loop has handed over no force for this long (it stalled), the link
/// thread publishes a zero wrench of its own: the device must not go on holding a force
/// computed for where it was.
pub const SILENCE: Duration = Duration::from_millis(10);
/// `received_ns` before the first sample.
const NEVER: u64 = u64::MAX;

/// The operating states, as stored in an atomic.
const STATES: [&str; 5] = ["not reported", "DISABLED", "ENABLED", "PAUSED", "FAULT"];
/// Any other state string.
const OTHER_STATE: u8 = 5;

/// What the link thread leaves for the servo loop: lock-free.
struct Shared {
    position: VectorCell,
    received_ns: AtomicU64,
    velocity: VectorCell,
    state: AtomicU8,
    homed: AtomicBool,
    rtt_ns: AtomicU64,
    stats: Mutex<LinkStats>,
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
    fn store_state(&self, s: &DeviceState) {
        let code = STATES
            .iter()
            .skip(1)
            .position(|n| *n == s.state)
            .map_or(OTHER_STATE, |i| i as u8 + 1);
        self.homed.store(s.homed, Ordering::Release);
        self.state.store(code, Ordering::Release);
    }

    fn state(&self) -> Option<DeviceState> {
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

    fn position(&self) -> Option<(Point, Duration)> {
        let ns = self.received_ns.load(Ordering::Acquire);
        (ns != NEVER).then(|| (Point::from(self.position.load()), Duration::from_nanos(ns)))
    }
}

/// The DDS side: the node and its topics, owned by the link thread once connected.
struct Link {
    node: RosNode,
    measured_cp: Subscription<PoseStamped>,
    measured_cv: Subscription<TwistStamped>,
    operating_state: Subscription<OperatingState>,
    setpoint_cf: Subscription<WrenchStamped>,
    servo_cf: Publisher<WrenchStamped>,
    state_command: Publisher<StringStamped>,
    clock: MonotonicClock,
    frame_id: String,
    sent: SentStamps,
    shared: Arc<Shared>,
    topics: [String; 4],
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
    fn open(config: &CrtkConfig) -> Result<Self, CrtkError> {
        let mut node = RosNode::open(config, "vguide")?;
        let ns = config.namespace();
        Ok(Self {
            measured_cp: node.reader("measured_cp")?,
            measured_cv: node.reader("measured_cv")?,
            operating_state: node.reader("operating_state")?,
            setpoint_cf: node.reader("setpoint_cf")?,
            servo_cf: node.writer("servo_cf")?,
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

    fn config(&self) -> &CrtkConfig {
        self.node.config()
    }

    /// Takes what has arrived on every topic and leaves it in the shared cells.
    fn poll(&mut self) {
        let now = self.clock.now();
        let shared = self.shared.clone();
        let mut stats = shared.stats.lock().unwrap_or_else(|e| e.into_inner());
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

    fn publish_force(&mut self, force_n: Vector) {
        let stamp = Time::now();
        self.sent.push(stamp, self.clock.now());
        let msg = WrenchStamped {
            header: Header {
                stamp,
                frame_id: self.frame_id.clone(),
            },
            wrench: Wrench {
                force: force_n.into(),
                torque: Default::default(),
            },
        };
        let ok = self.servo_cf.publish(msg).is_ok();
        let mut stats = self.shared.stats.lock().unwrap_or_else(|e| e.into_inner());
        stats.commands += 1;
        stats.write_failures += u64::from(!ok);
    }

    fn send_state_command(&mut self, command: &str) {
        let msg = StringStamped {
            header: Header::now(""),
            string: command.to_string(),
        };
        if self.state_command.publish(msg).is_err() {
            let mut stats = self.shared.stats.lock().unwrap_or_else(|e| e.into_inner());
            stats.write_failures += 1;
        }
    }

    /// Waits up to the connect timeout for `ready`, polling every millisecond.
    fn wait_for(&mut self, ready: impl Fn(&Shared) -> bool) -> bool {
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

    fn not_ready(&self, what: String) -> CrtkError {
        CrtkError::NotReady {
            what,
            timeout_s: self.config().connect_timeout().as_secs_f64(),
            domain: self.config().domain_id(),
        }
    }

    fn wait_until_enabled(&mut self) -> Result<(), CrtkError> {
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
        self.publish_force(Vector::zeros());
        Ok(())
    }

    /// The link thread: publishes each force handed over, polls the topics between, and
    /// ends with a zero wrench when the device is dropped.
    fn run(mut self, commands: Receiver<Vector>) {
        let mut last_command = self.clock.now();
        // Nothing to do about silence while the last force sent was zero.
        let mut silenced = true;
        loop {
            match commands.recv_timeout(POLL) {
                Ok(force) => {
                    self.publish_force(force);
                    last_command = self.clock.now();
                    silenced = force == Vector::zeros();
                }
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
            if !silenced && self.clock.now().saturating_sub(last_command) > SILENCE {
                self.publish_force(Vector::zeros());
                self.shared
                    .stats
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .silences += 1;
                silenced = true;
            }
            self.poll();
        }
        self.publish_force(Vector::zeros());
        std::thread::sleep(FLUSH);
    }
}

/// A CRTK device.
pub struct CrtkDevice {
    config: CrtkConfig,
    shared: Arc<Shared>,
    commands: Option<SyncSender<Vector>>,
    thread: Option<JoinHandle<()>>,
}

impl CrtkDevice {
    /// Joins the configured domain, waits (up to the connect timeout) for the device's
    /// first samples and state, asks it to enable (and home) where it is not, waits until
    /// it reports that it is, and starts the link thread. Nothing but a zero wrench is
    /// commanded.
    pub fn connect(config: &CrtkConfig) -> Result<Self, CrtkError> {
        let mut link = Link::open(config)?;
        link.wait_until_enabled()?;
        let shared = link.shared.clone();
        let (tx, rx) = std::sync::mpsc::sync_channel(COMMAND_QUEUE);
        let thread = std::thread::Builder::new()
            .name("vguide-crtk-link".into())
            .spawn(move || link.run(rx))
            .map_err(|e| CrtkError::Dds {
                what: "starting the link thread".into(),
                detail: e.to_string(),
            })?;
        Ok(Self {
            config: config.clone(),
            shared,
            commands: Some(tx),
            thread: Some(thread),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &CrtkConfig {
        &self.config
    }

    /// Counts over the link's life so far.
    pub fn stats(&self) -> LinkStats {
        self.shared
            .stats
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    /// The device's last reported state.
    pub fn state(&self) -> Option<DeviceState> {
        self.shared.state()
    }

    fn not_enabled(&self) -> Option<CrtkError> {
        let require = self.config.require_homed();
        let code = self.shared.state.load(Ordering::Acquire);
        let homed = self.shared.homed.load(Ordering::Acquire);
        if code == 2 && (homed || !require) {
            return None;
        }
        let state = STATES.get(usize::from(code)).copied().unwrap_or("unknown");
        Some(CrtkError::NotEnabled {
            namespace: self.config.namespace().to_string(),
            state: state.to_string(),
            homed,
        })
    }

    fn send(&mut self, force_n: Vector) -> Result<(), CrtkError> {
        let Some(tx) = self.commands.as_ref() else {
            return Err(CrtkError::Write("the link thread has ended".into()));
        };
        match tx.try_send(force_n) {
            Ok(()) => Ok(()),
            Err(TrySendError::Full(_)) => Err(CrtkError::Write(format!(
                "{COMMAND_QUEUE} commands are waiting for DDS; this one was dropped"
            ))),
            Err(TrySendError::Disconnected(_)) => {
                Err(CrtkError::Write("the link thread has ended".into()))
            }
        }
    }
}

impl HapticDevice for CrtkDevice {
    type Error = CrtkError;

    fn capabilities(&self) -> Capabilities {
        let inf = f64::INFINITY;
        Capabilities {
            model: format!("CRTK device at {}", self.config.namespace()),
            nominal_max_force_n: f64::NAN,
            continuous_max_force_n: f64::NAN,
            workspace: Workspace {
                min: Point::new(-inf, -inf, -inf),
                max: Point::new(inf, inf, inf),
            },
            nominal_rate_hz: f64::NAN,
        }
    }

    /// Checks that the device still reports a state that allows force.
    fn enable(&mut self) -> Result<(), CrtkError> {
        if let Some(e) = self.not_enabled() {
            return Err(e);
        }
        self.send(Vector::zeros())
    }

    /// Publishes a zero wrench. The device's own state is left as it is.
    fn disable(&mut self) -> Result<(), CrtkError> {
        self.send(Vector::zeros())
    }

    fn read(&mut self) -> Result<DeviceSample, CrtkError> {
        if let Some(e) = self.not_enabled() {
            return Err(e);
        }
        let Some((position, timestamp)) = self.shared.position() else {
            return Err(CrtkError::NotReady {
                what: "no measured_cp".into(),
                timeout_s: 0.0,
                domain: self.config.domain_id(),
            });
        };
        let v = self.shared.velocity.load();
        Ok(DeviceSample {
            position,
            velocity: v.iter().all(|c| c.is_finite()).then_some(v),
            buttons: 0,
            timestamp,
        })
    }

    fn command_force(&mut self, force_n: Vector) -> Result<(), CrtkError> {
        self.send(force_n)
    }

    fn round_trip(&self) -> Option<Duration> {
        let ns = self.shared.rtt_ns.load(Ordering::Acquire);
        (ns != NEVER).then(|| Duration::from_nanos(ns))
    }
}

impl Drop for CrtkDevice {
    fn drop(&mut self) {
        // Whatever ended the session, the device's held command becomes zero: the link
        // thread publishes one last zero wrench when its channel closes.
        drop(self.commands.take());
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
