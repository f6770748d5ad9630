//! The HD API's C ABI: constants, `HDErrorInfo`, and the functions vguide resolves.

use std::ffi::{CStr, c_char, c_ulong, c_void};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use libloading::Library;

use vguide_device::device::{DeviceError, ErrorKind};

use crate::error::VendorError;
use crate::loader::{self, Backend, Resolver};

use super::*;

/// `HD_CALLBACK_DONE`.
pub const HD_CALLBACK_DONE: u32 = 0;
/// `HD_CALLBACK_CONTINUE`.
pub const HD_CALLBACK_CONTINUE: u32 = 1;
/// `HD_MAX_SCHEDULER_PRIORITY`.
pub const HD_MAX_SCHEDULER_PRIORITY: u16 = 65535;
/// `HD_INVALID_HANDLE`.
pub const HD_INVALID_HANDLE: u32 = 0xFFFF_FFFF;
/// `HD_SUCCESS`.
pub const HD_SUCCESS: u32 = 0;
/// `HD_FORCE_OUTPUT`.
pub const HD_FORCE_OUTPUT: u32 = 0x4000;
/// `HD_CURRENT_BUTTONS`: one HDint bit mask.
pub const HD_CURRENT_BUTTONS: u32 = 0x2000;
/// `HD_CURRENT_POSITION`: 3 × f64, mm.
pub const HD_CURRENT_POSITION: u32 = 0x2050;
/// `HD_CURRENT_VELOCITY`: 3 × f64, mm/s.
pub const HD_CURRENT_VELOCITY: u32 = 0x2051;
/// `HD_CURRENT_FORCE`: 3 × f64, N.
pub const HD_CURRENT_FORCE: u32 = 0x2700;
/// `HD_UPDATE_RATE`, Hz.
pub const HD_UPDATE_RATE: u32 = 0x2600;
/// `HD_NOMINAL_MAX_FORCE`, N.
pub const HD_NOMINAL_MAX_FORCE: u32 = 0x2603;
/// `HD_NOMINAL_MAX_CONTINUOUS_FORCE`, N.
pub const HD_NOMINAL_MAX_CONTINUOUS_FORCE: u32 = 0x2604;
/// `HD_USABLE_WORKSPACE_DIMENSIONS`: min x, y, z, max x, y, z, mm.
pub const HD_USABLE_WORKSPACE_DIMENSIONS: u32 = 0x2551;
/// `HD_DEVICE_MODEL_TYPE` (string).
pub const HD_DEVICE_MODEL_TYPE: u32 = 0x2501;
/// `HD_DEVICE_SERIAL_NUMBER` (string).
pub const HD_DEVICE_SERIAL_NUMBER: u32 = 0x2504;

/// `HDErrorInfo`, returned by value by `hdGetError`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HdErrorInfo {
    /// `errorCode`.
    pub error_code: u32,
    /// `internalErrorCode`.
    pub internal_error_code: i32,
    /// `hHD`.
    pub h_hd: u32,
}

/// `HDSchedulerCallback`.
pub type HdCallback = unsafe extern "C" fn(*mut c_void) -> u32;

/// The HD functions vguide calls, resolved from the library.
pub struct HdApi {
    pub(super) _library: Library,
    /// The library file.
    pub path: PathBuf,
    /// How it was found.
    pub found_by: String,
    pub(super) init_device: unsafe extern "C" fn(*const c_char) -> u32,
    pub(super) disable_device: unsafe extern "C" fn(u32),
    pub(super) make_current_device: unsafe extern "C" fn(u32),
    pub(super) begin_frame: unsafe extern "C" fn(u32),
    pub(super) end_frame: unsafe extern "C" fn(u32),
    pub(super) get_error: unsafe extern "C" fn() -> HdErrorInfo,
    pub(super) get_error_string: unsafe extern "C" fn(u32) -> *const c_char,
    pub(super) enable: unsafe extern "C" fn(u32),
    pub(super) disable: unsafe extern "C" fn(u32),
    pub(super) get_doublev: unsafe extern "C" fn(u32, *mut f64),
    pub(super) get_integerv: unsafe extern "C" fn(u32, *mut i32),
    pub(super) set_doublev: unsafe extern "C" fn(u32, *const f64),
    pub(super) get_string: unsafe extern "C" fn(u32) -> *const c_char,
    pub(super) start_scheduler: unsafe extern "C" fn(),
    pub(super) stop_scheduler: unsafe extern "C" fn(),
    pub(super) set_scheduler_rate: unsafe extern "C" fn(c_ulong),
    pub(super) schedule_asynchronous: unsafe extern "C" fn(HdCallback, *mut c_void, u16) -> c_ulong,
    pub(super) unschedule: unsafe extern "C" fn(c_ulong),
}

impl HdApi {
    /// Finds and loads `libHD.so` (see [`loader::open`]) and resolves every function.
    pub fn load(explicit: Option<&Path>) -> Result<Arc<Self>, VendorError> {
        let loaded = loader::open(Backend::OpenHaptics, explicit)?;
        let mut r = Resolver::new(&loaded.library);
        // SAFETY: each type is the function's C signature from the HD headers
        // (as public code that uses the vendor headers declares them); the C calling convention on Linux.
        let api = unsafe {
            (
                r.get("hdInitDevice"),
                r.get("hdDisableDevice"),
                r.get("hdMakeCurrentDevice"),
                r.get("hdBeginFrame"),
                r.get("hdEndFrame"),
                r.get("hdGetError"),
                r.get("hdGetErrorString"),
                r.get("hdEnable"),
                r.get("hdDisable"),
                r.get("hdGetDoublev"),
                r.get("hdGetIntegerv"),
                r.get("hdSetDoublev"),
                r.get("hdGetString"),
                r.get("hdStartScheduler"),
                r.get("hdStopScheduler"),
                r.get("hdSetSchedulerRate"),
                r.get("hdScheduleAsynchronous"),
                r.get("hdUnschedule"),
            )
        };
        r.finish(Backend::OpenHaptics, &loaded.path)?;
        let path = loader::file_of(api.0.map_or(std::ptr::null(), |f| f as *const c_void))
            .unwrap_or(loaded.path);
        let path_for_errors = path.clone();
        let build = move || -> Option<Self> {
            Some(Self {
                _library: loaded.library,
                path,
                found_by: loaded.found_by,
                init_device: api.0?,
                disable_device: api.1?,
                make_current_device: api.2?,
                begin_frame: api.3?,
                end_frame: api.4?,
                get_error: api.5?,
                get_error_string: api.6?,
                enable: api.7?,
                disable: api.8?,
                get_doublev: api.9?,
                get_integerv: api.10?,
                set_doublev: api.11?,
                get_string: api.12?,
                start_scheduler: api.13?,
                stop_scheduler: api.14?,
                set_scheduler_rate: api.15?,
                schedule_asynchronous: api.16?,
                unschedule: api.17?,
            })
        };
        loader::assembled(Backend::OpenHaptics, &path_for_errors, build()).map(Arc::new)
    }

    /// Pops the most recent error, if any (`hdGetError`).
    pub fn pop_error(&self) -> Option<HdErrorInfo> {
        // SAFETY: hdGetError takes no arguments and returns the struct by value.
        let e = unsafe { (self.get_error)() };
        (e.error_code != HD_SUCCESS).then_some(e)
    }

    /// The vendor's text for an error code (`hdGetErrorString`).
    pub fn error_string(&self, code: u32) -> String {
        // SAFETY: returns a static NUL-terminated string or NULL.
        let p = unsafe { (self.get_error_string)(code) };
        c_string(p).unwrap_or_else(|| "(no text)".into())
    }

    /// `name (0xNNNN): vendor text` for an error.
    pub fn describe(&self, e: &HdErrorInfo) -> String {
        format!(
            "{} (0x{:04X}, internal {}): {}",
            error_name(e.error_code),
            e.error_code,
            e.internal_error_code,
            self.error_string(e.error_code)
        )
    }

    pub(super) fn get_string(&self, what: u32) -> Option<String> {
        // SAFETY: returns a NUL-terminated string owned by the library, or NULL.
        c_string(unsafe { (self.get_string)(what) })
    }

    pub(super) fn doubles<const N: usize>(&self, what: u32) -> [f64; N] {
        let mut out = [f64::NAN; N];
        // SAFETY: `out` has room for the parameter's N doubles.
        unsafe { (self.get_doublev)(what, out.as_mut_ptr()) };
        out
    }

    pub(super) fn integer(&self, what: u32) -> i32 {
        let mut out = 0i32;
        // SAFETY: one HDint.
        unsafe { (self.get_integerv)(what, &mut out) };
        out
    }

    /// Drains the error stack, oldest last, returning the most serious error.
    pub(super) fn drain_errors(&self) -> Option<HdError> {
        let mut worst: Option<HdError> = None;
        for _ in 0..64 {
            let Some(info) = self.pop_error() else { break };
            let e = HdError::from_info(info);
            let rank = |k: ErrorKind| match k {
                ErrorKind::Recoverable => 0,
                ErrorKind::Timeout => 1,
                _ => 2,
            };
            if worst
                .as_ref()
                .is_none_or(|w| rank(e.kind()) > rank(w.kind()))
            {
                worst = Some(e);
            }
        }
        worst
    }
}

pub(super) fn c_string(p: *const c_char) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: non-null, NUL-terminated (HD API strings).
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}
