//! The bindings against the test-double vendor libraries, in process: what is read at
//! open (SI units, ratings, workspace), how it reaches the supervisor, the HD scheduler
//! contract and the DHD success codes. One test function: the doubles keep global state,
//! as the real libraries do.

#[path = "support/fakes.rs"]
mod fakes;

use std::time::Duration;

use vguide_core::path::Vector;
use vguide_device::clock::MonotonicClock;
use vguide_device::device::HapticDevice;
use vguide_device::servo::{LoopConfig, ServoLoop};
use vguide_device::supervisor::{SafetyConfig, Supervisor};
use vguide_vendor::forcedimension::{DhdApi, DhdDevice};
use vguide_vendor::openhaptics::{self, HdApi, HdDevice};

fn controller() -> vguide_core::controller::Controller {
    vguide_testkit::ControllerBuilder::circle(0.05).build()
}

#[test]
fn bindings_read_si_ratings_run_in_the_scheduler_and_accept_success_codes() {
    // --- OpenHaptics ---
    let api = HdApi::load(Some(&fakes::fake_hd())).unwrap();
    assert_eq!(api.found_by, "--lib");
    assert!(
        api.path.ends_with("libvguide_fake_hd.so"),
        "{}",
        api.path.display()
    );
    let device = HdDevice::open(api.clone(), None).unwrap();
    let caps = device.capabilities();
    assert_eq!(caps.nominal_max_force_n, 3.3);
    assert_eq!(caps.continuous_max_force_n, 0.88);
    // The double reports [-80, -60, -35, 80, 60, 35] mm: metres here.
    assert!(
        (caps.workspace.min.x + 0.08).abs() < 1e-12 && (caps.workspace.max.z - 0.035).abs() < 1e-12
    );
    assert_eq!(device.info().serial, "FAKE-HD-0001");
    let safety = SafetyConfig {
        max_force_n: 10.0,
        ..SafetyConfig::default()
    };
    let supervisor = Supervisor::new(safety, 1000.0, caps.nominal_max_force_n)
        .unwrap()
        .with_device_limits(caps.continuous_max_force_n, caps.workspace);
    assert_eq!(
        supervisor.force_limit(),
        3.3,
        "the device's rating caps the configured 10 N"
    );
    assert_eq!(supervisor.continuous_limit(), 0.88);

    let config = LoopConfig {
        rate_hz: 1000.0,
        ticks: Some(300),
        ..LoopConfig::default()
    };
    let clock = MonotonicClock {
        spin: Duration::ZERO,
    };
    let servo = ServoLoop::new(device, controller(), supervisor, clock, config);
    let (report, servo) = openhaptics::run_scheduled(servo, 1000.0).unwrap();
    assert_eq!(report.ticks, 300);
    assert_eq!(report.stop_reason, "duration reached");
    assert!(report.fault.is_none(), "{:?}", report.fault);
    assert_eq!(
        servo.device.force_sent(),
        Vector::zeros(),
        "the last frame commands zero"
    );
    // Closing and opening again works (hdDisableDevice released the device).
    drop(servo);
    let again = HdDevice::open(api, None).unwrap();
    drop(again);

    // --- Force Dimension ---
    let api = DhdApi::load(Some(&fakes::fake_dhd())).unwrap();
    assert_eq!(api.device_count(), Some(1));
    let mut d = DhdDevice::open(api, 0, Some(0.004)).unwrap();
    let info = d.info().clone();
    assert_eq!(info.system_type, 60);
    assert_eq!(info.capabilities.nominal_max_force_n, 8.0);
    assert_eq!(info.watchdog_s, Some(0.004), "32 units of 125 µs");
    assert!((info.capabilities.workspace.max.x - 0.04).abs() < 1e-12);
    d.enable().unwrap();
    let first = d.read().unwrap();
    assert!(
        (first.position.x - 0.03).abs() < 1e-3,
        "starts at (0.03, 0, 0) m: {:?}",
        first.position
    );
    // A read straight after returns DHD_TIMEGUARD (a success): counted, not an error.
    d.read().unwrap();
    // 10 N is clipped by the device (DHD_MOTOR_SATURATED): a success, counted.
    d.command_force(Vector::new(10.0, 0.0, 0.0)).unwrap();
    let (timeguards, saturations) = d.warnings();
    assert!(timeguards >= 1, "timeguards {timeguards}");
    assert_eq!(saturations, 1);
    d.command_force(Vector::zeros()).unwrap();
    assert!(d.first_error().is_none());
}
