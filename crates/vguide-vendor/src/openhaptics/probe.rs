//! What `vguide devices` learns of the HD backend, and its zero-force check.

use std::ffi::c_void;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use vguide_core::path::Vector;
use vguide_device::clock::{Clock, MonotonicClock};
use vguide_device::device::HapticDevice;

use crate::error::VendorError;

use super::*;

/// What `vguide devices` shows for the HD backend.
#[derive(Debug, Clone)]
pub struct HdProbe {
    /// The library and how it was found.
    pub library: PathBuf,
    /// How it was found.
    pub found_by: String,
    /// The default device, or why it did not answer.
    pub device: Result<HdDeviceInfo, String>,
    /// With `--check`: (ticks, achieved rate Hz) of a zero-force run.
    pub check: Option<Result<(u64, f64), String>>,
}

/// Loads the library, opens the default device, and with `check_seconds` runs that long
/// of zero-force servo inside the scheduler, counting frames.
pub fn probe(explicit: Option<&Path>, check_seconds: Option<f64>) -> Result<HdProbe, VendorError> {
    let api = HdApi::load(explicit)?;
    let library = api.path.clone();
    let found_by = api.found_by.clone();
    let device = match HdDevice::open(api.clone(), None) {
        Ok(d) => d,
        Err(e) => {
            return Ok(HdProbe {
                library,
                found_by,
                device: Err(e.to_string()),
                check: None,
            });
        }
    };
    let info = device.info().clone();
    let check = check_seconds.map(|s| zero_force_check(device, s));
    Ok(HdProbe {
        library,
        found_by,
        device: Ok(info),
        check,
    })
}

pub(super) struct CheckState {
    pub(super) device: HdDevice,
    pub(super) frames: u64,
    pub(super) stop: Arc<AtomicBool>,
    pub(super) error: Option<HdError>,
}

pub(super) unsafe extern "C" fn check_callback(data: *mut c_void) -> u32 {
    // SAFETY: as in servo_callback: owned by zero_force_check until unscheduled.
    let s = unsafe { &mut *(data as *mut CheckState) };
    s.device.begin_frame();
    let read = s.device.read();
    let _ = s.device.command_force(Vector::zeros());
    s.device.end_frame();
    if let Err(e) = read {
        s.error.get_or_insert(e);
    }
    s.frames += 1;
    if s.stop.load(Ordering::Acquire) || s.error.is_some() {
        HD_CALLBACK_DONE
    } else {
        HD_CALLBACK_CONTINUE
    }
}

pub(super) fn zero_force_check(device: HdDevice, seconds: f64) -> Result<(u64, f64), String> {
    let api = device.api.clone();
    let stop = Arc::new(AtomicBool::new(false));
    let raw = Box::into_raw(Box::new(CheckState {
        device,
        frames: 0,
        stop: stop.clone(),
        error: None,
    }));
    let rate = 1000;
    // SAFETY: `raw` lives until reclaimed after the scheduler stopped.
    let handle = unsafe {
        (api.schedule_asynchronous)(
            check_callback,
            raw as *mut c_void,
            HD_MAX_SCHEDULER_PRIORITY,
        )
    };
    // SAFETY: scheduler control calls.
    unsafe {
        (api.set_scheduler_rate)(rate);
        (api.start_scheduler)();
    }
    let clock = MonotonicClock {
        spin: Duration::ZERO,
    };
    let start = clock.now();
    std::thread::sleep(Duration::from_secs_f64(seconds));
    stop.store(true, Ordering::Release);
    // SAFETY: stop (joins the scheduler thread), then unschedule.
    unsafe {
        (api.stop_scheduler)();
        (api.unschedule)(handle);
    }
    let elapsed = clock.now().saturating_sub(start).as_secs_f64();
    // SAFETY: no longer used by the scheduler.
    let state = unsafe { Box::from_raw(raw) };
    if let Some(e) = state.error {
        return Err(format!("{e}: {}", api.error_string(e.code)));
    }
    Ok((state.frames, state.frames as f64 / elapsed))
}
