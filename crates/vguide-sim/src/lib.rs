//! # vguide-sim
//!
//! Sampled-data simulation of a haptic device under a vguide fixture: the device's
//! dynamics ([device]), scripted hand forces ([input]), a simulated operator ([operator]), the simulated device
//! behind the real-time device trait ([realtime]), TOML scenarios ([scenario]), the
//! tick loop ([runner]), and closed-form references ([analytic]).

pub mod analytic;
pub mod device;
pub mod error;
pub mod input;
pub mod operator;
pub mod realtime;
pub mod reference;
pub mod runner;
pub mod scenario;
pub mod slave;

pub use error::SimError;
pub use runner::{COLUMNS, Record};
pub use scenario::{Scenario, ScenarioConfig};
