//! The servo loop's session: begin, the deadline loop, the stop conditions, and the end
//! through zero force (also after a panic).

use std::sync::atomic::Ordering;
use std::time::Duration;

use vguide_core::path::Vector;

use super::{LoopReport, ServoLoop};
use crate::clock::Clock;
use crate::device::HapticDevice;
use crate::supervisor::SafetyFault;

impl<D: HapticDevice, C: Clock> ServoLoop<D, C> {
    /// [`run`](Self::run), but a panic inside the loop (in the controller, the device
    /// backend, anywhere) still ends with zero force and the device disabled: the panic is
    /// caught, force is zeroed, and the report says `stop_reason: "panic"` with a
    /// `Stopped` fault.
    pub fn run_guarded(&mut self) -> LoopReport {
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| self.run()));
        match outcome {
            Ok(report) => report,
            Err(_) => {
                // `finish` commands zero force first, then disables the device and releases
                // the slave: one zero-force path for every end.
                let fault = SafetyFault::Stopped {
                    why: "panic in the servo loop",
                };
                self.supervisor.latch(fault);
                self.stop.store(true, Ordering::SeqCst);
                self.finish("panic", 0.0, 0, 0)
            }
        }
    }

    /// Starts a session: turns force output on and sets the time origin. [`run`](Self::run)
    /// calls it; a backend whose vendor library owns the servo thread (OpenHaptics' scheduler)
    /// calls it, then [`tick`](Self::tick) from its callback, then [`finish`](Self::finish).
    pub fn begin(&mut self) {
        if let Err(e) = self.device.enable() {
            self.device_error(&e, 0.0);
        }
        self.start = self.clock.now();
    }

    /// Why the session should end now, if it should: the tick count reached, the stop flag
    /// set, a fault latched (with `stop_on_fault`), or the path's end reached (with
    /// `end_at_s`).
    pub fn stop_reason(&self) -> Option<&'static str> {
        if self.config.ticks.is_some_and(|n| self.ticks >= n) {
            Some("duration reached")
        } else if self.reached_end {
            Some("path end reached")
        } else if self.stop.load(Ordering::Relaxed) {
            Some("stopped")
        } else if self.config.stop_on_fault && self.supervisor.fault().is_some() {
            Some("fault")
        } else {
            None
        }
    }

    /// Ends a session: commands zero force, turns force output off and reports.
    /// `elapsed_s` is the time from the first to the last tick.
    pub fn finish(
        &mut self,
        stop_reason: &'static str,
        elapsed_s: f64,
        late_wakeups: u64,
        skipped_deadlines: u64,
    ) -> LoopReport {
        let _ = self.device.command_force(Vector::zeros());
        let _ = self.device.disable();
        self.release_slave();
        LoopReport {
            ticks: self.ticks,
            elapsed_s,
            achieved_rate_hz: if elapsed_s > 0.0 {
                (self.ticks.saturating_sub(1)) as f64 / elapsed_s
            } else {
                0.0
            },
            period: self.period_hist.percentiles(),
            compute: self.compute_hist.percentiles(),
            period_error: self.period_error_hist.percentiles(),
            overruns: self.overruns,
            late_wakeups,
            skipped_deadlines,
            dropped_log_events: self.dropped,
            recoverable_errors: self.supervisor.recoverable_errors(),
            fault: self.supervisor.fault(),
            stop_reason,
        }
    }

    /// Runs until the tick count is reached, a fault latches (with `stop_on_fault`) or
    /// `stop` is set; then commands zero force and disables the device.
    pub fn run(&mut self) -> LoopReport {
        let period = Duration::from_secs_f64(1.0 / self.config.rate_hz);
        self.begin();
        let mut deadline = self.start;
        let (mut late, mut skipped) = (0u64, 0u64);
        let mut first_tick = None;
        let mut last_tick_time = self.start;
        let stop_reason = loop {
            if let Some(reason) = self.stop_reason() {
                break reason;
            }
            self.clock.sleep_until(deadline);
            let wake = self.clock.now();
            if wake > deadline + period {
                late += 1;
            }
            first_tick.get_or_insert(wake);
            last_tick_time = wake;
            self.tick();
            deadline += period;
            let now = self.clock.now();
            if now > deadline + self.config.max_catch_up {
                let behind = now - deadline;
                skipped += (behind.as_nanos() / period.as_nanos()) as u64;
                deadline = now;
            }
        };
        let elapsed_s = first_tick.map_or(0.0, |f| last_tick_time.saturating_sub(f).as_secs_f64());
        self.finish(stop_reason, elapsed_s, late, skipped)
    }
}
