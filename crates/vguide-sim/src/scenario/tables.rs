//! The tables of a scenario file, each a plain struct with its documented defaults and
//! unknown keys refused.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use vguide_core::prelude::*;

use super::GravitySpec;

/// Exactly three numbers `[x, y, z]`; a longer or shorter array is an error, not cut.
fn vec3<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    let v: Vec<f64> = Vec::deserialize(d)?;
    <[f64; 3]>::try_from(v.as_slice()).map_err(|_| {
        serde::de::Error::custom(format!("expected 3 numbers [x, y, z], got {}", v.len()))
    })
}

/// `[sim]`: timing of the sampled-data simulation.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Servo period `T`, s. Default 0.001.
    pub dt: f64,
    /// Simulated time, s. Default 2.
    pub duration: f64,
    /// Device integration sub-steps per tick. Default 10.
    pub substeps: usize,
}
impl Default for SimConfig {
    fn default() -> Self {
        Self {
            dt: 1e-3,
            duration: 2.0,
            substeps: 10,
        }
    }
}

/// `[device]`: the simulated master.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct DeviceConfig {
    /// Effective mass, kg. Default 0.06 (Table I).
    pub mass: f64,
    /// Viscous damping, N·s/m. Default 0.
    pub damping: f64,
    /// Coulomb friction, N. Default 0.
    pub coulomb: f64,
    /// Force limit, N. Default 3.3 (PHANToM Omni nominal maximum).
    pub max_force: f64,
    /// The simulated stylus's weight, N, pulling along −z (simulation only). Default 0.
    pub weight: f64,
    /// Gravity compensation of the master, on every device: `[fx, fy, fz]` (N, constant)
    /// or `{ constant = [..], gradient = [[..], [..], [..]] }` (N and N/m: `c + G x`).
    /// Default none.
    pub gravity_compensation: Option<GravitySpec>,
}
impl Default for DeviceConfig {
    fn default() -> Self {
        Self {
            mass: 0.06,
            damping: 0.0,
            coulomb: 0.0,
            max_force: 3.3,
            weight: 0.0,
            gravity_compensation: None,
        }
    }
}

/// `[coupling]`: proxy–master coupling and proxy admittance.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct CouplingConfig {
    /// `k_r`, N/m. Default 200.
    pub stiffness: f64,
    /// `b`, N·s/m. Default 0.35.
    pub damping: f64,
    /// `k_s`, m/(N·s). Default 1.
    pub admittance: f64,
    /// `b_c`, N·s/m. Default 0.
    pub coupling_damping: f64,
}
impl Default for CouplingConfig {
    fn default() -> Self {
        let c = Coupling::TABLE_I;
        Self {
            stiffness: c.stiffness,
            damping: c.damping,
            admittance: c.admittance,
            coupling_damping: c.coupling_damping,
        }
    }
}

/// Path shape names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum PathKind {
    /// `start`, `end`.
    #[default]
    Line,
    /// `center`, `radius`, `normal`.
    Circle,
    /// `center`, `normal` (axis), `radius`, `pitch`, `turns`.
    Helix,
    /// `file` (CSV of x,y,z in m), `closed`.
    Polyline,
    /// `file` (a guide from `vguide demo import`): supplies the path, the speed profile
    /// and the pauses; `[speed]` is then ignored.
    Guide,
}

/// `[path]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct PathConfig {
    /// Shape. Default `line`.
    pub kind: PathKind,
    /// Line start, m. Default [0, 0, 0].
    #[serde(deserialize_with = "vec3")]
    pub start: [f64; 3],
    /// Line end, m. Default [0.2, 0, 0].
    #[serde(deserialize_with = "vec3")]
    pub end: [f64; 3],
    /// Circle or helix centre, m. Default [0, 0, 0].
    #[serde(deserialize_with = "vec3")]
    pub center: [f64; 3],
    /// Circle or helix radius, m. Default 0.05.
    pub radius: f64,
    /// Circle normal or helix axis. Default [0, 0, 1].
    #[serde(deserialize_with = "vec3")]
    pub normal: [f64; 3],
    /// Helix rise per turn, m. Default 0.01.
    pub pitch: f64,
    /// Helix turns. Default 3.
    pub turns: f64,
    /// Polyline CSV file (relative to the config file).
    pub file: Option<PathBuf>,
    /// Close the polyline. Default false.
    pub closed: bool,
    /// Arclength over which `v_d` falls to 0 at the end of an open path, m. Default 0.01.
    pub end_ramp: f64,
    /// Guides: the desired speed never falls below this fraction of the demonstration's
    /// mean moving speed, so the slow-down into a pause cannot stall guidance. Default 0.2.
    pub min_speed_fraction: f64,
}
impl Default for PathConfig {
    fn default() -> Self {
        Self {
            kind: PathKind::Line,
            start: [0.0; 3],
            end: [0.2, 0.0, 0.0],
            center: [0.0; 3],
            radius: 0.05,
            normal: [0.0, 0.0, 1.0],
            pitch: 0.01,
            turns: 3.0,
            file: None,
            closed: false,
            end_ramp: 0.01,
            min_speed_fraction: 0.2,
        }
    }
}

/// Speed profile names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum SpeedKind {
    /// `value`.
    #[default]
    Constant,
    /// `mean`, `amplitude`, `cycles`, `phase`.
    Sinusoid,
    /// `s`, `v`.
    Table,
}

/// `[speed]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpeedConfig {
    /// Profile. Default `constant`.
    pub kind: SpeedKind,
    /// Constant speed, m/s. Default 0.05.
    pub value: f64,
    /// Sinusoid mean, m/s. Default 0.05.
    pub mean: f64,
    /// Sinusoid amplitude, m/s. Default 0.02.
    pub amplitude: f64,
    /// Sinusoid cycles over the path. Default 1.
    pub cycles: f64,
    /// Sinusoid phase, rad. Default 0.
    pub phase: f64,
    /// Table arclengths, m.
    pub s: Vec<f64>,
    /// Table speeds, m/s.
    pub v: Vec<f64>,
}
impl Default for SpeedConfig {
    fn default() -> Self {
        Self {
            kind: SpeedKind::Constant,
            value: 0.05,
            mean: 0.05,
            amplitude: 0.02,
            cycles: 1.0,
            phase: 0.0,
            s: Vec::new(),
            v: Vec::new(),
        }
    }
}

/// Fixture names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum FixtureKind {
    /// Zero force.
    None,
    /// Plain proxy.
    Free,
    /// Impedance baseline.
    Impedance,
    /// Active fixture.
    Active,
    /// Passive fixture.
    #[default]
    Passive,
}

/// Where the field is evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum FieldAtConfig {
    /// At the master.
    #[default]
    Master,
    /// At the proxy.
    Proxy,
}

/// `[fixture]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct FixtureConfig {
    /// Fixture. Default `passive`.
    pub kind: FixtureKind,
    /// Speed guidance on. Default true.
    pub speed_guidance: bool,
    /// `k_pf`, N·s/m. Default 5.
    pub k_pf: f64,
    /// `f_push`, N. Default 0.4.
    pub f_push: f64,
    /// `k_v`. Default 1.
    pub k_v: f64,
    /// `k_sv`, s/m. Default 1.
    pub k_sv: f64,
    /// `k_τ` in (0, 1]. Default 0.25.
    pub k_tau: f64,
    /// `k_c`, 1/m. Default 50.
    pub k_c: f64,
    /// Lower clamp of `k_δ`. Default 0.2.
    pub k_delta_min: f64,
    /// Upper clamp of `k_δ`. Default 10.
    pub k_delta_max: f64,
    /// `master` or `proxy`. Default `master`.
    pub field_at: FieldAtConfig,
    /// Low-pass cutoff on the proxy speed the passive gain sees, Hz; 0 = off. Default 0.
    pub speed_filter_hz: f64,
    /// `E_max` of the energy tank that meters the proxy's push, J; 0 = no tank (the
    /// paper's unbounded active fixture). Default 0.
    pub tank_max_j: f64,
    /// The tank's trickle refill, W. Default 0.
    pub tank_trickle_w: f64,
}
impl Default for FixtureConfig {
    fn default() -> Self {
        Self {
            kind: FixtureKind::Passive,
            speed_guidance: true,
            k_pf: 5.0,
            f_push: 0.4,
            k_v: 1.0,
            k_sv: 1.0,
            k_tau: 0.25,
            k_c: 50.0,
            k_delta_min: 0.2,
            k_delta_max: 10.0,
            field_at: FieldAtConfig::Master,
            speed_filter_hz: 0.0,
            tank_max_j: 0.0,
            tank_trickle_w: 0.0,
        }
    }
}

/// `[tracking]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackingTable {
    /// Window half-width, m. Default 0.02.
    pub window: f64,
    /// How far behind `s*` the nearest point must be before `s*` moves back, m. Default 0.0005.
    pub hysteresis: f64,
    /// Distance beyond which a global search is tried, m. Default 0.03.
    pub reacquire_distance: f64,
    /// Ticks the global answer must stay better before the tracker jumps. Default 20.
    pub reacquire_ticks: u32,
}
impl Default for TrackingTable {
    fn default() -> Self {
        let d = TrackingConfig::default();
        Self {
            window: d.window_m,
            hysteresis: d.hysteresis_m,
            reacquire_distance: d.reacquire_distance_m,
            reacquire_ticks: d.reacquire_ticks,
        }
    }
}

/// Hand input names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum InputKind {
    /// No hand force.
    None,
    /// Step.
    #[default]
    Step,
    /// Ramp.
    Ramp,
    /// Sinusoid.
    Sinusoid,
    /// Along the path tangent.
    Tangent,
    /// From a CSV of t,fx,fy,fz.
    Csv,
    /// Led by a pointer (the trainer's mouse): a spring to a target point.
    Pointer,
    /// The experiments' simulated operator, drawn from the default population by `seed`.
    Operator,
}

/// `[input]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct InputConfig {
    /// Kind. Default `step`.
    pub kind: InputKind,
    /// N. Default 0.4.
    pub magnitude: f64,
    /// Direction (normalised). Default [1, 0, 0].
    #[serde(deserialize_with = "vec3")]
    pub direction: [f64; 3],
    /// Start time, s. Default 0.
    pub start: f64,
    /// Ramp rise time, s. Default 0.5.
    pub duration: f64,
    /// Sinusoid frequency, Hz. Default 1.
    pub frequency: f64,
    /// Sinusoid phase, rad. Default 0.
    pub phase: f64,
    /// CSV file (relative to the config file).
    pub file: Option<PathBuf>,
    /// Pointer spring, N/m (the damping is set for a damping ratio of 0.7 on the device's
    /// mass). Default 150.
    pub stiffness: f64,
    /// The simulated operator's subject seed (`kind = "operator"`). Default 1.
    pub seed: u64,
}
impl Default for InputConfig {
    fn default() -> Self {
        Self {
            kind: InputKind::Step,
            magnitude: 0.4,
            direction: [1.0, 0.0, 0.0],
            start: 0.0,
            duration: 0.5,
            frequency: 1.0,
            phase: 0.0,
            file: None,
            stiffness: 150.0,
            seed: 1,
        }
    }
}

/// `[registration]`: the path (and `[initial]`) are given in the path's own frame and
/// mapped into the device's frame by `p_device = translation + scale · R · p_path`, with
/// `R` the rotations about x, y and z (in that order). Speeds scale with `scale`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct RegistrationConfig {
    /// m. Default [0, 0, 0].
    #[serde(deserialize_with = "vec3")]
    pub translation: [f64; 3],
    /// Degrees about x, y, z. Default [0, 0, 0].
    #[serde(deserialize_with = "vec3")]
    pub rotation: [f64; 3],
    /// Default 1.
    pub scale: f64,
}

impl Default for RegistrationConfig {
    fn default() -> Self {
        Self {
            translation: [0.0; 3],
            rotation: [0.0; 3],
            scale: 1.0,
        }
    }
}

/// `[initial]`.
#[derive(Debug, Clone, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct InitialConfig {
    /// Master position, m. Default [0, 0, 0].
    #[serde(deserialize_with = "vec3")]
    pub position: [f64; 3],
    /// Master velocity, m/s. Default [0, 0, 0].
    #[serde(deserialize_with = "vec3")]
    pub velocity: [f64; 3],
}

/// `[session]`: who and what a session is, written into its log's metadata.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct SessionTable {
    /// Subject ID. Default empty.
    pub subject: String,
    /// Condition name. Default empty.
    pub condition: String,
    /// Trial number. Default none.
    pub trial: Option<u32>,
    /// Free text. Default empty.
    pub notes: String,
    /// Time a fixture or gain change made while the session runs is blended over, s.
    /// Default 0.2; 0 switches at once.
    pub blend: f64,
    /// End the session when the trainee reaches an open path's end (`vguide run`; in
    /// `serve`, the trial ends there). Default: on for open paths.
    pub end_at_path_end: Option<bool>,
}

impl Default for SessionTable {
    fn default() -> Self {
        Self {
            subject: String::new(),
            condition: String::new(),
            trial: None,
            notes: String::new(),
            blend: 0.2,
            end_at_path_end: None,
        }
    }
}

/// `[crtk]`: where a CRTK device is on ROS 2 (`vguide run --device crtk`); the
/// command line's `--namespace` and `--domain` override it. Ignored by other devices.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct CrtkTable {
    /// DDS domain, 0 to 232. Default 0 (ROS 2's default).
    pub domain_id: Option<u32>,
    /// ROS 2 namespace of the device. Default `/arm` (sawSensablePhantom's).
    pub namespace: Option<String>,
    /// `reliable` (default, ROS 2's default) or `best_effort`.
    pub reliability: Option<String>,
    /// Keep-last history depth, 1 to 1000. Default 10 (ROS 2's default).
    pub depth: Option<usize>,
    /// Force only once the device reports `is_homed`. Default true.
    pub require_homed: Option<bool>,
    /// How long to wait for the device to appear and enable, s (0.1 to 60). Default 5.
    pub connect_timeout: Option<f64>,
}
