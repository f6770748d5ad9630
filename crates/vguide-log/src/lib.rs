//! # vguide-log
//!
//! Session logs as MCAP files of JSON messages with JSON schemas, so that a run opens in
//! Foxglove. The [writer] runs on its own thread, draining the servo loop's wait-free ring
//! buffer and closing a chunk at least every 50 ms, so a run killed with SIGKILL leaves a
//! file that standard readers read up to its last complete chunk. The [reader] summarises
//! a log and exports it as the same CSV columns as `vguide simulate`.

pub mod reader;
pub mod writer;

pub use reader::{LogSummary, export_csv, summarise};
pub use writer::{LogError, WriterHandle, spawn_writer};

/// Topic of the per-tick state.
pub const STATE_TOPIC: &str = "/vguide/state";
/// Topic of the configuration (one message).
pub const CONFIG_TOPIC: &str = "/vguide/config";
/// Topic of faults and events.
pub const EVENTS_TOPIC: &str = "/vguide/events";
/// Topic of the 1 Hz timing statistics.
pub const TIMING_TOPIC: &str = "/vguide/timing";

/// The per-tick columns, shared with `vguide simulate`'s CSV.
pub const STATE_FIELDS: [&str; 21] = [
    "t", "xm_x", "xm_y", "xm_z", "vm_x", "vm_y", "vm_z", "xp_x", "xp_y", "xp_z", "vp_x", "vp_y",
    "vp_z", "fcm_x", "fcm_y", "fcm_z", "fh_x", "fh_y", "fh_z", "s", "v_d",
];
