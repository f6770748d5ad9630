//! How a session's ticks are driven, as one abstraction over the two ways devices need:
//! vguide's own deadline loop (the simulator, Force Dimension) or the vendor's scheduler
//! callback (OpenHaptics runs each tick inside its HD scheduler). Either way the loop is
//! the same [`ServoLoop`]; only who calls its `tick` differs.

use vguide_crtk::CrtkDevice;
use vguide_device::clock::MonotonicClock;
use vguide_device::device::HapticDevice;
use vguide_device::servo::{LoopReport, ServoLoop};
use vguide_sim::realtime::SimulatedDevice;
use vguide_vendor::forcedimension::DhdDevice;
use vguide_vendor::openhaptics::{self, HdDevice};

/// Who calls the servo tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TickSource {
    /// vguide's own thread, at absolute deadlines.
    DeadlineLoop,
    /// The vendor library's scheduler thread, through a callback.
    VendorScheduler,
}

/// A device a session can drive: how its ticks are driven, and what to say afterwards.
pub trait SessionDevice: HapticDevice + Send + Sized + 'static {
    /// Who calls the tick.
    const TICKS: TickSource;

    /// Runs the loop to its end (duration, stop, fault or panic) and returns the report,
    /// plus lines worth telling the user (vendor warnings). Force is zero and output off
    /// when it returns.
    fn drive(
        servo: ServoLoop<Self, MonotonicClock>,
        rate_hz: f64,
    ) -> Result<(LoopReport, Vec<String>), String>;
}

impl SessionDevice for SimulatedDevice<MonotonicClock> {
    const TICKS: TickSource = TickSource::DeadlineLoop;

    fn drive(
        mut servo: ServoLoop<Self, MonotonicClock>,
        _rate_hz: f64,
    ) -> Result<(LoopReport, Vec<String>), String> {
        Ok((servo.run_guarded(), Vec::new()))
    }
}

impl SessionDevice for HdDevice {
    const TICKS: TickSource = TickSource::VendorScheduler;

    fn drive(
        servo: ServoLoop<Self, MonotonicClock>,
        rate_hz: f64,
    ) -> Result<(LoopReport, Vec<String>), String> {
        openhaptics::run_scheduled(servo, rate_hz)
            .map(|(report, _)| (report, Vec::new()))
            .map_err(|e| e.to_string())
    }
}

impl SessionDevice for DhdDevice {
    const TICKS: TickSource = TickSource::DeadlineLoop;

    fn drive(
        mut servo: ServoLoop<Self, MonotonicClock>,
        _rate_hz: f64,
    ) -> Result<(LoopReport, Vec<String>), String> {
        let report = servo.run_guarded();
        let mut notes = Vec::new();
        if let Some(text) = servo.device.first_error() {
            notes.push(format!("forcedimension: first error: {text}"));
        }
        let (timeguards, saturations) = servo.device.warnings();
        if timeguards + saturations > 0 {
            notes.push(format!(
                "forcedimension: {timeguards} reads returned DHD_TIMEGUARD, {saturations} forces DHD_MOTOR_SATURATED (both successes)"
            ));
        }
        Ok((report, notes))
    }
}

impl SessionDevice for CrtkDevice {
    const TICKS: TickSource = TickSource::DeadlineLoop;

    fn drive(
        mut servo: ServoLoop<Self, MonotonicClock>,
        _rate_hz: f64,
    ) -> Result<(LoopReport, Vec<String>), String> {
        let report = servo.run_guarded();
        let device = &servo.device;
        Ok((
            report,
            vec![device.stats().summary(device.config().namespace())],
        ))
    }
}
