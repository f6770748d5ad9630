//! Experiment configuration (TOML): the device, coupling, fixture gains, tracking and the
//! operator population, laid over the experiment defaults, then validated.

use std::path::{Path as FsPath, PathBuf};

use serde::Deserialize;
use vguide_sim::operator::Population;
use vguide_sim::scenario::{
    CouplingConfig, DeviceConfig, FixtureConfig, FixtureKind, TrackingTable,
};

use crate::error::ExperimentError;
use vguide_core::range::{Range, check};

/// The defaults the experiments run with. Gains not named here are the paper's Table I.
/// `k_sv` is steeper than Table I's 1 s/m: at 1 s/m a speed error of 0.03 m/s changes the
/// passive gain by 3%, too little to feel (see `docs/experiments.md` and the sweep there).
pub const DEFAULTS_TOML: &str = r#"
[sim]
dt = 0.001
substeps = 4

[fixture]
k_pf = 1.5
k_sv = 20.0
k_delta_min = 0.2
k_delta_max = 10.0
speed_filter_hz = 10.0
"#;

/// `[sim]` of an experiment file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimTable {
    /// Servo period, s.
    pub dt: f64,
    /// Device integration sub-steps per tick.
    pub substeps: usize,
}

/// What a block's familiarisation passes run on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Familiarisation {
    /// The condition's neutral form: its fixture with the speed information removed
    /// (the operator learns the load, not the target speed). The default.
    #[default]
    Neutral,
    /// The condition itself, speed guidance and all (the operator may already learn
    /// the speed from it; only the load is learnt as such).
    Condition,
}

impl Familiarisation {
    /// Both forms, neutral first.
    pub const ALL: [Familiarisation; 2] = [Familiarisation::Neutral, Familiarisation::Condition];

    /// `neutral` or `condition`.
    pub fn name(self) -> &'static str {
        match self {
            Familiarisation::Neutral => "neutral",
            Familiarisation::Condition => "condition",
        }
    }
}

/// `[protocol]`: how trials run.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ProtocolTable {
    /// Unrecorded familiarisation passes per condition, with speed guidance off. Default 1.
    pub familiarisation_passes: usize,
    /// What familiarisation runs on: `"neutral"` (default) or `"condition"`.
    pub familiarisation: Familiarisation,
    /// Arclength bin of the operator's believed profile, m. Default 0.005.
    pub bin_length: f64,
    /// A trial that takes longer than this multiple of the target's duration is stopped
    /// and marked incomplete. Default 3.
    pub timeout_factor: f64,
    /// Laps per circle trial. Default 3.
    pub circle_laps: usize,
    /// Freehand trials after the training trials, in every condition: the retention test
    /// of what the guidance taught. Default 3; 0 = none.
    pub retention_trials: usize,
    /// The `fading` condition: how far one trial moves the guidance level (1 = the full
    /// gains, 0 = none). Default 0.25.
    pub fading_step: f64,
    /// The `fading` condition: guidance fades after a trial whose Err is at most this
    /// multiple of the subject's first (fully guided) trial, and comes back after one
    /// above it. Default 1.
    pub fading_threshold: f64,
}

impl Default for ProtocolTable {
    fn default() -> Self {
        Self {
            familiarisation_passes: 1,
            familiarisation: Familiarisation::Neutral,
            bin_length: 0.005,
            timeout_factor: 3.0,
            circle_laps: 3,
            retention_trials: 3,
            fading_step: 0.25,
            fading_threshold: 1.0,
        }
    }
}

/// A whole experiment file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentConfig {
    /// `[sim]`.
    pub sim: SimTable,
    /// `[device]`.
    #[serde(default)]
    pub device: DeviceConfig,
    /// `[coupling]`.
    #[serde(default)]
    pub coupling: CouplingConfig,
    /// `[fixture]`: gains. `kind` and `speed_guidance` are set by each condition.
    pub fixture: FixtureConfig,
    /// `[tracking]`.
    #[serde(default)]
    pub tracking: TrackingTable,
    /// `[operator]`: the population.
    #[serde(default)]
    pub operator: Population,
    /// `[protocol]`.
    #[serde(default)]
    pub protocol: ProtocolTable,
}

impl Default for ExperimentConfig {
    fn default() -> Self {
        Self::from_table(defaults_table(), FsPath::new("<defaults>"))
            .expect("the built-in defaults are valid")
    }
}

fn defaults_table() -> toml::Table {
    DEFAULTS_TOML
        .parse::<toml::Table>()
        .expect("the built-in defaults parse")
}

/// Lays `over` onto `base`, table by table (a key in `over` wins).
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

impl ExperimentConfig {
    /// Reads a config file and lays it over the defaults.
    pub fn from_file(path: &FsPath) -> Result<(Self, toml::Table), ExperimentError> {
        let text = std::fs::read_to_string(path).map_err(|source| ExperimentError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let user: toml::Table =
            text.parse()
                .map_err(|e: toml::de::Error| ExperimentError::Config {
                    path: path.to_path_buf(),
                    message: e.to_string(),
                })?;
        for key in ["kind", "speed_guidance"] {
            if user
                .get("fixture")
                .and_then(|f| f.as_table())
                .is_some_and(|f| f.contains_key(key))
            {
                return Err(ExperimentError::Config {
                    path: path.to_path_buf(),
                    message: format!(
                        "fixture.{key} is set by each experiment condition; remove it from the file"
                    ),
                });
            }
        }
        let mut table = defaults_table();
        merge(&mut table, user);
        let config = Self::from_table(table.clone(), path)?;
        Ok((config, table))
    }

    /// The defaults as a TOML table (what `--vary` edits when there is no `--config`).
    pub fn default_table() -> toml::Table {
        defaults_table()
    }

    /// Deserialises and validates a merged table; `origin` names it in errors.
    pub fn from_table(table: toml::Table, origin: &FsPath) -> Result<Self, ExperimentError> {
        let config: ExperimentConfig =
            table
                .try_into()
                .map_err(|e: toml::de::Error| ExperimentError::Config {
                    path: origin.to_path_buf(),
                    message: e.to_string(),
                })?;
        config.validate(origin)?;
        Ok(config)
    }

    fn validate(&self, origin: &FsPath) -> Result<(), ExperimentError> {
        let bad = |key: &str, value: String, range: &str| ExperimentError::Config {
            path: origin.to_path_buf(),
            message: format!("{key} = {value}: must be {range}"),
        };
        let in_range = |key: &str, value: f64, range: Range, unit: &str| {
            check(key, value, range)
                .map(|_| ())
                .map_err(|e| bad(key, value.to_string(), &format!("{} {unit}", e.range)))
        };
        in_range("sim.dt", self.sim.dt, Range::Closed(1e-6, 0.01), "s")?;
        if !(1..=1000).contains(&self.sim.substeps) {
            return Err(bad(
                "sim.substeps",
                self.sim.substeps.to_string(),
                "in [1, 1000]",
            ));
        }
        let p = &self.protocol;
        if p.familiarisation_passes > 10 {
            return Err(bad(
                "protocol.familiarisation_passes",
                p.familiarisation_passes.to_string(),
                "in [0, 10]",
            ));
        }
        in_range(
            "protocol.bin_length",
            p.bin_length,
            Range::Closed(1e-4, 0.1),
            "m",
        )?;
        in_range(
            "protocol.timeout_factor",
            p.timeout_factor,
            Range::Closed(1.0, 100.0),
            "",
        )?;
        if !(1..=100).contains(&p.circle_laps) {
            return Err(bad(
                "protocol.circle_laps",
                p.circle_laps.to_string(),
                "in [1, 100]",
            ));
        }
        if p.retention_trials > 100 {
            return Err(bad(
                "protocol.retention_trials",
                p.retention_trials.to_string(),
                "in [0, 100]",
            ));
        }
        in_range(
            "protocol.fading_step",
            p.fading_step,
            Range::UnitInterval,
            "",
        )?;
        in_range(
            "protocol.fading_threshold",
            p.fading_threshold,
            Range::Closed(0.1, 10.0),
            "",
        )?;
        // Draw one subject so that a bad population range is reported now, naming its key.
        self.operator
            .draw(0.05, 0)
            .map_err(|source| ExperimentError::Sim {
                context: format!("{}: [operator]", origin.display()),
                source,
            })?;
        Ok(())
    }
}

/// Sets `key` (`table.key`, or a bare fixture / coupling key such as `k_tau`) in `table`
/// to `value`, checking that the key exists.
pub fn set_key(table: &mut toml::Table, key: &str, value: f64) -> Result<String, ExperimentError> {
    let (section, name) = match key.split_once('.') {
        Some((s, n)) => (s.to_string(), n.to_string()),
        None => {
            let section = resolve_bare_key(key)?;
            (section.to_string(), key.to_string())
        }
    };
    let probe = |section: &str, name: &str| -> bool {
        let mut t = defaults_table();
        let entry = t
            .entry(section.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        match entry.as_table_mut() {
            Some(s) => {
                s.insert(name.to_string(), toml::Value::Float(0.5));
            }
            None => return false,
        }
        let parsed: Result<ExperimentConfig, _> = t.try_into();
        // A type error (e.g. an integer key) still proves the key exists.
        match parsed {
            Ok(_) => true,
            Err(e) => !e.to_string().contains("unknown field"),
        }
    };
    if !probe(&section, &name) {
        return Err(ExperimentError::UnknownKey {
            key: key.to_string(),
        });
    }
    let entry = table
        .entry(section.clone())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let Some(t) = entry.as_table_mut() else {
        return Err(ExperimentError::UnknownKey {
            key: key.to_string(),
        });
    };
    let integer =
        value.fract() == 0.0 && INTEGER_KEYS.contains(&format!("{section}.{name}").as_str());
    t.insert(
        name.clone(),
        if integer {
            toml::Value::Integer(value as i64)
        } else {
            toml::Value::Float(value)
        },
    );
    Ok(format!("{section}.{name}"))
}

/// Sets `section.key` of `table` to the string `value` (a choice such as
/// `protocol.familiarisation`), creating the section; checked when the table is parsed.
pub fn set_string(table: &mut toml::Table, section: &str, key: &str, value: &str) {
    let entry = table
        .entry(section.to_string())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let Some(t) = entry.as_table_mut() {
        t.insert(key.to_string(), toml::Value::String(value.to_string()));
    }
}

/// Keys whose values are integers.
const INTEGER_KEYS: [&str; 5] = [
    "sim.substeps",
    "tracking.reacquire_ticks",
    "protocol.familiarisation_passes",
    "protocol.circle_laps",
    "protocol.retention_trials",
];

const FIXTURE_KEYS: [&str; 9] = [
    "k_pf",
    "f_push",
    "k_v",
    "k_sv",
    "k_tau",
    "k_c",
    "k_delta_min",
    "k_delta_max",
    "speed_filter_hz",
];
/// True when `key` (bare, or `fixture.name`) is a fixture gain the freehand condition
/// never reads, so that its trials are the same whatever the key's value.
pub fn freehand_ignores(key: &str) -> bool {
    // Freehand has no fixture: of the gains only `k_c` (which shapes the field its metrics
    // read) and `field_at` apply to it.
    fixtures_ignore(key, &[(FixtureKind::None, false)])
}

/// True when `key` (bare, or `fixture.name`) is a fixture gain that none of `fixtures`
/// (each a kind, with speed guidance on or off) reads.
pub fn fixtures_ignore(key: &str, fixtures: &[(FixtureKind, bool)]) -> bool {
    let (section, name) = match key.split_once('.') {
        Some((section, name)) => (section, name),
        None => (resolve_bare_key(key).unwrap_or(""), key),
    };
    section == "fixture"
        && FIXTURE_KEYS.contains(&name)
        && fixtures
            .iter()
            .all(|&(kind, guided)| !vguide_sim::scenario::fixture_reads(kind, guided, name))
}

const COUPLING_KEYS: [&str; 4] = ["stiffness", "damping", "admittance", "coupling_damping"];

/// The unit of a swept key (`fixture.k_sv` or `k_sv`), for axis labels; `None` for a
/// dimensionless key or one whose unit is not listed.
pub fn key_unit(key: &str) -> Option<&'static str> {
    let name = key.rsplit('.').next().unwrap_or(key);
    Some(match name {
        "k_pf" | "damping" | "coupling_damping" | "hand_damping" => "N·s/m",
        "f_push" => "N",
        "k_sv" => "s/m",
        "k_c" => "1/m",
        "speed_filter_hz" | "noise_bandwidth_hz" | "tremor_frequency" => "Hz",
        "stiffness" | "hand_stiffness" => "N/m",
        "admittance" => "m/(N·s)",
        "dt" | "reanchor_time" | "reaction_delay" => "s",
        "mass" | "hand_mass" => "kg",
        "cue_compliance" => "(m/s)/N",
        "tremor_amplitude" | "bin_length" => "m",
        _ => return None,
    })
}

/// An axis label: the key with its unit, e.g. `fixture.k_sv (s/m)`.
pub fn key_label(key: &str) -> String {
    match key_unit(key) {
        Some(u) => format!("{key} ({u})"),
        None => key.to_string(),
    }
}

fn resolve_bare_key(key: &str) -> Result<&'static str, ExperimentError> {
    if FIXTURE_KEYS.contains(&key) {
        Ok("fixture")
    } else if COUPLING_KEYS.contains(&key) {
        Ok("coupling")
    } else {
        Err(ExperimentError::UnknownKey {
            key: key.to_string(),
        })
    }
}

/// Where relative guide files resolve (the config's directory).
pub fn base_dir(config_path: Option<&FsPath>) -> PathBuf {
    config_path
        .and_then(FsPath::parent)
        .map(FsPath::to_path_buf)
        .unwrap_or_default()
}

/// The config table from `path` (or the defaults) with each `KEY=VALUE` of `sets` applied
/// through [`set_key`]; a value that is not a finite number is refused with the item.
pub fn load_with_overrides(
    path: Option<&FsPath>,
    sets: &[String],
) -> Result<toml::Table, ExperimentError> {
    let mut table = match path {
        Some(path) => ExperimentConfig::from_file(path)?.1,
        None => ExperimentConfig::default_table(),
    };
    for item in sets {
        let bad = |message: String| ExperimentError::Option {
            name: "--set",
            value: item.clone(),
            range: message,
        };
        let (key, value) = item
            .split_once('=')
            .ok_or_else(|| bad("KEY=VALUE".into()))?;
        let v = value
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(format!("KEY=VALUE with a finite number, not `{value}`")))?;
        set_key(&mut table, key.trim(), v)?;
    }
    Ok(table)
}
