//! A slave arm that follows the proxy (teleoperation through the proxy; the mathematics is
//! `vguide_core::teleop`), behind a small trait so that the servo loop drives a simulated
//! arm and a real one alike. The loop adds the slave's reflected force to the
//! proxy update, steps the slave after commanding the master, latches the slave's own
//! faults as the session's, and releases it on a fault and at every end of the session.

use thiserror::Error;
use vguide_core::path::{Point, Vector};

use crate::record::SlaveRecord;

/// Why a slave stopped following: the slave's own limits, checked on what it reports.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum SlaveFault {
    /// Its newest measured position was too old.
    #[error("slave watchdog: newest measured_cp is {age_ms:.1} ms old (limit {limit_ms} ms)")]
    Watchdog {
        /// Its age, ms.
        age_ms: f64,
        /// The limit, ms.
        limit_ms: f64,
    },
    /// The slave, or its set-point, left the slave's workspace.
    #[error(
        "slave workspace: {what} at {position_mm:.1} mm on axis {axis}, outside [{min_mm:.1}, {max_mm:.1}] mm"
    )]
    Workspace {
        /// `measured_cp` or `set-point`.
        what: &'static str,
        /// 0, 1 or 2 for x, y, z.
        axis: usize,
        /// The coordinate, mm.
        position_mm: f64,
        /// Workspace minimum on that axis, mm.
        min_mm: f64,
        /// Workspace maximum on that axis, mm.
        max_mm: f64,
    },
    /// The slave, or its set-point, moved too fast.
    #[error("slave speed limit: {what} at {speed:.3} m/s (limit {limit} m/s)")]
    Velocity {
        /// `measured_cv` or `set-point`.
        what: &'static str,
        /// Speed, m/s.
        speed: f64,
        /// Limit, m/s.
        limit: f64,
    },
    /// The arm no longer reports a state that allows commands.
    #[error("slave not enabled: it reports {state}")]
    NotEnabled {
        /// Its reported state.
        state: &'static str,
    },
    /// A command could not be handed to the arm's link.
    #[error("slave link: a command could not be sent (the link's queue is full or closed)")]
    Link,
}

/// A slave driven once per servo tick.
pub trait SlaveLink: Send {
    /// The force the slave's environment reflects onto the proxy, from the last tick, N.
    fn reaction(&self) -> Vector;
    /// One tick: follow the proxy at `x_p` over `dt` seconds; the slave's state after it.
    fn step(&mut self, x_p: &Point, dt: f64) -> SlaveRecord;
    /// The fault that stopped the slave, latched, if any: the loop latches it as the
    /// session's fault (zero force on the master) and releases the slave.
    fn fault(&self) -> Option<SlaveFault>;
    /// Stop driving the slave: zero force from now on (faults, and every end of a
    /// session); a position-controlled arm is told to hold where it is.
    fn release(&mut self);
}
