//! A CRTK arm (a dVRK PSM, or `vguide crtk-sim`) as the slave of teleoperation through
//! the proxy: every servo tick it takes the set-point from the proxy
//! (`vguide_core::teleop::SlaveCoupling`) and commands the arm, on `servo_cp` (the arm's
//! own controller follows the set-point) or on `servo_cf` (vguide closes the second
//! spring on the arm's `measured_cp`/`measured_cv` and sends its force, saturated).
//!
//! The arm's limits are the supervisor's, for the slave: the age of its newest
//! `measured_cp` (a watchdog), a workspace for it and for its set-point, a speed limit for
//! both, and the state it reports (ENABLED). The first one broken latches a
//! [`SlaveFault`]; the servo loop then latches it as the session's fault, so the master
//! gets zero force, and releases the arm. Released, an arm on `servo_cf` gets a zero
//! wrench and one on `servo_cp` one last set-point at its own measured position: it holds
//! where it is. The same goes out when the slave is dropped, however the session ended.
//!
//! DDS runs on the link thread, as for [`CrtkDevice`](crate::CrtkDevice): a step costs
//! the servo loop a few atomic loads and one non-blocking send. Nothing is reflected to
//! the master (the arm's contact force is not measured).

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::sync::mpsc::SyncSender;
use std::thread::JoinHandle;

use vguide_core::path::{Point, Vector};
use vguide_core::teleop::SlaveCoupling;
use vguide_device::clock::{Clock, MonotonicClock};
use vguide_device::record::SlaveRecord;
use vguide_device::slave::{ArmCommand, SlaveFault, SlaveLimits, SlaveLink};

use crate::config::CrtkConfig;
use crate::error::CrtkError;
use crate::link::LinkStats;
use crate::link_thread::{Link, STATES, Shared};

/// A CRTK arm following the proxy.
pub struct CrtkSlave {
    coupling: SlaveCoupling,
    limits: SlaveLimits,
    command: ArmCommand,
    shared: Arc<Shared>,
    commands: Option<SyncSender<Vector>>,
    thread: Option<JoinHandle<()>>,
    clock: MonotonicClock,
    fault: Option<SlaveFault>,
    released: bool,
    state: SlaveRecord,
}

impl CrtkSlave {
    /// Joins the arm's domain, waits (up to the connect timeout) for its `measured_cp`,
    /// `measured_cv` and state, enables it where it is not, checks that it starts inside
    /// its workspace, and starts the link thread. The only command sent meanwhile holds
    /// the arm where it is (`servo_cp`) or is a zero wrench (`servo_cf`).
    pub fn connect(
        config: &CrtkConfig,
        coupling: SlaveCoupling,
        command: ArmCommand,
        limits: SlaveLimits,
    ) -> Result<Self, CrtkError> {
        let mut link = Link::open(config, command)?;
        link.wait_until_enabled()?;
        let moving = |s: &Shared| s.velocity.load().iter().all(|c| c.is_finite());
        if !link.wait_for(moving) {
            let ns = config.namespace();
            return Err(link.not_ready(format!("no measured_cv from {ns}")));
        }
        let shared = link.shared.clone();
        if let Some((x, _)) = shared.position() {
            if let Some(fault) = limits.check_setpoint(&x, &Vector::zeros()) {
                return Err(CrtkError::SlaveLimit {
                    namespace: config.namespace().to_string(),
                    why: fault.to_string(),
                });
            }
        }
        let (tx, thread) = link.spawn("vguide-crtk-slave")?;
        Ok(Self {
            coupling,
            limits,
            command,
            shared,
            commands: Some(tx),
            thread: Some(thread),
            clock: MonotonicClock::default(),
            fault: None,
            released: false,
            state: SlaveRecord::NONE,
        })
    }

    /// Counts over the link's life so far.
    pub fn stats(&self) -> LinkStats {
        self.shared.stats().clone()
    }

    fn send(&mut self, value: Vector) -> bool {
        self.commands
            .as_ref()
            .is_some_and(|tx| tx.try_send(value).is_ok())
    }

    fn latch(&mut self, fault: SlaveFault) {
        self.fault.get_or_insert(fault);
        self.release();
    }

    /// The arm's newest state and whatever limit it breaks.
    fn measured(&self) -> Result<(Point, Vector), SlaveFault> {
        let code = self.shared.state.load(Ordering::Acquire);
        if code != 2 {
            let state = STATES.get(usize::from(code)).copied().unwrap_or("unknown");
            return Err(SlaveFault::NotEnabled { state });
        }
        let now = self.clock.now();
        let (x, age_ms) = self
            .shared
            .position()
            .map_or((Point::origin(), f64::INFINITY), |(x, at)| {
                (x, now.saturating_sub(at).as_secs_f64() * 1e3)
            });
        let v = self.shared.velocity.load();
        match self.limits.check_measured(&x, &v, age_ms) {
            Some(fault) => Err(fault),
            None => Ok((x, v)),
        }
    }
}

impl SlaveLink for CrtkSlave {
    /// Nothing: the arm's contact force is not measured.
    fn reaction(&self) -> Vector {
        Vector::zeros()
    }

    fn step(&mut self, x_p: &Point, dt: f64) -> SlaveRecord {
        if self.released {
            return self.state;
        }
        let (x, v) = match self.measured() {
            Ok(m) => m,
            Err(fault) => {
                self.latch(fault);
                return self.state;
            }
        };
        let command = self.coupling.step(x_p, &x, &v, dt);
        if let Some(fault) = self
            .limits
            .check_setpoint(&command.setpoint, &command.setpoint_velocity)
        {
            self.latch(fault);
            return self.state;
        }
        let value = match self.command {
            ArmCommand::Position => command.setpoint.coords,
            ArmCommand::Force => self.limits.saturate(&command.force),
        };
        if !self.send(value) {
            self.latch(SlaveFault::Link);
        }
        self.state = SlaveRecord {
            xs: x,
            vs: v,
            xsd: command.setpoint,
            fs: Vector::repeat(f64::NAN),
        };
        self.state
    }

    fn fault(&self) -> Option<SlaveFault> {
        self.fault
    }

    fn release(&mut self) {
        if self.released {
            return;
        }
        self.released = true;
        let safe = match self.command {
            ArmCommand::Force => Some(Vector::zeros()),
            ArmCommand::Position => self.shared.position().map(|(p, _)| p.coords),
        };
        if let Some(v) = safe {
            let _ = self.send(v);
        }
    }
}

impl Drop for CrtkSlave {
    fn drop(&mut self) {
        // The link thread sends the safe command (a zero wrench, or a hold at the arm's
        // measured position) when its channel closes, however the session ended.
        drop(self.commands.take());
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
