//! # vguide-log
//!
//! Session logs as MCAP files of JSON messages with JSON schemas, so that a run opens in
//! Foxglove. The [writer] runs on its own thread, draining the servo loop's wait-free ring
//! buffer and closing a chunk at least every 50 ms, so a run killed with SIGKILL leaves a
//! file that standard readers read up to its last complete chunk. The [reader] summarises
//! a log (with the paper's speed-matching error per marked trial) and exports it with the
//! same columns as `vguide simulate` (`vguide_device::record::COLUMNS`). Every channel has a
//! JSON Schema with properties ([schema]), and a metadata record names the session.

pub mod check;
pub mod reader;
pub mod schema;
pub mod trial_log;
pub mod writer;

pub use reader::{
    Integrity, LogSummary, TrialSummary, export_csv, read_config, read_metadata, records, summarise,
};
pub use trial_log::{ClosedTrialLog, TrialLog};
pub use writer::{LogError, LogHeader, WriterHandle, spawn_writer};

/// Topic of the per-tick state.
pub const STATE_TOPIC: &str = "/vguide/state";
/// Topic of the configuration (one message).
pub const CONFIG_TOPIC: &str = "/vguide/config";
/// Topic of faults and events.
pub const EVENTS_TOPIC: &str = "/vguide/events";
/// Topic of the 1 Hz timing statistics.
pub const TIMING_TOPIC: &str = "/vguide/timing";

/// Name of the metadata record (vguide's version, device, rate, subject, condition, trial,
/// path length and closure).
pub const METADATA_NAME: &str = "vguide";
