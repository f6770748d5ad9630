//! A slave arm that follows the proxy (teleoperation through the proxy; the mathematics is
//! `vguide_core::teleop`), behind a small trait so that the servo loop drives a simulated
//! arm and, later, a real one alike. The loop adds the slave's reflected force to the
//! proxy update, steps the slave after commanding the master, and releases it (zero
//! force from then on) on a fault and at every end of the session.

use vguide_core::path::{Point, Vector};

use crate::record::SlaveRecord;

/// A slave driven once per servo tick.
pub trait SlaveLink: Send {
    /// The force the slave's environment reflects onto the proxy, from the last tick, N.
    fn reaction(&self) -> Vector;
    /// One tick: follow the proxy at `x_p` over `dt` seconds; the slave's state after it.
    fn step(&mut self, x_p: &Point, dt: f64) -> SlaveRecord;
    /// Stop driving the slave: zero force from now on (faults, and every end of a
    /// session).
    fn release(&mut self);
}
