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

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::sync::mpsc::{SyncSender, TrySendError};
use std::thread::JoinHandle;
use std::time::Duration;

use vguide_core::path::{Point, Vector};
use vguide_device::device::{Capabilities, DeviceSample, HapticDevice, Workspace};

use crate::config::CrtkConfig;
use crate::error::CrtkError;
use crate::link::{DeviceState, LinkStats};
use crate::link_thread::{COMMAND_QUEUE, Link, NEVER, STATES, Shared};
use vguide_device::slave::ArmCommand;

pub use crate::link_thread::SILENCE;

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
        let mut link = Link::open(config, ArmCommand::Force)?;
        link.wait_until_enabled()?;
        let shared = link.shared.clone();
        let (tx, thread) = link.spawn("vguide-crtk-link")?;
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
        self.shared.stats().clone()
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
