//! The servo loop's timing against a bare `clock_nanosleep` loop, measured in the same run
//! on the same machine (`vguide bench-loop`): jitter reported as a ratio, never asserted as
//! a deadline.

use std::time::Duration;

use vguide_core::range::{Range, check};
use vguide_device::clock::{Clock, MonotonicClock};
use vguide_device::servo::LoopReport;
use vguide_device::stats::{Histogram, Percentiles};

use crate::config::SessionOptions;
use crate::error::SessionError;

/// Both loops' period errors `|T_k − T|`.
#[derive(Debug, Clone)]
pub struct LoopComparison {
    /// The bare loop.
    pub bare: Percentiles,
    /// The default session (simulated device, passive fixture, MCAP log).
    pub servo: LoopReport,
}

impl LoopComparison {
    /// p99 period error of the servo loop over that of the bare loop.
    pub fn p99_ratio(&self) -> f64 {
        if self.bare.p99_us > 0.0 {
            self.servo.period_error.p99_us / self.bare.p99_us
        } else {
            f64::NAN
        }
    }

    /// The table `vguide bench-loop` prints.
    pub fn lines(&self) -> Vec<String> {
        let (b, s) = (&self.bare, &self.servo.period_error);
        vec![
            "period error |T_k - T| (us)   p50       p99     p99.9       max".into(),
            format!(
                "bare clock_nanosleep     {:9.1} {:9.1} {:9.1} {:9.1}",
                b.p50_us, b.p99_us, b.p999_us, b.max_us
            ),
            format!(
                "vguide servo loop        {:9.1} {:9.1} {:9.1} {:9.1}",
                s.p50_us, s.p99_us, s.p999_us, s.max_us
            ),
            format!(
                "p99 ratio servo / bare: {:.2}  (servo achieved {:.2} Hz, compute p99 {:.1} us)",
                self.p99_ratio(),
                self.servo.achieved_rate_hz,
                self.servo.compute.p99_us
            ),
        ]
    }
}

/// `ticks` sleeps to absolute deadlines at `rate` Hz on a real-time thread where permitted.
fn bare_loop(rate: f64, ticks: u64) -> Percentiles {
    let _ = vguide_device::rt::make_current_thread_realtime(80, None);
    let clock = MonotonicClock {
        spin: Duration::from_micros(50),
    };
    let period = Duration::from_secs_f64(1.0 / rate);
    let nominal_ns = period.as_nanos() as u64;
    let mut hist = Histogram::new();
    let mut deadline = clock.now();
    let mut last = None;
    for _ in 0..ticks {
        clock.sleep_until(deadline);
        let now = clock.now();
        if let Some(prev) = last {
            let p = (now - prev).as_nanos() as u64;
            hist.record(p.abs_diff(nominal_ns));
        }
        last = Some(now);
        deadline += period;
    }
    hist.percentiles()
}

/// Runs the bare loop, then the default session, each for `seconds` at `rate` Hz.
pub fn compare_loops(rate: f64, seconds: f64) -> Result<LoopComparison, SessionError> {
    let bad = |flag: &'static str, value: f64, range: Range| {
        check(flag, value, range).map_err(|e| SessionError::BadOption {
            flag,
            value: vguide_core::range::number(value),
            range: e.range,
        })
    };
    bad("--seconds", seconds, Range::Closed(0.01, 600.0))?;
    bad("--rate", rate, Range::Closed(100.0, 10_000.0))?;
    let ticks = (seconds * rate).round() as u64;
    let bare = std::thread::spawn(move || bare_loop(rate, ticks))
        .join()
        .map_err(|_| SessionError::Conflict("the bare loop panicked".into()))?;
    let log = std::env::temp_dir().join(format!("vguide-bench-loop-{}.mcap", std::process::id()));
    let config = SessionOptions {
        rate_hz: rate,
        duration_s: Some(seconds),
        log: log.clone(),
        signals: false,
        ..SessionOptions::default()
    }
    .validate()?;
    let servo = crate::run(config, |_| {})?.servo;
    let _ = std::fs::remove_file(&log);
    Ok(LoopComparison { bare, servo })
}
