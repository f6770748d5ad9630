//! # vguide-device
//!
//! Haptic devices behind a small trait ([`device::HapticDevice`], errors with a
//! [`kind`](device::DeviceError::kind)), the [safety supervisor](supervisor) that wraps any
//! of them, the [real-time servo loop](servo) with its [statistics](stats), the [clocks](clock)
//! (monotonic with absolute deadlines, and a fake one for tests), and a lock-free
//! [force cell](probe) for a hand force measured beside the device. It depends on
//! `vguide-core` only: the simulated device lives with the simulator (`vguide-sim`).

pub mod clock;
pub mod device;
pub mod probe;
pub mod rt;
pub mod servo;
pub mod stats;
pub mod supervisor;
