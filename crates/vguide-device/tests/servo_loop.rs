//! The servo loop on a fake clock: its tick allocates nothing; a stop request, a device
//! fault and a stale device each end in zero force and a disabled device.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use vguide_core::prelude::*;
use vguide_device::clock::{Clock, FakeClock};
use vguide_device::device::{
    Capabilities, DeviceError, DeviceSample, ErrorKind, HapticDevice, Workspace,
};
use vguide_device::servo::{LogEvent, LoopConfig, ServoLoop};
use vguide_device::supervisor::{SafetyConfig, SafetyFault, Supervisor};
use vguide_sim::device::{DeviceParams, SimDevice};
use vguide_sim::input::HandInput;
use vguide_sim::realtime::SimulatedDevice;

struct Counting;
thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

fn controller() -> Controller {
    vguide_testkit::ControllerBuilder::circle(0.05)
        .end_ramp(0.0)
        .build()
}

fn sim_device(clock: FakeClock) -> SimulatedDevice<FakeClock> {
    let device = SimDevice::new(
        DeviceParams {
            mass: 0.06,
            damping: 0.0,
            coulomb_friction: 0.0,
        },
        Point::new(0.05, 0.0, 0.0),
        Vector::zeros(),
    )
    .unwrap();
    let path: Path = Circle::new(Point::origin(), 0.05, Vector::z())
        .unwrap()
        .into();
    let hand = HandInput::tangent(0.2, 0.0, TrackingConfig::default()).unwrap();
    SimulatedDevice::new(device, hand, path, clock, 3.3)
}

#[test]
fn a_servo_tick_allocates_nothing() {
    let clock = FakeClock::new();
    let supervisor = Supervisor::new(SafetyConfig::default(), 1000.0, 3.3).unwrap();
    let (producer, mut consumer) = rtrb::RingBuffer::new(1 << 14);
    let mut servo = ServoLoop::new(
        sim_device(clock.clone()),
        controller(),
        supervisor,
        clock.clone(),
        LoopConfig::default(),
    )
    .with_log(producer);
    servo.device.enable().unwrap();
    servo.tick();
    let before = ALLOCATIONS.with(Cell::get);
    for _ in 0..5000 {
        clock.advance(Duration::from_millis(1));
        servo.tick();
        // Drain like the logger would (popping allocates nothing either).
        while consumer.pop().is_ok() {}
    }
    assert_eq!(ALLOCATIONS.with(Cell::get) - before, 0);
    assert_eq!(servo.supervisor.fault(), None);
}

#[test]
fn the_loop_runs_its_tick_count_on_the_fake_clock_and_engages() {
    let clock = FakeClock::new();
    let supervisor = Supervisor::new(SafetyConfig::default(), 1000.0, 3.3).unwrap();
    let (producer, mut consumer) = rtrb::RingBuffer::new(1 << 14);
    let config = LoopConfig {
        ticks: Some(2000),
        ..LoopConfig::default()
    };
    let mut servo = ServoLoop::new(
        sim_device(clock.clone()),
        controller(),
        supervisor,
        clock.clone(),
        config,
    )
    .with_log(producer);
    let report = servo.run();
    assert_eq!(report.ticks, 2000);
    assert!(
        (report.achieved_rate_hz - 1000.0).abs() < 1e-6,
        "{}",
        report.achieved_rate_hz
    );
    assert_eq!(
        (report.late_wakeups, report.skipped_deadlines, report.fault),
        (0, 0, None)
    );
    let mut ticks = 0;
    let mut engaged = false;
    while let Ok(e) = consumer.pop() {
        match e {
            LogEvent::Tick(_) => ticks += 1,
            LogEvent::Engaged { t } => {
                engaged = true;
                assert!(
                    (t - 0.5).abs() < 0.01,
                    "engage ends after the 0.5 s ramp, at {t}"
                );
            }
            _ => {}
        }
    }
    assert_eq!(ticks, 2000);
    assert!(engaged);
}

/// A test double: a device that records what it was told and fails on cue.
#[derive(Default)]
struct Scripted {
    clock: FakeClock,
    reads: u64,
    last_force: Vector,
    /// The largest force ever commanded: the zero-force checks below mean something only
    /// because the controller really asked for force first.
    max_force: f64,
    disabled: bool,
    fail_at: Option<(u64, ErrorKind)>,
    stale_after: Option<u64>,
    stop_at: Option<(u64, Arc<AtomicBool>)>,
    panic_at: Option<u64>,
    /// Arclength the device moves along the 5 cm circle per read, m (0: it rests).
    step_m: f64,
}

#[derive(Debug, thiserror::Error)]
#[error("scripted {0:?}")]
struct ScriptedError(ErrorKind);
impl DeviceError for ScriptedError {
    fn kind(&self) -> ErrorKind {
        self.0
    }
}

impl HapticDevice for Scripted {
    type Error = ScriptedError;
    fn capabilities(&self) -> Capabilities {
        Capabilities {
            model: "scripted".into(),
            nominal_max_force_n: 3.3,
            continuous_max_force_n: 1.0,
            workspace: Workspace {
                min: Point::new(-1.0, -1.0, -1.0),
                max: Point::new(1.0, 1.0, 1.0),
            },
            nominal_rate_hz: 1000.0,
        }
    }
    fn enable(&mut self) -> Result<(), ScriptedError> {
        Ok(())
    }
    fn disable(&mut self) -> Result<(), ScriptedError> {
        self.disabled = true;
        Ok(())
    }
    fn read(&mut self) -> Result<DeviceSample, ScriptedError> {
        self.reads += 1;
        if self.panic_at == Some(self.reads) {
            panic!("scripted panic in the device backend");
        }
        if let Some((n, flag)) = &self.stop_at {
            if self.reads == *n {
                flag.store(true, Ordering::SeqCst);
            }
        }
        if let Some((n, kind)) = self.fail_at {
            if self.reads >= n {
                return Err(ScriptedError(kind));
            }
        }
        let stale = self.stale_after.is_some_and(|n| self.reads > n);
        let now = self.clock.now();
        let angle = self.reads as f64 * self.step_m / 0.05;
        Ok(DeviceSample {
            position: Point::new(0.05 * angle.cos(), 0.05 * angle.sin(), 0.0),
            velocity: Some(Vector::zeros()),
            buttons: 0,
            timestamp: if stale {
                Duration::from_millis(self.stale_after.unwrap_or(0))
            } else {
                now
            },
        })
    }
    fn command_force(&mut self, force_n: Vector) -> Result<(), ScriptedError> {
        self.last_force = force_n;
        self.max_force = self.max_force.max(force_n.norm());
        Ok(())
    }
}

fn run_scripted(
    device: Scripted,
    clock: FakeClock,
    stop: Arc<AtomicBool>,
) -> (vguide_device::servo::LoopReport, Scripted) {
    run_scripted_until(device, clock, stop, None)
}

fn run_scripted_until(
    device: Scripted,
    clock: FakeClock,
    stop: Arc<AtomicBool>,
    end_at_s: Option<f64>,
) -> (vguide_device::servo::LoopReport, Scripted) {
    // The 0.4 N push engages (below the 0.5 N threshold) and ramps in over 0.5 s.
    let safety = SafetyConfig {
        engage_threshold_n: 0.5,
        ..SafetyConfig::default()
    };
    let supervisor = Supervisor::new(safety, 1000.0, 3.3).unwrap();
    let config = LoopConfig {
        ticks: Some(5000),
        end_at_s,
        ..LoopConfig::default()
    };
    let mut servo =
        ServoLoop::new(device, pushing_controller(), supervisor, clock, config).with_stop(stop);
    let report = servo.run_guarded();
    (report, servo.device)
}

/// A controller that asks for a steady 0.4 N push along the path from a resting device (the
/// impedance fixture without speed guidance), so the device is really asked for force.
fn pushing_controller() -> Controller {
    let push = Fixture::Impedance(SpeedLoopParams {
        speed_guidance: false,
        k_pf: 0.0,
        f_push: 0.4,
    });
    vguide_testkit::ControllerBuilder::circle(0.05)
        .fixture(push)
        .end_ramp(0.0)
        .build()
}

/// The device was pushed with about 0.4 N, then left at exactly zero and disabled.
fn ended_at_zero_after_pushing(device: &Scripted) {
    assert!(
        (device.max_force - 0.4).abs() < 1e-9,
        "the device was asked for force first: {}",
        device.max_force
    );
    assert_eq!(
        device.last_force,
        Vector::zeros(),
        "the last command is zero"
    );
    assert!(device.disabled, "force output turned off");
}

#[test]
fn reaching_the_duration_ends_with_zero_force_and_the_device_disabled() {
    let clock = FakeClock::new();
    let device = Scripted {
        clock: clock.clone(),
        ..Scripted::default()
    };
    let (report, device) = run_scripted(device, clock, Arc::new(AtomicBool::new(false)));
    assert_eq!(report.stop_reason, "duration reached");
    assert_eq!(report.fault, None);
    ended_at_zero_after_pushing(&device);
}

#[test]
fn reaching_the_path_end_ends_with_zero_force_and_the_device_disabled() {
    let clock = FakeClock::new();
    // 0.1 mm per tick: s passes 0.12 m at the 1200th read, after the push has ramped in.
    let device = Scripted {
        clock: clock.clone(),
        step_m: 1e-4,
        ..Scripted::default()
    };
    let (report, device) =
        run_scripted_until(device, clock, Arc::new(AtomicBool::new(false)), Some(0.12));
    assert_eq!(report.stop_reason, "path end reached");
    assert_eq!(report.fault, None);
    // The tick whose tracked s first reaches 0.12 m is the last (1200 reads, ± the tracker's
    // rounding of one step).
    assert!(
        (1199..=1202).contains(&report.ticks),
        "ended after {} ticks",
        report.ticks
    );
    ended_at_zero_after_pushing(&device);
}

#[test]
fn a_panic_inside_the_loop_still_ends_with_zero_force_and_the_device_disabled() {
    let clock = FakeClock::new();
    let device = Scripted {
        clock: clock.clone(),
        panic_at: Some(1700),
        ..Scripted::default()
    };
    let (report, device) = run_scripted(device, clock, Arc::new(AtomicBool::new(false)));
    assert_eq!(report.stop_reason, "panic");
    assert!(matches!(report.fault, Some(SafetyFault::Stopped { .. })));
    ended_at_zero_after_pushing(&device);
}

#[test]
fn a_stop_request_ends_with_zero_force_and_the_device_disabled() {
    let clock = FakeClock::new();
    let stop = Arc::new(AtomicBool::new(false));
    let device = Scripted {
        clock: clock.clone(),
        stop_at: Some((1500, stop.clone())),
        ..Scripted::default()
    };
    let (report, device) = run_scripted(device, clock, stop);
    assert_eq!(report.stop_reason, "stopped");
    assert_eq!(report.ticks, 1500);
    ended_at_zero_after_pushing(&device);
}

#[test]
fn a_fatal_device_error_mid_run_latches_and_stops_with_zero_force() {
    let clock = FakeClock::new();
    let device = Scripted {
        clock: clock.clone(),
        fail_at: Some((1200, ErrorKind::Fatal)),
        ..Scripted::default()
    };
    let (report, device) = run_scripted(device, clock, Arc::new(AtomicBool::new(false)));
    assert_eq!(report.stop_reason, "fault");
    assert!(matches!(
        report.fault,
        Some(SafetyFault::Device {
            kind: ErrorKind::Fatal,
            ..
        })
    ));
    assert_eq!(report.ticks, 1200, "the faulting tick is the last");
    ended_at_zero_after_pushing(&device);
}

#[test]
fn a_device_that_stops_updating_trips_the_watchdog() {
    let clock = FakeClock::new();
    let device = Scripted {
        clock: clock.clone(),
        stale_after: Some(1000),
        ..Scripted::default()
    };
    let (report, device) = run_scripted(device, clock, Arc::new(AtomicBool::new(false)));
    assert!(
        matches!(report.fault, Some(SafetyFault::Watchdog { .. })),
        "{:?}",
        report.fault
    );
    // Sample frozen at tick 1000 (t = 1.0 s): the watchdog trips 30 ms later.
    assert!(
        (1030..=1032).contains(&report.ticks),
        "tripped at tick {}",
        report.ticks
    );
    ended_at_zero_after_pushing(&device);
}

#[test]
fn recoverable_device_errors_are_counted_and_the_loop_goes_on() {
    let clock = FakeClock::new();
    let device = Scripted {
        clock: clock.clone(),
        fail_at: Some((4990, ErrorKind::Recoverable)),
        ..Scripted::default()
    };
    let (report, _) = run_scripted(device, clock, Arc::new(AtomicBool::new(false)));
    assert_eq!(report.stop_reason, "duration reached");
    assert_eq!(report.recoverable_errors, 11);
    assert!(report.fault.is_none());
}
