//! Scenario configuration (TOML): parsed into plain structs with documented defaults,
//! then validated into core and simulation objects with errors that name the key.

use std::path::{Path as FsPath, PathBuf};

use serde::{Deserialize, Serialize};
use vguide_device::safety::SafetyTable;

use crate::error::SimError;

mod applies;
pub use applies::{fixture_reads, fixture_uses};
mod build;
mod data;
mod gravity;
mod stability;
mod tables;

pub(crate) use data::point;

pub use build::*;
pub use data::*;
pub use gravity::GravitySpec;
pub use stability::PeriodSource;
pub use tables::*;

/// A whole scenario file.
#[derive(Debug, Clone, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ScenarioConfig {
    /// `[sim]`.
    pub sim: SimConfig,
    /// `[device]`.
    pub device: DeviceConfig,
    /// `[coupling]`.
    pub coupling: CouplingConfig,
    /// `[path]`.
    pub path: PathConfig,
    /// `[speed]`.
    pub speed: SpeedConfig,
    /// `[fixture]`.
    pub fixture: FixtureConfig,
    /// `[tracking]`.
    pub tracking: TrackingTable,
    /// `[input]`.
    pub input: InputConfig,
    /// `[initial]`.
    pub initial: InitialConfig,
    /// `[registration]`: where the path's frame sits in the device's frame.
    pub registration: RegistrationConfig,
    /// `[safety]`: the supervisor's limits for a real-time session; ignored by `simulate`.
    pub safety: SafetyTable,
    /// `[session]`: labels for the session's log; ignored by `simulate`.
    pub session: SessionTable,
    /// `[crtk]`: where a CRTK device is on ROS 2; ignored by other devices.
    pub crtk: CrtkTable,
    /// `[slave]`: a second device that follows the proxy (teleoperation); none by default.
    pub slave: Option<crate::slave::SlaveTable>,
    /// Directory that relative file names are resolved against.
    #[serde(skip)]
    pub base_dir: PathBuf,
    /// Warnings from parsing: keys set that the chosen kinds do not use.
    #[serde(skip)]
    pub notes: Vec<String>,
    /// `--unchecked`: run a loop the stability check finds unstable (with a warning).
    #[serde(skip)]
    pub unchecked: bool,
}

impl ScenarioConfig {
    /// Parses a TOML text (file names resolve against `base_dir`).
    pub fn from_toml_str(text: &str, origin: &FsPath, base_dir: &FsPath) -> Result<Self, SimError> {
        let mut cfg: ScenarioConfig = toml::from_str(text).map_err(|e| SimError::Parse {
            path: origin.to_path_buf(),
            message: e.to_string(),
        })?;
        cfg.base_dir = base_dir.to_path_buf();
        if let Ok(doc) = text.parse::<toml::Table>() {
            cfg.notes = applies::unused_keys(&doc, &cfg)
                .into_iter()
                .map(|w| format!("{}: {w}", origin.display()))
                .collect();
        }
        Ok(cfg)
    }

    /// Reads and parses a TOML file.
    pub fn from_file(path: &FsPath) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(path).map_err(|source| SimError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let base = path.parent().map(FsPath::to_path_buf).unwrap_or_default();
        Self::from_toml_str(&text, path, &base)
    }
}
