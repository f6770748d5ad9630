//! # vguide-vendor
//!
//! Real haptic devices behind [`vguide_device::device::HapticDevice`], from the vendors'
//! proprietary libraries loaded at run time (`libloading`), so vguide builds and runs
//! without them:
//!
//! - [`openhaptics`]: 3D Systems OpenHaptics HD API (`libHD.so`): PHANToM Omni, Touch. Its
//!   servo loop is the vendor's scheduler; [`openhaptics::run_scheduled`] runs vguide's tick
//!   inside the scheduler callback.
//! - [`forcedimension`]: Force Dimension DHD (`libdhd.so`): omega, sigma, delta, lambda,
//!   Novint Falcon, driven by vguide's own servo loop.
//! - [`loader`]: where the libraries are looked for (`--lib`, then `VGUIDE_OPENHAPTICS_LIB` /
//!   `VGUIDE_FORCEDIMENSION_LIB`, then the loader path) and what a miss says.
//!
//! Bindings are written from the facts in the constants and signatures listed in `crates/vguide-vendor/src/openhaptics/ffi.rs` and `forcedimension.rs`; no vendor
//! header is included. The workspace's `vguide-fake-hd` and `vguide-fake-dhd` crates are
//! test doubles exporting the same C ABI, so this crate's FFI path runs in CI.

pub mod diagnose;
pub mod error;
pub mod forcedimension;
pub mod loader;
pub mod openhaptics;

pub use error::VendorError;
pub use loader::Backend;
