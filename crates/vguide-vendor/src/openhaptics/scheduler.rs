//! The servo loop inside the HD scheduler: vguide's tick runs in an
//! `hdScheduleAsynchronous` callback between `hdBeginFrame` and `hdEndFrame`.

use std::ffi::{c_ulong, c_void};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use vguide_core::path::Vector;
use vguide_device::clock::{Clock, MonotonicClock};
use vguide_device::device::HapticDevice;
use vguide_device::servo::{LoopReport, ServoLoop};

use crate::error::VendorError;

use super::*;

pub(super) struct CallbackState {
    pub(super) servo: ServoLoop<HdDevice, MonotonicClock>,
    pub(super) done: Arc<AtomicBool>,
    pub(super) first: Option<Duration>,
    pub(super) last: Duration,
    pub(super) reason: Option<&'static str>,
    pub(super) panicked: bool,
}

impl CallbackState {
    /// One scheduler tick: frame, vguide tick, frame end. Returns whether to continue.
    pub(super) fn step(&mut self) -> bool {
        let now = self.servo.clock().now();
        self.first.get_or_insert(now);
        self.last = now;
        self.servo.device.begin_frame();
        self.servo.tick();
        let reason = self.servo.stop_reason();
        if reason.is_some() {
            // The last frame commands zero force.
            let _ = self.servo.device.command_force(Vector::zeros());
        }
        self.servo.device.end_frame();
        match reason {
            Some(r) => {
                self.reason = Some(r);
                false
            }
            None => true,
        }
    }
}

pub(super) unsafe extern "C" fn servo_callback(data: *mut c_void) -> u32 {
    // SAFETY: `data` is the CallbackState that run_scheduled owns until the scheduler has
    // stopped and the callback is unscheduled; only this callback touches it meanwhile.
    let state = unsafe { &mut *(data as *mut CallbackState) };
    let go_on = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| state.step()));
    match go_on {
        Ok(true) => HD_CALLBACK_CONTINUE,
        Ok(false) => {
            state.done.store(true, Ordering::Release);
            HD_CALLBACK_DONE
        }
        Err(_) => {
            // Zero force in this frame, close it, and stop; a panic must not unwind into C.
            let device = &mut state.servo.device;
            if !device.in_frame {
                device.begin_frame();
            }
            let _ = device.command_force(Vector::zeros());
            device.end_frame();
            state.panicked = true;
            state.reason = Some("panic");
            state.done.store(true, Ordering::Release);
            HD_CALLBACK_DONE
        }
    }
}

/// Runs `servo` inside the HD scheduler at `rate_hz` until it stops (duration, stop flag
/// or fault), then stops the scheduler, zeroes force and turns force output off.
/// Returns the report and the loop (with its device and supervisor) for inspection.
pub fn run_scheduled(
    servo: ServoLoop<HdDevice, MonotonicClock>,
    rate_hz: f64,
) -> Result<(LoopReport, ServoLoop<HdDevice, MonotonicClock>), VendorError> {
    let api = servo.device.api.clone();
    let done = Arc::new(AtomicBool::new(false));
    let mut state = Box::new(CallbackState {
        servo,
        done: done.clone(),
        first: None,
        last: Duration::ZERO,
        reason: None,
        panicked: false,
    });
    state.servo.begin();
    let fail = |call: &'static str, e: HdErrorInfo| VendorError::Vendor {
        backend: "openhaptics",
        call,
        message: api.describe(&e),
    };
    let raw = Box::into_raw(state);
    // SAFETY: `raw` stays valid until it is reclaimed below, after the scheduler stopped
    // and the callback was unscheduled.
    let handle = unsafe {
        (api.schedule_asynchronous)(
            servo_callback,
            raw as *mut c_void,
            HD_MAX_SCHEDULER_PRIORITY,
        )
    };
    let reclaim = |raw: *mut CallbackState| {
        // SAFETY: created by Box::into_raw above and no longer used by the scheduler.
        unsafe { Box::from_raw(raw) }
    };
    if let Some(e) = api.pop_error() {
        let mut state = reclaim(raw);
        state
            .servo
            .finish("hdScheduleAsynchronous failed", 0.0, 0, 0);
        return Err(fail("hdScheduleAsynchronous", e));
    }
    // SAFETY: plain calls into the scheduler.
    unsafe { (api.set_scheduler_rate)(rate_hz.round() as c_ulong) };
    if let Some(e) = api.pop_error() {
        // SAFETY: the callback was scheduled and the scheduler never started.
        unsafe { (api.unschedule)(handle) };
        let mut state = reclaim(raw);
        state.servo.finish("hdSetSchedulerRate failed", 0.0, 0, 0);
        return Err(fail("hdSetSchedulerRate", e));
    }
    // SAFETY: starts the vendor's servo thread, which calls servo_callback.
    unsafe { (api.start_scheduler)() };
    if let Some(e) = api.pop_error() {
        // SAFETY: stop whatever started, then drop the callback.
        unsafe {
            (api.stop_scheduler)();
            (api.unschedule)(handle);
        }
        let mut state = reclaim(raw);
        state.servo.finish("hdStartScheduler failed", 0.0, 0, 0);
        return Err(fail("hdStartScheduler", e));
    }
    while !done.load(Ordering::Acquire) {
        std::thread::sleep(Duration::from_millis(2));
    }
    // SAFETY: stop the scheduler thread (it joins), then remove the callback.
    unsafe {
        (api.stop_scheduler)();
        (api.unschedule)(handle);
    }
    let mut state = reclaim(raw);
    let elapsed = state
        .first
        .map_or(0.0, |f| state.last.saturating_sub(f).as_secs_f64());
    let reason = state.reason.unwrap_or("stopped");
    if state.panicked {
        state
            .servo
            .supervisor
            .latch(vguide_device::supervisor::SafetyFault::Stopped {
                why: "panic in the servo loop",
            });
    }
    let report = state.servo.finish(reason, elapsed, 0, 0);
    Ok((report, state.servo))
}
