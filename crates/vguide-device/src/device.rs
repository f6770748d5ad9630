//! The hardware abstraction, in the style of `embedded-hal`: a small trait per device with
//! an error type whose [`kind`](DeviceError::kind) says how bad it is.

use std::time::Duration;

use vguide_core::path::{Point, Vector};

/// How serious a device error is; decides what the supervisor does with it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The device keeps working (e.g. a force clipped by the driver): warn and continue.
    Recoverable,
    /// The device cannot be trusted any more (communication lost, motors hot): zero force,
    /// latch.
    Fatal,
    /// No answer in time: treated as a missed sample (the watchdog decides).
    Timeout,
    /// Anything else: treated as fatal.
    Other,
}

/// An error from a device backend.
pub trait DeviceError: std::error::Error + Send + 'static {
    /// How serious it is.
    fn kind(&self) -> ErrorKind;
    /// A short static name for logs and fault messages (a vendor's error constant, say).
    fn code(&self) -> &'static str {
        "device error"
    }
}

/// One reading of the device.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviceSample {
    /// Tool-tip position, m.
    pub position: Point,
    /// Tool-tip velocity where the device measures it, m/s.
    pub velocity: Option<Vector>,
    /// Button bit mask.
    pub buttons: u32,
    /// Monotonic time of the reading.
    pub timestamp: Duration,
}

/// An axis-aligned box, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workspace {
    /// Lower corner, m.
    pub min: Point,
    /// Upper corner, m.
    pub max: Point,
}

/// What a device can do.
#[derive(Debug, Clone, PartialEq)]
pub struct Capabilities {
    /// Model name.
    pub model: String,
    /// Peak force the device is rated for, N.
    pub nominal_max_force_n: f64,
    /// Force it can hold indefinitely, N.
    pub continuous_max_force_n: f64,
    /// Reachable workspace.
    pub workspace: Workspace,
    /// Servo rate the device is built for, Hz.
    pub nominal_rate_hz: f64,
}

/// A force-feedback device.
pub trait HapticDevice {
    /// The backend's error.
    type Error: DeviceError;
    /// What the device can do.
    fn capabilities(&self) -> Capabilities;
    /// Turns force output on.
    fn enable(&mut self) -> Result<(), Self::Error>;
    /// Turns force output off.
    fn disable(&mut self) -> Result<(), Self::Error>;
    /// Reads the current state.
    fn read(&mut self) -> Result<DeviceSample, Self::Error>;
    /// Commands a force, N, held until the next command.
    fn command_force(&mut self, force_n: Vector) -> Result<(), Self::Error>;
    /// The newest round trip of a force command, where the link measures one (a device
    /// over a network that echoes its commands); `None` for devices on a local bus.
    fn round_trip(&self) -> Option<Duration> {
        None
    }
}
