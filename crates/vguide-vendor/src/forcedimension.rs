//! Force Dimension DHD (`libdhd.so`): omega, sigma, delta, lambda and the Novint Falcon.
//!
//! DHD has no scheduler of its own: vguide's [`ServoLoop::run`](vguide_device::servo::ServoLoop::run)
//! drives it from its real-time thread. Every device call passes the device ID explicitly
//! (its default of −1 exists only in C++). Units are m and N at the library already.

use std::ffi::{CStr, c_char, c_double, c_int, c_uchar, c_uint, c_void};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use libloading::Library;
use vguide_core::path::{Point, Vector};
use vguide_device::clock::{Clock, MonotonicClock};
use vguide_device::device::{
    Capabilities, DeviceError, DeviceSample, ErrorKind, HapticDevice, Workspace,
};

use crate::error::VendorError;
use crate::loader::{self, Backend, Resolver};

/// `DHD_ON`.
pub const DHD_ON: c_uchar = 1;
/// `DHD_OFF`.
pub const DHD_OFF: c_uchar = 0;
/// `DHD_TIMEGUARD`: a success; the reading is the previous one (called too soon).
pub const DHD_TIMEGUARD: c_int = 1;
/// `DHD_MOTOR_SATURATED`: a success; the force was clipped.
pub const DHD_MOTOR_SATURATED: c_int = 2;
/// Device type of the Novint Falcon.
pub const DHD_DEVICE_FALCON: c_int = 60;
/// Device type of the omega.3.
pub const DHD_DEVICE_OMEGA3: c_int = 33;

type GetVec3 = unsafe extern "C" fn(*mut c_double, *mut c_double, *mut c_double, c_char) -> c_int;

/// The DHD functions vguide calls, resolved from the library.
pub struct DhdApi {
    _library: Library,
    /// The library file.
    pub path: PathBuf,
    /// How it was found.
    pub found_by: String,
    open: unsafe extern "C" fn() -> c_int,
    /// `dhdOpenID`, for devices after the first.
    open_id: Option<unsafe extern "C" fn(c_char) -> c_int>,
    /// `dhdGetDeviceCount`.
    get_device_count: Option<unsafe extern "C" fn() -> c_int>,
    close: unsafe extern "C" fn(c_char) -> c_int,
    get_position: GetVec3,
    get_linear_velocity: GetVec3,
    set_force: unsafe extern "C" fn(c_double, c_double, c_double, c_char) -> c_int,
    enable_force: unsafe extern "C" fn(c_uchar, c_char) -> c_int,
    get_button_mask: unsafe extern "C" fn(c_char) -> c_uint,
    error_get_last_str: unsafe extern "C" fn() -> *const c_char,
    get_system_name: unsafe extern "C" fn(c_char) -> *const c_char,
    /// `dhdGetSystemType`.
    get_system_type: Option<unsafe extern "C" fn(c_char) -> c_int>,
    get_com_freq: unsafe extern "C" fn(c_char) -> c_double,
    /// `int dhdSetWatchdog(unsigned char val, char ID)` (SDK 3.3.2 on); absent in older SDKs.
    set_watchdog: Option<unsafe extern "C" fn(c_uchar, c_char) -> c_int>,
}

impl DhdApi {
    /// Finds and loads `libdhd.so` and resolves every function (`dhdOpenID`,
    /// `dhdGetDeviceCount`, `dhdGetSystemType` and the watchdog are optional).
    pub fn load(explicit: Option<&Path>) -> Result<Arc<Self>, VendorError> {
        let loaded = loader::open(Backend::ForceDimension, explicit)?;
        let mut r = Resolver::new(&loaded.library);
        // SAFETY: each type is the function's C signature from dhdc.h
        // (as public code that uses the vendor headers declares them); the C calling convention on Linux.
        let f = unsafe {
            (
                r.get("dhdOpen"),
                r.optional("dhdOpenID"),
                r.get("dhdClose"),
                r.get("dhdGetPosition"),
                r.get("dhdGetLinearVelocity"),
                r.get("dhdSetForce"),
                r.get("dhdEnableForce"),
                r.get("dhdGetButtonMask"),
                r.get("dhdErrorGetLastStr"),
                r.get("dhdGetSystemName"),
                r.optional("dhdGetSystemType"),
                r.get("dhdGetComFreq"),
                r.optional("dhdSetWatchdog"),
                r.optional("dhdGetDeviceCount"),
            )
        };
        r.finish(Backend::ForceDimension, &loaded.path)?;
        let path = loader::file_of(f.0.map_or(std::ptr::null(), |p| p as *const c_void))
            .unwrap_or(loaded.path);
        let path_for_errors = path.clone();
        let build = move || -> Option<Self> {
            Some(Self {
                _library: loaded.library,
                path,
                found_by: loaded.found_by,
                open: f.0?,
                open_id: f.1,
                get_device_count: f.13,
                close: f.2?,
                get_position: f.3?,
                get_linear_velocity: f.4?,
                set_force: f.5?,
                enable_force: f.6?,
                get_button_mask: f.7?,
                error_get_last_str: f.8?,
                get_system_name: f.9?,
                get_system_type: f.10,
                get_com_freq: f.11?,
                set_watchdog: f.12,
            })
        };
        loader::assembled(Backend::ForceDimension, &path_for_errors, build()).map(Arc::new)
    }

    /// The calling thread's last error text (`dhdErrorGetLastStr`).
    pub fn last_error(&self) -> String {
        // SAFETY: returns a NUL-terminated string owned by the library, or NULL.
        let p = unsafe { (self.error_get_last_str)() };
        if p.is_null() {
            "(no text)".into()
        } else {
            // SAFETY: non-null, NUL-terminated.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    }

    /// Devices connected (`dhdGetDeviceCount`), if the SDK has the call.
    pub fn device_count(&self) -> Option<i32> {
        // SAFETY: no arguments.
        self.get_device_count.map(|f| unsafe { f() })
    }
}

/// An error from a DHD call that returned −1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DhdError {
    /// The call.
    pub call: &'static str,
    /// How serious: a call that failed on an open device is a lost device (fatal); the
    /// error numbers are not stable across SDK versions, so they are not used.
    pub kind: ErrorKind,
}

impl std::fmt::Display for DhdError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} returned -1", self.call)
    }
}

impl std::error::Error for DhdError {}

impl DeviceError for DhdError {
    fn kind(&self) -> ErrorKind {
        self.kind
    }
    fn code(&self) -> &'static str {
        self.call
    }
}

/// What `dhdOpenID` and the device say.
#[derive(Debug, Clone, PartialEq)]
pub struct DhdDeviceInfo {
    /// Device index.
    pub id: i32,
    /// `dhdGetSystemName`.
    pub name: String,
    /// `dhdGetSystemType`.
    pub system_type: i32,
    /// Ratings and workspace, SI (from the device type; DHD does not report them).
    pub capabilities: Capabilities,
    /// Where the ratings came from.
    pub ratings_source: &'static str,
    /// The firmware watchdog was set, to this many seconds.
    pub watchdog_s: Option<f64>,
}

/// An open DHD device.
pub struct DhdDevice {
    api: Arc<DhdApi>,
    id: c_char,
    info: DhdDeviceInfo,
    clock: MonotonicClock,
    first_error: Option<String>,
    timeguards: u64,
    saturations: u64,
}

/// Ratings by device type. The Falcon's come from CHAI3D's `CDeltaDevices.cpp` (8 N,
/// radius 0.04 m); other types are not known here, and the configured force limit applies.
fn ratings(system_type: c_int) -> (f64, f64, &'static str) {
    match system_type {
        DHD_DEVICE_FALCON => (8.0, 0.04, "Novint Falcon figures from CHAI3D"),
        _ => (
            f64::NAN,
            f64::NAN,
            "not reported by DHD; the configured force limit applies",
        ),
    }
}

impl DhdDevice {
    /// Opens device `index` (`dhdOpenID`), reads its name and type, and where the SDK has
    /// it sets the firmware watchdog to `watchdog_s` (rounded to 125 µs units, 1–255).
    pub fn open(
        api: Arc<DhdApi>,
        index: i32,
        watchdog_s: Option<f64>,
    ) -> Result<Self, VendorError> {
        let index = c_char::try_from(index).map_err(|_| VendorError::NoDevice {
            backend: "forcedimension",
            detail: format!("device index {index} is out of range 0..127"),
        })?;
        let id = match (index, api.open_id) {
            // SAFETY: no arguments: the first device.
            (0, _) => unsafe { (api.open)() },
            // SAFETY: plain call with an explicit index.
            (_, Some(open_id)) => unsafe { open_id(index) },
            (_, None) => {
                return Err(VendorError::NoDevice {
                    backend: "forcedimension",
                    detail: format!("device {index}: this SDK has no dhdOpenID"),
                });
            }
        };
        if id < 0 {
            return Err(VendorError::NoDevice {
                backend: "forcedimension",
                detail: format!(
                    "opening device {index} returned -1: {}. On Linux check the USB connection and the udev rules (docs/devices.md)",
                    api.last_error()
                ),
            });
        }
        let id = id as c_char;
        // SAFETY: valid ID.
        let name_ptr = unsafe { (api.get_system_name)(id) };
        let name = if name_ptr.is_null() {
            "Force Dimension device".to_string()
        } else {
            // SAFETY: non-null, NUL-terminated.
            unsafe { CStr::from_ptr(name_ptr) }
                .to_string_lossy()
                .into_owned()
        };
        // SAFETY: valid ID.
        let system_type = api.get_system_type.map_or(-1, |f| unsafe { f(id) });
        let (max_force, radius, source) = ratings(system_type);
        let mut watchdog_set = None;
        if let (Some(set), Some(seconds)) = (api.set_watchdog, watchdog_s) {
            let units = (seconds / 125e-6).round().clamp(1.0, 255.0) as c_uchar;
            // SAFETY: valid ID; the firmware watchdog in 125 µs units.
            if unsafe { set(units, id) } == 0 {
                watchdog_set = Some(f64::from(units) * 125e-6);
            }
        }
        let workspace = if radius.is_finite() {
            Workspace {
                min: Point::new(-radius, -radius, -radius),
                max: Point::new(radius, radius, radius),
            }
        } else {
            Workspace {
                min: Point::new(f64::NAN, f64::NAN, f64::NAN),
                max: Point::new(f64::NAN, f64::NAN, f64::NAN),
            }
        };
        Ok(Self {
            info: DhdDeviceInfo {
                id: i32::from(id),
                name: name.clone(),
                system_type,
                capabilities: Capabilities {
                    model: name,
                    nominal_max_force_n: max_force,
                    continuous_max_force_n: max_force,
                    workspace,
                    // SAFETY: valid ID; kHz.
                    nominal_rate_hz: 1000.0,
                },
                ratings_source: source,
                watchdog_s: watchdog_set,
            },
            api,
            id,
            clock: MonotonicClock {
                spin: Duration::ZERO,
            },
            first_error: None,
            timeguards: 0,
            saturations: 0,
        })
    }

    /// Name, type and ratings.
    pub fn info(&self) -> &DhdDeviceInfo {
        &self.info
    }

    /// The vendor's text for the first failed call, if any (the one that caused a fault;
    /// later calls on a lost device fail too).
    pub fn first_error(&self) -> Option<&str> {
        self.first_error.as_deref()
    }

    /// Reads that returned `DHD_TIMEGUARD` and forces that returned `DHD_MOTOR_SATURATED`.
    pub fn warnings(&self) -> (u64, u64) {
        (self.timeguards, self.saturations)
    }

    /// The communication rate the SDK measures, Hz (`dhdGetComFreq` × 1000).
    pub fn com_rate_hz(&self) -> f64 {
        // SAFETY: valid ID; kHz.
        unsafe { (self.api.get_com_freq)(self.id) * 1000.0 }
    }

    fn failed(&mut self, call: &'static str) -> DhdError {
        // Only on the error path: fetching the text allocates.
        if self.first_error.is_none() {
            self.first_error = Some(format!("{call}: {}", self.api.last_error()));
        }
        DhdError {
            call,
            kind: ErrorKind::Fatal,
        }
    }
}

impl Drop for DhdDevice {
    fn drop(&mut self) {
        // SAFETY: valid ID; zero force, force off, close.
        unsafe {
            (self.api.set_force)(0.0, 0.0, 0.0, self.id);
            (self.api.enable_force)(DHD_OFF, self.id);
            (self.api.close)(self.id);
        }
    }
}

impl HapticDevice for DhdDevice {
    type Error = DhdError;

    fn capabilities(&self) -> Capabilities {
        self.info.capabilities.clone()
    }

    fn enable(&mut self) -> Result<(), DhdError> {
        // SAFETY: valid ID.
        if unsafe { (self.api.enable_force)(DHD_ON, self.id) } < 0 {
            return Err(self.failed("dhdEnableForce"));
        }
        Ok(())
    }

    fn disable(&mut self) -> Result<(), DhdError> {
        // SAFETY: valid ID.
        if unsafe { (self.api.enable_force)(DHD_OFF, self.id) } < 0 {
            return Err(self.failed("dhdEnableForce"));
        }
        Ok(())
    }

    fn read(&mut self) -> Result<DeviceSample, DhdError> {
        let (mut x, mut y, mut z) = (0.0, 0.0, 0.0);
        // SAFETY: three valid out-pointers and the explicit ID.
        let r = unsafe { (self.api.get_position)(&mut x, &mut y, &mut z, self.id) };
        if r < 0 {
            return Err(self.failed("dhdGetPosition"));
        }
        if r == DHD_TIMEGUARD {
            self.timeguards += 1;
        }
        let (mut vx, mut vy, mut vz) = (0.0, 0.0, 0.0);
        // SAFETY: as above.
        let rv = unsafe { (self.api.get_linear_velocity)(&mut vx, &mut vy, &mut vz, self.id) };
        if rv < 0 {
            return Err(self.failed("dhdGetLinearVelocity"));
        }
        // SAFETY: valid ID.
        let buttons = unsafe { (self.api.get_button_mask)(self.id) };
        Ok(DeviceSample {
            position: Point::new(x, y, z),
            velocity: Some(Vector::new(vx, vy, vz)),
            buttons,
            timestamp: self.clock.now(),
        })
    }

    fn command_force(&mut self, f: Vector) -> Result<(), DhdError> {
        // SAFETY: valid ID.
        let r = unsafe { (self.api.set_force)(f.x, f.y, f.z, self.id) };
        if r < 0 {
            return Err(self.failed("dhdSetForce"));
        }
        if r == DHD_MOTOR_SATURATED {
            self.saturations += 1;
        }
        Ok(())
    }
}

/// What `vguide devices` shows for the DHD backend.
#[derive(Debug, Clone)]
pub struct DhdProbe {
    /// The library.
    pub library: PathBuf,
    /// How it was found.
    pub found_by: String,
    /// Each device, or why none answered.
    pub devices: Result<Vec<DhdDeviceInfo>, String>,
    /// With `--check` on the first device: (ticks, achieved rate Hz, SDK com rate Hz).
    pub check: Option<Result<(u64, f64, f64), String>>,
}

/// Loads the library, lists the devices, and with `check_seconds` runs that long of
/// zero-force servo on the first at 1 kHz on vguide's clock.
pub fn probe(explicit: Option<&Path>, check_seconds: Option<f64>) -> Result<DhdProbe, VendorError> {
    let api = DhdApi::load(explicit)?;
    let library = api.path.clone();
    let found_by = api.found_by.clone();
    // Without dhdGetDeviceCount, try the first device.
    let count = api.device_count().unwrap_or(1);
    if count <= 0 {
        return Ok(DhdProbe {
            library,
            found_by,
            devices: Err(format!(
                "dhdGetDeviceCount returned {count}: {}",
                api.last_error()
            )),
            check: None,
        });
    }
    let mut devices = Vec::new();
    let mut check = None;
    for index in 0..count.min(16) {
        match DhdDevice::open(api.clone(), index, None) {
            Ok(mut d) => {
                devices.push(d.info().clone());
                if index == 0 {
                    if let Some(seconds) = check_seconds {
                        check = Some(zero_force_check(&mut d, seconds));
                    }
                }
            }
            Err(e) => {
                return Ok(DhdProbe {
                    library,
                    found_by,
                    devices: Err(e.to_string()),
                    check: None,
                });
            }
        }
    }
    Ok(DhdProbe {
        library,
        found_by,
        devices: Ok(devices),
        check,
    })
}

fn zero_force_check(d: &mut DhdDevice, seconds: f64) -> Result<(u64, f64, f64), String> {
    let clock = MonotonicClock {
        spin: Duration::from_micros(50),
    };
    d.enable()
        .map_err(|e| format!("{e}: {}", d.first_error().unwrap_or("")))?;
    let start = clock.now();
    let period = Duration::from_millis(1);
    let mut deadline = start;
    let mut ticks = 0u64;
    while clock.now().saturating_sub(start).as_secs_f64() < seconds {
        clock.sleep_until(deadline);
        d.read()
            .map_err(|e| format!("{e}: {}", d.first_error().unwrap_or("")))?;
        d.command_force(Vector::zeros())
            .map_err(|e| format!("{e}: {}", d.first_error().unwrap_or("")))?;
        ticks += 1;
        deadline += period;
    }
    let elapsed = clock.now().saturating_sub(start).as_secs_f64();
    let com = d.com_rate_hz();
    let _ = d.disable();
    Ok((ticks, ticks as f64 / elapsed, com))
}
