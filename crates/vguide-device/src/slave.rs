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

/// How a real arm is commanded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArmCommand {
    /// A force, N (CRTK `servo_cf`): the second spring is closed by vguide.
    Force,
    /// A position, m (CRTK `servo_cp`): the arm's own controller follows the set-point.
    Position,
}

impl ArmCommand {
    /// The CRTK command's topic.
    pub fn topic(self) -> &'static str {
        match self {
            Self::Force => "servo_cf",
            Self::Position => "servo_cp",
        }
    }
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

/// A slave's limits, checked once by [`SlaveLimits::new`]: where it and its set-point may
/// be, how fast they may move, how old its newest measured position may be, and the force
/// a spring closed by vguide may command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlaveLimits {
    workspace: crate::device::Workspace,
    max_speed_m_per_s: f64,
    watchdog_ms: f64,
    max_force_n: f64,
}

/// A slave limit out of its range.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{name} = {value} is out of range: {range}")]
pub struct SlaveLimitError {
    /// The limit's name.
    pub name: &'static str,
    /// The value given.
    pub value: String,
    /// What is allowed.
    pub range: &'static str,
}

impl SlaveLimits {
    /// Checks every limit: a workspace of finite corners with `min < max` on each axis, a
    /// speed limit of 1e-3 to 10 m/s, a watchdog of 1 to 1000 ms, a force limit of 0 to
    /// 100 N.
    pub fn new(
        workspace: crate::device::Workspace,
        max_speed_m_per_s: f64,
        watchdog_ms: f64,
        max_force_n: f64,
    ) -> Result<Self, SlaveLimitError> {
        let out = |name, value: String, range| SlaveLimitError { name, value, range };
        for axis in 0..3 {
            let (lo, hi) = (workspace.min[axis], workspace.max[axis]);
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(out(
                    "workspace",
                    format!("[{lo}, {hi}] m on axis {axis}"),
                    "finite corners with min < max on every axis",
                ));
            }
        }
        let within = |name, v: f64, lo: f64, hi: f64, range| {
            if (lo..=hi).contains(&v) {
                Ok(v)
            } else {
                Err(out(name, v.to_string(), range))
            }
        };
        Ok(Self {
            workspace,
            max_speed_m_per_s: within(
                "max_speed",
                max_speed_m_per_s,
                1e-3,
                10.0,
                "1e-3 to 10 m/s",
            )?,
            watchdog_ms: within("watchdog_ms", watchdog_ms, 1.0, 1000.0, "1 to 1000 ms")?,
            max_force_n: within("max_force", max_force_n, 0.0, 100.0, "0 to 100 N")?,
        })
    }

    /// The force a spring closed by vguide may command, N.
    pub fn max_force_n(&self) -> f64 {
        self.max_force_n
    }

    /// The workspace.
    pub fn workspace(&self) -> &crate::device::Workspace {
        &self.workspace
    }

    /// The first limit the arm's measured state breaks: its sample's age, its position,
    /// its speed (in that order), if any.
    pub fn check_measured(&self, x: &Point, v: &Vector, age_ms: f64) -> Option<SlaveFault> {
        if age_ms.is_nan() || age_ms > self.watchdog_ms {
            return Some(SlaveFault::Watchdog {
                age_ms,
                limit_ms: self.watchdog_ms,
            });
        }
        self.check_motion("measured_cp", x, "measured_cv", v)
    }

    /// The first limit the set-point breaks: its position, then its speed.
    pub fn check_setpoint(&self, x: &Point, v: &Vector) -> Option<SlaveFault> {
        self.check_motion("set-point", x, "set-point", v)
    }

    fn check_motion(
        &self,
        at: &'static str,
        x: &Point,
        moving: &'static str,
        v: &Vector,
    ) -> Option<SlaveFault> {
        let w = &self.workspace;
        let outside = (0..3).find(|&a| !(w.min[a]..=w.max[a]).contains(&x[a]));
        if let Some(axis) = outside {
            return Some(SlaveFault::Workspace {
                what: at,
                axis,
                position_mm: x[axis] * 1e3,
                min_mm: w.min[axis] * 1e3,
                max_mm: w.max[axis] * 1e3,
            });
        }
        let speed = v.norm();
        (speed.is_nan() || speed > self.max_speed_m_per_s).then_some(SlaveFault::Velocity {
            what: moving,
            speed,
            limit: self.max_speed_m_per_s,
        })
    }

    /// `f` saturated at the force limit, its direction kept; zero when not finite.
    pub fn saturate(&self, f: &Vector) -> Vector {
        let n = f.norm();
        if !n.is_finite() {
            Vector::zeros()
        } else if n > self.max_force_n {
            f * (self.max_force_n / n)
        } else {
            *f
        }
    }
}
