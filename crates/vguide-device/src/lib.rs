//! # vguide-device
//!
//! Haptic devices behind a small trait ([`device::HapticDevice`], errors with a
//! [`kind`](device::DeviceError::kind)), the [safety supervisor](supervisor) that wraps any
//! of them, the [real-time servo loop](servo) with its [statistics](stats), the [clocks](clock)
//! (monotonic with absolute deadlines, and a fake one for tests), the one
//! [tick record](record) with its column list, the lock-free [latest-state snapshot](snapshot),
//! [commands](command) applied at tick boundaries and [bumpless](bumpless) changes, and a lock-free
//! [force cell](probe) for a hand force measured beside the device. It depends on
//! `vguide-core` only: the simulated device lives with the simulator (`vguide-sim`).

pub mod bumpless;
pub mod clock;
pub mod command;
pub mod device;
pub mod passivity;
pub mod probe;
pub mod record;
pub mod rt;
pub mod safety;
pub mod servo;
pub mod slave;
pub mod snapshot;
pub mod stats;
pub mod supervisor;
