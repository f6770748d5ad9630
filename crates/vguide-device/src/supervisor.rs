//! The safety supervisor: generic layers between any controller and any device. Every tick
//! it takes the requested force and the device state and returns the force that may be
//! sent. Faults command zero force at once, latch, and say why; only [`Supervisor::reset`]
//! clears them, and force then comes back through the safe-engage ramp.

use std::time::Duration;

use thiserror::Error;
use vguide_core::path::{Point, Vector};

use crate::device::{ErrorKind, Workspace};
pub use crate::safety::{SafetyConfig, SafetyConfigError};

/// Why force was cut. Latched until [`Supervisor::reset`].
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum SafetyFault {
    /// The newest sample was too old.
    #[error("watchdog: newest device sample is {age_ms:.1} ms old (limit {limit_ms} ms)")]
    Watchdog {
        /// Its age, ms.
        age_ms: f64,
        /// The limit, ms.
        limit_ms: f64,
    },
    /// The device moved too fast.
    #[error("velocity limit: device at {speed:.3} m/s (limit {limit} m/s)")]
    Velocity {
        /// Speed, m/s.
        speed: f64,
        /// Limit, m/s.
        limit: f64,
    },
    /// The proxy ran too far from the device.
    #[error("proxy stretch limit: {stretch_mm:.1} mm (limit {limit_mm:.1} mm)")]
    Stretch {
        /// Stretch, mm.
        stretch_mm: f64,
        /// Limit, mm.
        limit_mm: f64,
    },
    /// The loop ran too slowly.
    #[error(
        "timing: mean period {mean_ms:.3} ms over the last ticks exceeds {factor}x nominal {nominal_ms:.3} ms"
    )]
    Timing {
        /// Mean period, ms.
        mean_ms: f64,
        /// Nominal period, ms.
        nominal_ms: f64,
        /// Allowed factor.
        factor: f64,
    },
    /// A NaN or infinity reached the supervisor.
    #[error("non-finite {what}")]
    NonFinite {
        /// Which value.
        what: &'static str,
    },
    /// The device reported a fatal error.
    #[error("device error {code} ({kind:?})")]
    Device {
        /// Its kind.
        kind: ErrorKind,
        /// The backend's name for it (e.g. `HD_COMM_ERROR`).
        code: &'static str,
    },
    /// The tool left the device's workspace.
    #[error(
        "workspace: tool at {position_mm:.1} mm on axis {axis}, outside [{min_mm:.1}, {max_mm:.1}] mm by more than the margin"
    )]
    Workspace {
        /// 0, 1 or 2 for x, y, z.
        axis: usize,
        /// The coordinate, mm.
        position_mm: f64,
        /// Workspace minimum on that axis, mm.
        min_mm: f64,
        /// Workspace maximum on that axis, mm.
        max_mm: f64,
    },
    /// The controller latched a fault of its own.
    #[error("controller fault: {0}")]
    Controller(vguide_core::limits::Fault),
    /// Stopped by a signal or a panic.
    #[error("stopped: {why}")]
    Stopped {
        /// SIGINT, SIGTERM or panic.
        why: &'static str,
    },
    /// The slave (teleoperation) faulted on its own limits.
    #[error("{0}")]
    Slave(crate::slave::SlaveFault),
}

/// What the supervisor is told each tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupervisorInput {
    /// Now.
    pub now: Duration,
    /// Timestamp of the newest device sample.
    pub sample_time: Duration,
    /// Time since the previous tick (0 on the first).
    pub period: Duration,
    /// Device position, m.
    pub position: Point,
    /// Device velocity, m/s.
    pub velocity: Vector,
    /// Proxy–master distance, m.
    pub stretch_m: f64,
    /// The force the controller asks for, N.
    pub requested: Vector,
    /// The part of `requested` that holds the device against a known load (the gravity
    /// compensation), N: the safe engage's low-force test leaves it out, so a compensated
    /// stylus can engage; it still ramps in with the rest.
    pub held: Vector,
}

/// Safe-engage state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Engage {
    /// Holding zero until the request has been small for enough ticks (count so far).
    WaitingForLowForce(u32),
    /// Ramping up; elapsed seconds.
    Ramping(f64),
    /// Full force.
    Engaged,
}

/// What the supervisor decided this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupervisorOutput {
    /// The force to send, N.
    pub force: Vector,
    /// A fault latched on this tick.
    pub new_fault: Option<SafetyFault>,
    /// The engage ramp finished on this tick.
    pub engaged_now: bool,
}

/// A supervisor check: the fault to latch, if the tick must be cut.
pub type Check = fn(&mut Supervisor, &SupervisorInput) -> Option<SafetyFault>;

/// The generic safety layers.
#[derive(Debug, Clone)]
pub struct Supervisor {
    config: SafetyConfig,
    nominal_period_s: f64,
    force_limit_n: f64,
    engage: Engage,
    fault: Option<SafetyFault>,
    last_force: Vector,
    /// Time and ticks of the current timing window.
    window_s: f64,
    window_ticks: u64,
    recoverable_errors: u64,
    continuous_limit_n: f64,
    mean_force_n: f64,
    workspace: Option<Workspace>,
}

impl Supervisor {
    /// A supervisor for a loop at `rate_hz` on a device rated `device_max_force_n`.
    pub fn new(
        config: SafetyConfig,
        rate_hz: f64,
        device_max_force_n: f64,
    ) -> Result<Self, SafetyConfigError> {
        config.validate(rate_hz)?;
        let force_limit_n = if device_max_force_n.is_finite() && device_max_force_n > 0.0 {
            config.max_force_n.min(device_max_force_n)
        } else {
            config.max_force_n
        };
        Ok(Self {
            config,
            nominal_period_s: 1.0 / rate_hz,
            force_limit_n,
            engage: Engage::WaitingForLowForce(0),
            fault: None,
            last_force: Vector::zeros(),
            window_s: 0.0,
            window_ticks: 0,
            recoverable_errors: 0,
            continuous_limit_n: f64::INFINITY,
            mean_force_n: 0.0,
            workspace: None,
        })
    }

    /// Adds the device's continuous force rating and workspace, read from the device at
    /// start. While the running mean of |force| (time constant `continuous_window_s`) is
    /// above the continuous rating, force saturates at the continuous rating; a tool more
    /// than `workspace_margin_m` outside the workspace latches a fault. Non-finite or
    /// non-positive ratings and empty workspaces are ignored.
    pub fn with_device_limits(mut self, continuous_max_force_n: f64, workspace: Workspace) -> Self {
        if continuous_max_force_n.is_finite() && continuous_max_force_n > 0.0 {
            self.continuous_limit_n = continuous_max_force_n;
        }
        let valid = (0..3).all(|i| {
            workspace.min[i].is_finite()
                && workspace.max[i].is_finite()
                && workspace.min[i] < workspace.max[i]
        });
        if valid {
            self.workspace = Some(workspace);
        }
        self
    }

    /// `--unsafe-limits`: the configured `max_force` applies even above the device's
    /// nominal rating, and the continuous rating no longer caps the running mean. The
    /// physical bounds of [`SafetyConfig::validate`] still hold; every other check stays.
    /// Call after [`with_device_limits`](Self::with_device_limits).
    pub fn above_device_ratings(mut self) -> Self {
        self.force_limit_n = self.config.max_force_n;
        self.continuous_limit_n = f64::INFINITY;
        self
    }

    /// The continuous force rating in force, N (infinite when none was given).
    pub fn continuous_limit(&self) -> f64 {
        self.continuous_limit_n
    }

    /// The configuration.
    pub fn config(&self) -> &SafetyConfig {
        &self.config
    }
    /// The force limit in force: the lower of the configured and the device's, N.
    pub fn force_limit(&self) -> f64 {
        self.force_limit_n
    }
    /// The latched fault.
    pub fn fault(&self) -> Option<SafetyFault> {
        self.fault
    }
    /// The engage state.
    pub fn engage_state(&self) -> Engage {
        self.engage
    }
    /// Recoverable device errors seen.
    pub fn recoverable_errors(&self) -> u64 {
        self.recoverable_errors
    }

    /// Latches `fault` (the first one stays) and zeroes the output.
    pub fn latch(&mut self, fault: SafetyFault) -> Option<SafetyFault> {
        self.last_force = Vector::zeros();
        if self.fault.is_none() {
            self.fault = Some(fault);
            Some(fault)
        } else {
            None
        }
    }

    /// A device error: recoverable ones are counted and the loop goes on; fatal ones latch.
    /// Timeouts leave it to the watchdog. Returns a fault if one latched now.
    pub fn device_error(&mut self, kind: ErrorKind, code: &'static str) -> Option<SafetyFault> {
        match kind {
            ErrorKind::Recoverable => {
                self.recoverable_errors += 1;
                None
            }
            ErrorKind::Timeout => None,
            _ => self.latch(SafetyFault::Device { kind, code }),
        }
    }

    /// Clears a latched fault; force returns only through safe engage.
    pub fn reset(&mut self) {
        self.fault = None;
        self.engage = Engage::WaitingForLowForce(0);
        self.last_force = Vector::zeros();
        self.window_s = 0.0;
        self.window_ticks = 0;
        self.mean_force_n = 0.0;
    }

    /// One tick: the checks in [`Supervisor::CHECKS`] order, the first that fails latches
    /// its fault and commands zero; otherwise the request is shaped (saturation, safe
    /// engage, impulse limit).
    pub fn step(&mut self, input: &SupervisorInput) -> SupervisorOutput {
        let zero = |new_fault| SupervisorOutput {
            force: Vector::zeros(),
            new_fault,
            engaged_now: false,
        };
        if self.fault.is_some() {
            self.last_force = Vector::zeros();
            return zero(None);
        }
        for (_, check) in Self::CHECKS {
            if let Some(fault) = check(self, input) {
                return zero(self.latch(fault));
            }
        }
        self.shape(input)
    }

    /// The checks, in the order they run: a bad number first (nothing after it can be
    /// trusted), then staleness, then where and how fast the device is, then the loop's own
    /// timing.
    pub const CHECKS: [(&'static str, Check); 6] = [
        ("non-finite inputs", Self::check_finite),
        ("watchdog", Self::check_watchdog),
        ("workspace", Self::check_workspace),
        ("velocity", Self::check_velocity),
        ("stretch", Self::check_stretch),
        ("timing", Self::check_timing),
    ];

    fn check_finite(&mut self, input: &SupervisorInput) -> Option<SafetyFault> {
        let finite = |v: &Vector| v.iter().all(|c| c.is_finite());
        let what = if !finite(&input.requested) {
            "requested force"
        } else if !finite(&input.velocity) {
            "device velocity"
        } else if !input.stretch_m.is_finite() {
            "proxy stretch"
        } else if !finite(&input.position.coords) {
            "device position"
        } else {
            return None;
        };
        Some(SafetyFault::NonFinite { what })
    }

    fn check_watchdog(&mut self, input: &SupervisorInput) -> Option<SafetyFault> {
        let age_ms = input.now.saturating_sub(input.sample_time).as_secs_f64() * 1e3;
        (age_ms > self.config.watchdog_ms).then_some(SafetyFault::Watchdog {
            age_ms,
            limit_ms: self.config.watchdog_ms,
        })
    }

    fn check_workspace(&mut self, input: &SupervisorInput) -> Option<SafetyFault> {
        let w = self.workspace.as_ref()?;
        let m = self.config.workspace_margin_m;
        (0..3).find_map(|axis| {
            let p = input.position[axis];
            (p < w.min[axis] - m || p > w.max[axis] + m).then_some(SafetyFault::Workspace {
                axis,
                position_mm: p * 1e3,
                min_mm: w.min[axis] * 1e3,
                max_mm: w.max[axis] * 1e3,
            })
        })
    }

    fn check_velocity(&mut self, input: &SupervisorInput) -> Option<SafetyFault> {
        let speed = input.velocity.norm();
        let limit = self.config.max_velocity_m_per_s;
        (speed > limit).then_some(SafetyFault::Velocity { speed, limit })
    }

    fn check_stretch(&mut self, input: &SupervisorInput) -> Option<SafetyFault> {
        (input.stretch_m > self.config.max_stretch_m).then_some(SafetyFault::Stretch {
            stretch_mm: input.stretch_m * 1e3,
            limit_mm: self.config.max_stretch_m * 1e3,
        })
    }

    /// The mean period over each window of `timing_window_s` of wall time: a loop that
    /// slows down is caught within two windows, however few ticks it manages, while a single
    /// stall of tens of milliseconds among hundreds of good ticks is not.
    fn check_timing(&mut self, input: &SupervisorInput) -> Option<SafetyFault> {
        let period = input.period.as_secs_f64();
        if period <= 0.0 {
            return None;
        }
        self.window_s += period;
        self.window_ticks += 1;
        if self.window_s < self.config.timing_window_s {
            return None;
        }
        let mean = self.window_s / self.window_ticks as f64;
        self.window_s = 0.0;
        self.window_ticks = 0;
        let limit = self.config.timing_factor * self.nominal_period_s;
        (mean > limit).then_some(SafetyFault::Timing {
            mean_ms: mean * 1e3,
            nominal_ms: self.nominal_period_s * 1e3,
            factor: self.config.timing_factor,
        })
    }

    /// The engage scale for a request of magnitude `n` over a tick of `dt`, and whether the
    /// ramp finished on this tick.
    fn engage_scale(&mut self, n: f64, dt: f64) -> (f64, bool) {
        match self.engage {
            Engage::WaitingForLowForce(count) => {
                let count = if n < self.config.engage_threshold_n {
                    count + 1
                } else {
                    0
                };
                self.engage = if count >= self.config.engage_ticks {
                    Engage::Ramping(0.0)
                } else {
                    Engage::WaitingForLowForce(count)
                };
                (0.0, false)
            }
            Engage::Ramping(elapsed) => {
                let elapsed = elapsed + dt;
                if elapsed >= self.config.engage_ramp_s {
                    self.engage = Engage::Engaged;
                    (1.0, true)
                } else {
                    self.engage = Engage::Ramping(elapsed);
                    (elapsed / self.config.engage_ramp_s, false)
                }
            }
            Engage::Engaged => (1.0, false),
        }
    }

    /// Saturation (at the continuous rating while the running mean of |force| is above it:
    /// the motors' thermal budget), safe engage, then the impulse limit.
    fn shape(&mut self, input: &SupervisorInput) -> SupervisorOutput {
        let period = input.period.as_secs_f64();
        let dt = if period > 0.0 {
            period
        } else {
            self.nominal_period_s
        };
        let limit_n = if self.mean_force_n > self.continuous_limit_n {
            self.force_limit_n.min(self.continuous_limit_n)
        } else {
            self.force_limit_n
        };
        let mut force = input.requested;
        let n = force.norm();
        if n > limit_n {
            force *= limit_n / n;
        }
        let (scale, engaged_now) = self.engage_scale((input.requested - input.held).norm(), dt);
        force *= scale;
        let step = force - self.last_force;
        let max_step = self.config.max_force_rate_n_per_s * dt;
        let step_norm = step.norm();
        if step_norm > max_step {
            force = self.last_force + step * (max_step / step_norm);
        }
        self.last_force = force;
        let alpha = (dt / self.config.continuous_window_s.max(dt)).min(1.0);
        self.mean_force_n += alpha * (force.norm() - self.mean_force_n);
        SupervisorOutput {
            force,
            new_fault: None,
            engaged_now,
        }
    }
}
