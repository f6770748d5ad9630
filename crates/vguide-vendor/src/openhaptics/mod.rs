//! OpenHaptics HD API (`libHD.so`): PHANToM Omni, 3D Systems Touch.
//!
//! The HD servo loop is the vendor's scheduler: [`run_scheduled`] runs vguide's
//! [`ServoLoop::tick`] inside an `hdScheduleAsynchronous` callback, between `hdBeginFrame`
//! and `hdEndFrame`, so the supervisor's guarantees hold there. Units are mm and N at the
//! library, m inside; the conversion happens here and nowhere else.

mod codes;
mod device;
mod ffi;
mod probe;
mod scheduler;

pub use codes::*;
pub use device::*;
pub use ffi::*;
pub use probe::*;
pub use scheduler::*;
