//! Errors of experiment configuration and runs.

use std::path::PathBuf;

use thiserror::Error;

/// Why an experiment could not run. Every variant names the file, key or value at fault.
#[derive(Debug, Error)]
pub enum ExperimentError {
    /// The configuration is invalid.
    #[error("{path}: {message}")]
    Config {
        /// The config file (or `<defaults>`).
        path: PathBuf,
        /// What is wrong, with the key, the value and the valid range.
        message: String,
    },
    /// `--vary` or a setter named a key no table has.
    #[error(
        "unknown key `{key}`: use `table.key` (sim, device, coupling, fixture, tracking, operator, protocol) or a bare fixture key (k_pf, f_push, k_v, k_sv, k_tau, k_c, k_delta_min, k_delta_max, speed_filter_hz) or coupling key (stiffness, damping, admittance, coupling_damping)"
    )]
    UnknownKey {
        /// The key as given.
        key: String,
    },
    /// A `--vary` specification is malformed.
    #[error("--vary {spec}: {message}")]
    Vary {
        /// The specification as given.
        spec: String,
        /// What is wrong.
        message: String,
    },
    /// An option is out of range.
    #[error("{name} = {value}: must be {range}")]
    Option {
        /// The option.
        name: &'static str,
        /// Its value.
        value: String,
        /// The valid range.
        range: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A CSV could not be written.
    #[error("{path}: {source}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// The writer's error.
        source: csv::Error,
    },
    /// The simulation rejected its inputs.
    #[error("{context}: {source}")]
    Sim {
        /// Where.
        context: String,
        /// The simulation's error.
        source: vguide_sim::SimError,
    },
    /// A sweep shard cannot be merged: its manifest or CSV is missing, malformed, or
    /// disagrees with the others.
    #[error("{path}: {message}")]
    Shard {
        /// The shard's file or folder.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The demonstration could not be made into a guide.
    #[error("{context}: {source}")]
    Demo {
        /// Where.
        context: String,
        /// The importer's error.
        source: vguide_demo::DemoError,
    },
}
