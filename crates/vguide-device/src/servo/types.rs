//! What the servo loop is configured with, tells the logger, and reports at the end.

use std::time::Duration;

use crate::command::LoopCommand;
use crate::record::TickRecord;
use crate::stats::Percentiles;
use crate::supervisor::SafetyFault;

/// What the loop tells the logger.
// Ticks are nearly every event; boxing them would allocate on the servo thread each tick.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LogEvent {
    /// A tick.
    Tick(TickRecord),
    /// A fault latched.
    Fault {
        /// Seconds since start.
        t: f64,
        /// The fault.
        fault: SafetyFault,
    },
    /// Safe engage finished: full force from now on.
    Engaged {
        /// Seconds since start.
        t: f64,
    },
    /// The passivity controller began to act: the loop had generated energy.
    PassivityActing {
        /// Seconds since start.
        t: f64,
        /// The observed energy then, J (negative).
        energy_j: f64,
    },
    /// A recoverable device error (the loop went on).
    RecoverableError {
        /// Seconds since start.
        t: f64,
    },
    /// A command was applied at the start of this tick.
    Command {
        /// Seconds since start.
        t: f64,
        /// The command.
        command: LoopCommand,
    },
}

/// Loop settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopConfig {
    /// Servo rate, Hz.
    pub rate_hz: f64,
    /// Ticks to run (`None`: until stopped).
    pub ticks: Option<u64>,
    /// Furthest the loop may fall behind before it skips ahead.
    pub max_catch_up: Duration,
    /// End the loop as soon as a fault latches (force is zero from that tick on anyway).
    pub stop_on_fault: bool,
    /// Time a fixture or gain change, or a pause, is blended over, s. Default 0.2.
    pub blend_s: f64,
    /// End the loop once the tracked arclength reaches this, m (an open path's end, less
    /// a tolerance). `None`: the path's end does not end the loop.
    pub end_at_s: Option<f64>,
    /// Gravity compensation of the master, added to the controller's force before the
    /// supervisor (so its limits apply to the sum). `None`: off.
    pub gravity: Option<vguide_core::gravity::GravityModel>,
}

impl Default for LoopConfig {
    fn default() -> Self {
        Self {
            rate_hz: 1000.0,
            ticks: None,
            max_catch_up: Duration::from_millis(100),
            stop_on_fault: true,
            blend_s: 0.2,
            end_at_s: None,
            gravity: None,
        }
    }
}

/// How a run ended and how it went.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopReport {
    /// Ticks run.
    pub ticks: u64,
    /// Wall time from the first tick to the last, s.
    pub elapsed_s: f64,
    /// Ticks per second over the run.
    pub achieved_rate_hz: f64,
    /// Tick-to-tick periods.
    pub period: Percentiles,
    /// Compute time per tick.
    pub compute: Percentiles,
    /// `|period − nominal|` per tick.
    pub period_error: Percentiles,
    /// Ticks whose compute time exceeded the period.
    pub overruns: u64,
    /// Wake-ups more than one period late.
    pub late_wakeups: u64,
    /// Deadlines skipped after falling too far behind.
    pub skipped_deadlines: u64,
    /// Log events dropped because the logger fell behind.
    pub dropped_log_events: u64,
    /// Recoverable device errors.
    pub recoverable_errors: u64,
    /// The latched fault, if any.
    pub fault: Option<SafetyFault>,
    /// Why the loop stopped.
    pub stop_reason: &'static str,
}
