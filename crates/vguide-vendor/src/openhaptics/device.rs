//! An open HD device behind the `HapticDevice` trait; mm and N at the library, m inside.

use std::ffi::CStr;
use std::sync::Arc;
use std::time::Duration;

use vguide_core::path::{Point, Vector};
use vguide_device::clock::{Clock, MonotonicClock};
use vguide_device::device::{
    Capabilities, DeviceError, DeviceSample, ErrorKind, HapticDevice, Workspace,
};

use crate::error::VendorError;

use super::*;

/// What `hdInitDevice` and the device's parameters say.
#[derive(Debug, Clone, PartialEq)]
pub struct HdDeviceInfo {
    /// `HD_DEVICE_MODEL_TYPE`.
    pub model: String,
    /// `HD_DEVICE_SERIAL_NUMBER`.
    pub serial: String,
    /// Ratings and workspace, SI.
    pub capabilities: Capabilities,
}

/// An open HD device. Reads and force commands go through the current frame.
pub struct HdDevice {
    pub(super) api: Arc<HdApi>,
    pub(super) handle: u32,
    pub(super) info: HdDeviceInfo,
    pub(super) clock: MonotonicClock,
    pub(super) in_frame: bool,
    pub(super) pending: Option<HdError>,
    pub(super) force_sent: Vector,
}

impl HdDevice {
    /// `hdInitDevice(HD_DEFAULT_DEVICE)` (or the named device), then reads the model, serial,
    /// nominal and continuous force and usable workspace.
    pub fn open(api: Arc<HdApi>, name: Option<&CStr>) -> Result<Self, VendorError> {
        // Clear stale errors first.
        while api.pop_error().is_some() {}
        let ptr = name.map_or(std::ptr::null(), CStr::as_ptr);
        // SAFETY: NULL selects the default device; otherwise a NUL-terminated name.
        let handle = unsafe { (api.init_device)(ptr) };
        if let Some(e) = api.pop_error() {
            return Err(VendorError::Vendor {
                backend: "openhaptics",
                call: "hdInitDevice",
                message: format!(
                    "{}. On Linux check the device's driver and permissions, and GTDD_HOME for Touch devices (docs/devices.md)",
                    api.describe(&e)
                ),
            });
        }
        if handle == HD_INVALID_HANDLE {
            return Err(VendorError::NoDevice {
                backend: "openhaptics",
                detail: "hdInitDevice returned HD_INVALID_HANDLE without an error".into(),
            });
        }
        // SAFETY: a valid handle from hdInitDevice.
        unsafe { (api.make_current_device)(handle) };
        let [max_force] = api.doubles::<1>(HD_NOMINAL_MAX_FORCE);
        let [continuous] = api.doubles::<1>(HD_NOMINAL_MAX_CONTINUOUS_FORCE);
        let w = api.doubles::<6>(HD_USABLE_WORKSPACE_DIMENSIONS);
        let rate = api.integer(HD_UPDATE_RATE);
        let model = api.get_string(HD_DEVICE_MODEL_TYPE).unwrap_or_default();
        let serial = api.get_string(HD_DEVICE_SERIAL_NUMBER).unwrap_or_default();
        if let Some(e) = api.pop_error() {
            let message = api.describe(&e);
            // SAFETY: the handle is valid; release it before reporting.
            unsafe { (api.disable_device)(handle) };
            return Err(VendorError::Vendor {
                backend: "openhaptics",
                call: "reading device parameters",
                message,
            });
        }
        let mm = 1e-3;
        let capabilities = Capabilities {
            model: if model.is_empty() {
                "PHANToM (model not reported)".into()
            } else {
                model.clone()
            },
            nominal_max_force_n: max_force,
            continuous_max_force_n: continuous,
            workspace: Workspace {
                min: Point::new(w[0] * mm, w[1] * mm, w[2] * mm),
                max: Point::new(w[3] * mm, w[4] * mm, w[5] * mm),
            },
            nominal_rate_hz: if rate > 0 { f64::from(rate) } else { 1000.0 },
        };
        Ok(Self {
            api,
            handle,
            info: HdDeviceInfo {
                model,
                serial,
                capabilities,
            },
            clock: MonotonicClock {
                spin: Duration::ZERO,
            },
            in_frame: false,
            pending: None,
            force_sent: Vector::zeros(),
        })
    }

    /// Model, serial and ratings.
    pub fn info(&self) -> &HdDeviceInfo {
        &self.info
    }

    /// The API this device uses.
    pub fn api(&self) -> &Arc<HdApi> {
        &self.api
    }

    /// The force last handed to `hdSetDoublev(HD_CURRENT_FORCE)`, N.
    pub fn force_sent(&self) -> Vector {
        self.force_sent
    }

    pub(super) fn begin_frame(&mut self) {
        // SAFETY: valid handle; called from the scheduler thread.
        unsafe { (self.api.begin_frame)(self.handle) };
        self.in_frame = true;
        self.note(self.api.drain_errors());
    }

    pub(super) fn end_frame(&mut self) {
        // SAFETY: as above, closing the frame begun this tick.
        unsafe { (self.api.end_frame)(self.handle) };
        self.in_frame = false;
        self.note(self.api.drain_errors());
    }

    pub(super) fn note(&mut self, e: Option<HdError>) {
        if let Some(e) = e {
            let serious = |x: &HdError| x.kind() != ErrorKind::Recoverable;
            if self
                .pending
                .as_ref()
                .is_none_or(|p| !serious(p) || serious(&e))
            {
                self.pending = Some(e);
            }
        }
    }
}

impl Drop for HdDevice {
    fn drop(&mut self) {
        // SAFETY: valid handle; force output off, then release the device.
        unsafe {
            (self.api.disable)(HD_FORCE_OUTPUT);
            (self.api.disable_device)(self.handle);
        }
    }
}

impl HapticDevice for HdDevice {
    type Error = HdError;

    fn capabilities(&self) -> Capabilities {
        self.info.capabilities.clone()
    }

    fn enable(&mut self) -> Result<(), HdError> {
        // SAFETY: enabling a capability.
        unsafe { (self.api.enable)(HD_FORCE_OUTPUT) };
        self.api.drain_errors().map_or(Ok(()), Err)
    }

    fn disable(&mut self) -> Result<(), HdError> {
        // SAFETY: disabling a capability.
        unsafe { (self.api.disable)(HD_FORCE_OUTPUT) };
        self.api.drain_errors().map_or(Ok(()), Err)
    }

    /// Reports an error raised since the last read (at the end of the previous frame,
    /// say) first, so the supervisor sees it within one tick.
    fn read(&mut self) -> Result<DeviceSample, HdError> {
        if let Some(e) = self.pending.take() {
            return Err(e);
        }
        let p = self.api.doubles::<3>(HD_CURRENT_POSITION);
        let v = self.api.doubles::<3>(HD_CURRENT_VELOCITY);
        let buttons = self.api.integer(HD_CURRENT_BUTTONS);
        if let Some(e) = self.api.drain_errors() {
            return Err(e);
        }
        let mm = 1e-3;
        Ok(DeviceSample {
            position: Point::new(p[0] * mm, p[1] * mm, p[2] * mm),
            velocity: Some(Vector::new(v[0] * mm, v[1] * mm, v[2] * mm)),
            buttons: buttons as u32,
            timestamp: self.clock.now(),
        })
    }

    /// Sets `HD_CURRENT_FORCE` in the current frame. Outside a frame (after the scheduler
    /// stopped) nothing can be sent; force output is turned off by `disable`.
    fn command_force(&mut self, force_n: Vector) -> Result<(), HdError> {
        if !self.in_frame {
            return Ok(());
        }
        let f = [force_n.x, force_n.y, force_n.z];
        // SAFETY: three doubles for HD_CURRENT_FORCE.
        unsafe { (self.api.set_doublev)(HD_CURRENT_FORCE, f.as_ptr()) };
        self.force_sent = force_n;
        self.api.drain_errors().map_or(Ok(()), Err)
    }
}
