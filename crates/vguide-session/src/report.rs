//! What a session reports when it ends.

use std::path::PathBuf;

use vguide_device::servo::LoopReport;

/// How a session went.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionReport {
    /// The servo loop's report (ticks, timing, fault, why it stopped).
    pub servo: LoopReport,
    /// Nominal rate, Hz.
    pub rate_hz: f64,
    /// The log file.
    pub log: PathBuf,
    /// Messages written to it.
    pub messages: u64,
    /// Lines from the backend and the real-time set-up worth telling the user.
    pub notes: Vec<String>,
    /// A thread panicked (force was zeroed and the device disabled).
    pub panicked: bool,
}

impl SessionReport {
    /// The lines `vguide run` prints.
    pub fn lines(&self) -> Vec<String> {
        let r = &self.servo;
        vec![
            format!(
                "session: {} ticks in {:.3} s, achieved {:.2} Hz (nominal {} Hz), stopped: {}",
                r.ticks, r.elapsed_s, r.achieved_rate_hz, self.rate_hz, r.stop_reason
            ),
            format!(
                "period  us: p50 {:8.1}  p99 {:8.1}  p99.9 {:8.1}  max {:8.1}",
                r.period.p50_us, r.period.p99_us, r.period.p999_us, r.period.max_us
            ),
            format!(
                "compute us: p50 {:8.1}  p99 {:8.1}  p99.9 {:8.1}  max {:8.1}",
                r.compute.p50_us, r.compute.p99_us, r.compute.p999_us, r.compute.max_us
            ),
            format!(
                "overruns {}  late wake-ups {}  skipped deadlines {}  dropped log events {}  recoverable device errors {}",
                r.overruns,
                r.late_wakeups,
                r.skipped_deadlines,
                r.dropped_log_events,
                r.recoverable_errors
            ),
            format!(
                "fault: {}",
                r.fault.map_or("none".to_string(), |f| f.to_string())
            ),
            format!("log: {} ({} messages)", self.log.display(), self.messages),
        ]
    }

    /// Why the session counts as failed, if it does: a panic or a latched fault.
    pub fn failure(&self) -> Option<String> {
        if self.panicked {
            Some("a thread panicked; force was zeroed and the device disabled".into())
        } else {
            self.servo.fault.map(|fault| {
                format!("fault: {fault} (force was zeroed and latched; the device was disabled)")
            })
        }
    }
}
