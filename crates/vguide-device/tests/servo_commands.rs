//! The servo loop's own bookkeeping, on a fake clock: commands applied at a tick boundary
//! (and logged), the velocity estimate where a device gives none, the snapshot, and log
//! events counted when the logger falls behind.

use std::time::Duration;

use vguide_core::prelude::*;
use vguide_device::clock::{Clock, FakeClock};
use vguide_device::command::LoopCommand;
use vguide_device::device::{
    Capabilities, DeviceError, DeviceSample, ErrorKind, HapticDevice, Workspace,
};
use vguide_device::servo::{LogEvent, LoopConfig, ServoLoop};
use vguide_device::supervisor::{SafetyConfig, Supervisor};

/// A device moving along x at a constant 0.05 m/s that reports no velocity, and reports a
/// recoverable error on every `error_every`-th read. Reads listed in `stalls` take that
/// long (the fake clock jumps), as a stalled driver would.
struct Moving {
    clock: FakeClock,
    reads: u64,
    error_every: Option<u64>,
    stalls: Vec<(u64, Duration)>,
    /// How old each sample is when read, and the round trip the device reports.
    lag: Duration,
    round_trip: Option<Duration>,
}

#[derive(Debug, thiserror::Error)]
#[error("moving: recoverable")]
struct Recoverable;
impl DeviceError for Recoverable {
    fn kind(&self) -> ErrorKind {
        ErrorKind::Recoverable
    }
}

impl HapticDevice for Moving {
    type Error = Recoverable;
    fn capabilities(&self) -> Capabilities {
        Capabilities {
            model: "moving".into(),
            nominal_max_force_n: 3.3,
            continuous_max_force_n: 3.3,
            workspace: Workspace {
                min: Point::new(-1.0, -1.0, -1.0),
                max: Point::new(1.0, 1.0, 1.0),
            },
            nominal_rate_hz: 1000.0,
        }
    }
    fn enable(&mut self) -> Result<(), Recoverable> {
        Ok(())
    }
    fn disable(&mut self) -> Result<(), Recoverable> {
        Ok(())
    }
    fn read(&mut self) -> Result<DeviceSample, Recoverable> {
        self.reads += 1;
        if let Some((_, d)) = self.stalls.iter().find(|(k, _)| *k == self.reads) {
            self.clock.advance(*d);
        }
        if self.error_every.is_some_and(|n| self.reads % n == 0) {
            return Err(Recoverable);
        }
        let now = self.clock.now();
        Ok(DeviceSample {
            position: Point::new(0.05 * now.as_secs_f64(), 0.0, 0.0),
            velocity: None,
            buttons: 0,
            timestamp: now.saturating_sub(self.lag),
        })
    }
    fn command_force(&mut self, _force_n: Vector) -> Result<(), Recoverable> {
        Ok(())
    }
    fn round_trip(&self) -> Option<Duration> {
        self.round_trip
    }
}

fn servo(error_every: Option<u64>) -> (ServoLoop<Moving, FakeClock>, FakeClock) {
    let clock = FakeClock::new();
    let device = Moving {
        clock: clock.clone(),
        reads: 0,
        error_every,
        stalls: Vec::new(),
        lag: Duration::ZERO,
        round_trip: None,
    };
    let supervisor = Supervisor::new(SafetyConfig::default(), 1000.0, 3.3).unwrap();
    let controller = vguide_testkit::ControllerBuilder::line_x(1.0).build();
    let s = ServoLoop::new(
        device,
        controller,
        supervisor,
        clock.clone(),
        LoopConfig::default(),
    );
    (s, clock)
}

#[test]
fn the_velocity_is_estimated_where_the_device_gives_none() {
    let (mut s, clock) = servo(None);
    let mut last = None;
    for _ in 0..200 {
        clock.advance(Duration::from_millis(1));
        last = Some(s.tick());
    }
    let r = last.unwrap();
    assert!(
        (r.vm.x - 0.05).abs() < 1e-9,
        "estimated {} m/s, moving at 0.05",
        r.vm.x
    );
    assert_eq!((r.vm.y, r.vm.z), (0.0, 0.0));
    // The snapshot holds that same tick.
    let (snap, ticks) = s.snapshot().read().unwrap();
    assert_eq!(ticks, 200);
    assert_eq!(snap.vm, r.vm);
    assert_eq!(snap.t, r.t);
}

#[test]
fn commands_apply_at_a_tick_boundary_and_are_logged() {
    let (s, clock) = servo(None);
    let (mut tx, rx) = rtrb::RingBuffer::new(16);
    let (log_tx, mut log_rx) = rtrb::RingBuffer::new(1 << 12);
    let mut s = s.with_commands(rx).with_log(log_tx);
    clock.advance(Duration::from_millis(1));
    s.tick();
    let active = Fixture::Active(SpeedLoopParams {
        speed_guidance: true,
        k_pf: 1.0,
        f_push: 0.0,
    });
    tx.push(LoopCommand::SetFixture(active)).unwrap();
    tx.push(LoopCommand::TrialStart(7)).unwrap();
    assert_ne!(*s.controller.fixture(), active, "not before the next tick");
    clock.advance(Duration::from_millis(1));
    s.tick();
    assert_eq!(*s.controller.fixture(), active);
    let logged: Vec<LoopCommand> = std::iter::from_fn(|| log_rx.pop().ok())
        .filter_map(|e| match e {
            LogEvent::Command { command, .. } => Some(command),
            _ => None,
        })
        .collect();
    assert_eq!(
        logged,
        vec![LoopCommand::SetFixture(active), LoopCommand::TrialStart(7)]
    );
    // Stop ends the loop at once.
    tx.push(LoopCommand::Stop).unwrap();
    let report = s.run();
    assert_eq!(report.stop_reason, "stopped");
}

#[test]
fn recoverable_errors_are_logged_and_dropped_events_counted() {
    let (s, clock) = servo(Some(5));
    // A log ring that holds only 16 events and is never drained.
    let (log_tx, mut log_rx) = rtrb::RingBuffer::new(16);
    let mut s = s.with_log(log_tx);
    for _ in 0..100 {
        clock.advance(Duration::from_millis(1));
        s.tick();
    }
    let report = s.finish("test", 0.1, 0, 0);
    assert_eq!(report.recoverable_errors, 20);
    // 100 ticks and 20 warnings went to a ring of 16: the rest were dropped and counted.
    assert_eq!(report.dropped_log_events, 120 - 16);
    let first: Vec<LogEvent> = std::iter::from_fn(|| log_rx.pop().ok()).collect();
    assert_eq!(first.len(), 16);
    assert!(
        first
            .iter()
            .any(|e| matches!(e, LogEvent::RecoverableError { .. }))
    );
}

#[test]
fn stalls_are_counted_as_overruns_late_wakeups_and_skipped_deadlines() {
    let (mut s, _clock) = servo(None);
    // A 5 ms stall at read 20 (caught up: three late wake-ups), a 150 ms one at read 50
    // (more than the 100 ms catch-up: the 149 deadlines behind are skipped).
    s.device.stalls = vec![
        (20, Duration::from_millis(5)),
        (50, Duration::from_millis(150)),
    ];
    let config = LoopConfig {
        ticks: Some(100),
        stop_on_fault: false,
        ..LoopConfig::default()
    };
    let mut s = ServoLoop::new(
        s.device,
        vguide_testkit::ControllerBuilder::line_x(1.0).build(),
        Supervisor::new(SafetyConfig::default(), 1000.0, 3.3).unwrap(),
        _clock,
        config,
    );
    let report = s.run();
    assert_eq!(report.ticks, 100);
    assert_eq!(report.overruns, 2, "two ticks took longer than a period");
    assert_eq!(
        report.late_wakeups, 3,
        "the three catch-up ticks after the 5 ms stall"
    );
    assert_eq!(report.skipped_deadlines, 149);
    assert!(
        report.compute.max_us >= 150_000.0 - 1.0,
        "{:?}",
        report.compute
    );
    // 99 periods from the first tick to the last: 99 ms of grid plus the 149 skipped.
    assert!(
        (report.elapsed_s - 0.248).abs() < 1e-9,
        "{}",
        report.elapsed_s
    );
    assert!((report.achieved_rate_hz - 99.0 / 0.248).abs() < 1e-6);
}

fn run_with(stalls: Vec<(u64, Duration)>, ticks: u64) -> vguide_device::servo::LoopReport {
    let (mut s, clock) = servo(None);
    s.device.stalls = stalls;
    let config = LoopConfig {
        ticks: Some(ticks),
        stop_on_fault: false,
        ..LoopConfig::default()
    };
    ServoLoop::new(
        s.device,
        vguide_testkit::ControllerBuilder::line_x(1.0).build(),
        Supervisor::new(SafetyConfig::default(), 1000.0, 3.3).unwrap(),
        clock,
        config,
    )
    .run()
}

#[test]
fn the_record_carries_the_period_and_compute_time_in_microseconds() {
    let (mut s, clock) = servo(None);
    // The third read takes 7 us.
    s.device.stalls = vec![(3, Duration::from_micros(7))];
    let first = s.tick();
    assert!(first.period_us.is_nan(), "no period before the first tick");
    clock.advance(Duration::from_micros(1200));
    let second = s.tick();
    assert_eq!(second.period_us, 1200.0);
    assert_eq!(second.compute_us, 0.0);
    clock.advance(Duration::from_micros(1000));
    let third = s.tick();
    assert_eq!(third.compute_us, 7.0);
}

#[test]
fn the_record_carries_the_sample_age_and_the_round_trip_in_microseconds() {
    let (mut s, clock) = servo(None);
    let first = s.tick();
    assert!(
        first.rtt_us.is_nan(),
        "no round trip reported: NaN, not a number"
    );
    s.device.lag = Duration::from_micros(250);
    s.device.round_trip = Some(Duration::from_micros(850));
    clock.advance(Duration::from_millis(1));
    let r = s.tick();
    assert!(
        (r.sample_age_us - 250.0).abs() < 1e-6,
        "{}",
        r.sample_age_us
    );
    assert!((r.rtt_us - 850.0).abs() < 1e-6, "{}", r.rtt_us);
}

#[test]
fn exact_periods_have_zero_period_error_and_the_first_tick_is_not_a_period() {
    let report = run_with(Vec::new(), 6);
    // The histograms resolve 1 us.
    assert!((report.period.p50_us - 1000.0).abs() <= 1.0);
    assert!(
        (report.period.max_us - 1000.0).abs() <= 1.0,
        "the first tick's zero is no period: {:?}",
        report.period
    );
    assert!(
        report.period_error.max_us < 1.0,
        "{:?}",
        report.period_error
    );
}

#[test]
fn a_tick_of_exactly_one_period_is_no_overrun_and_waking_one_period_late_is_not_late() {
    // Read 3 takes exactly the period; read 6 takes two, so the next wake-up comes exactly
    // one period after its deadline. Both sit on the boundaries: neither counts.
    let report = run_with(
        vec![(3, Duration::from_millis(1)), (6, Duration::from_millis(2))],
        10,
    );
    assert_eq!(report.overruns, 1, "only the two-period tick overran");
    assert_eq!(report.late_wakeups, 0);
}

#[test]
fn a_single_tick_reports_a_rate_of_zero_not_nan() {
    let report = run_with(Vec::new(), 1);
    assert_eq!(report.ticks, 1);
    assert_eq!(report.elapsed_s, 0.0);
    assert_eq!(report.achieved_rate_hz, 0.0);
}

#[test]
fn deadlines_are_skipped_only_when_the_loop_is_more_than_the_catch_up_behind() {
    // A 101 ms stall leaves the loop exactly 100 ms (the catch-up) behind its next
    // deadline: it catches up tick by tick. At 102 ms it is 101 ms behind: those deadlines
    // are skipped.
    let at_limit = run_with(vec![(5, Duration::from_millis(101))], 300);
    assert_eq!(at_limit.skipped_deadlines, 0);
    let past = run_with(vec![(5, Duration::from_millis(102))], 300);
    assert_eq!(past.skipped_deadlines, 101);
}
