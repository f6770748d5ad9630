//! Scenario configuration (TOML): parsed into plain structs with documented defaults,
//! then validated into core and simulation objects with errors that name the key.

use std::path::{Path as FsPath, PathBuf};

use nalgebra::Unit;
use serde::{Deserialize, Serialize};
use vguide_core::prelude::*;
use vguide_device::safety::SafetyTable;

use crate::device::{DeviceParams, SimDevice};
use crate::error::{SimError, check_finite, check_non_negative, check_positive, core};
use crate::input::HandInput;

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
}
impl Default for DeviceConfig {
    fn default() -> Self {
        Self {
            mass: 0.06,
            damping: 0.0,
            coulomb: 0.0,
            max_force: 3.3,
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
    pub start: [f64; 3],
    /// Line end, m. Default [0.2, 0, 0].
    pub end: [f64; 3],
    /// Circle or helix centre, m. Default [0, 0, 0].
    pub center: [f64; 3],
    /// Circle or helix radius, m. Default 0.05.
    pub radius: f64,
    /// Circle normal or helix axis. Default [0, 0, 1].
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
    /// Lower clamp of `k_δ`. Default 0.01.
    pub k_delta_min: f64,
    /// Upper clamp of `k_δ`. Default 10.
    pub k_delta_max: f64,
    /// `master` or `proxy`. Default `master`.
    pub field_at: FieldAtConfig,
    /// Low-pass cutoff on the proxy speed the passive gain sees, Hz; 0 = off. Default 0.
    pub speed_filter_hz: f64,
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
            k_delta_min: 0.01,
            k_delta_max: 10.0,
            field_at: FieldAtConfig::Master,
            speed_filter_hz: 0.0,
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
        }
    }
}

/// `[initial]`.
#[derive(Debug, Clone, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct InitialConfig {
    /// Master position, m. Default [0, 0, 0].
    pub position: [f64; 3],
    /// Master velocity, m/s. Default [0, 0, 0].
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
}

impl Default for SessionTable {
    fn default() -> Self {
        Self {
            subject: String::new(),
            condition: String::new(),
            trial: None,
            notes: String::new(),
            blend: 0.2,
        }
    }
}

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
    /// `[safety]`: the supervisor's limits for a real-time session; ignored by `simulate`.
    pub safety: SafetyTable,
    /// `[session]`: labels for the session's log; ignored by `simulate`.
    pub session: SessionTable,
    /// Directory that relative file names are resolved against.
    #[serde(skip)]
    pub base_dir: PathBuf,
}

impl ScenarioConfig {
    /// Parses a TOML text (file names resolve against `base_dir`).
    pub fn from_toml_str(text: &str, origin: &FsPath, base_dir: &FsPath) -> Result<Self, SimError> {
        let mut cfg: ScenarioConfig = toml::from_str(text).map_err(|e| SimError::Parse {
            path: origin.to_path_buf(),
            message: e.to_string(),
        })?;
        cfg.base_dir = base_dir.to_path_buf();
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

fn point(key: &str, v: [f64; 3]) -> Result<Point, SimError> {
    for (i, c) in v.iter().enumerate() {
        check_finite(&format!("{key}[{i}]"), *c)?;
    }
    Ok(Point::new(v[0], v[1], v[2]))
}

fn unit(key: &str, v: [f64; 3]) -> Result<Unit<Vector>, SimError> {
    let p = point(key, v)?.coords;
    if p.norm() < 1e-12 {
        return Err(SimError::OutOfRange {
            key: key.into(),
            value: format!("{v:?}"),
            range: "a non-zero vector".into(),
        });
    }
    Ok(Unit::new_normalize(p))
}

/// Reads numeric CSV rows (header optional: a first row that does not parse as numbers is
/// skipped), requiring at least `columns` numbers per row. Returns `(line, values)`.
pub fn read_numeric_csv(path: &FsPath, columns: usize) -> Result<Vec<(usize, Vec<f64>)>, SimError> {
    let text = std::fs::read_to_string(path).map_err(|source| SimError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let mut rows = Vec::new();
    for (i, record) in reader.records().enumerate() {
        let record = record.map_err(|e| SimError::DataFile {
            path: path.to_path_buf(),
            line: e.position().map_or(0, |p| p.line() as usize),
            message: e.to_string(),
        })?;
        let line = record.position().map_or(i + 1, |p| p.line() as usize);
        if record.iter().all(|f| f.is_empty()) {
            continue;
        }
        let parsed: Result<Vec<f64>, _> =
            record.iter().take(columns).map(str::parse::<f64>).collect();
        match parsed {
            Err(_) if rows.is_empty() && i == 0 => continue, // header
            Err(_) => {
                return Err(SimError::DataFile {
                    path: path.to_path_buf(),
                    line,
                    message: format!(
                        "expected {columns} numbers, got {:?}",
                        record.iter().collect::<Vec<_>>()
                    ),
                });
            }
            Ok(values) if values.len() < columns => {
                return Err(SimError::DataFile {
                    path: path.to_path_buf(),
                    line,
                    message: format!("expected {columns} columns, got {}", values.len()),
                });
            }
            Ok(values) => {
                if let Some(j) = values.iter().position(|v| !v.is_finite()) {
                    return Err(SimError::DataFile {
                        path: path.to_path_buf(),
                        line,
                        message: format!(
                            "column {} is {}: values must be finite",
                            j + 1,
                            values[j]
                        ),
                    });
                }
                rows.push((line, values));
            }
        }
    }
    Ok(rows)
}

/// Loads a polyline CSV of x,y,z (m), naming the line of any zero-length segment.
pub fn load_polyline(path: &FsPath, closed: bool) -> Result<Polyline, SimError> {
    let rows = read_numeric_csv(path, 3)?;
    if rows.len() < 2 {
        return Err(SimError::DataFile {
            path: path.to_path_buf(),
            line: 0,
            message: format!(
                "a polyline needs at least 2 distinct points, found {} rows",
                rows.len()
            ),
        });
    }
    for w in rows.windows(2) {
        let (a, b) = (&w[0].1, &w[1].1);
        let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        if d < vguide_core::path::MIN_SEGMENT_LENGTH_M {
            return Err(SimError::DataFile {
                path: path.to_path_buf(),
                line: w[1].0,
                message: format!(
                    "point repeats the previous one (distance {d:e} m): a path needs distinct consecutive points"
                ),
            });
        }
    }
    let vertices = rows
        .iter()
        .map(|(_, v)| Point::new(v[0], v[1], v[2]))
        .collect();
    Polyline::new(vertices, closed).map_err(|e| SimError::DataFile {
        path: path.to_path_buf(),
        line: 0,
        message: e.to_string(),
    })
}

/// Everything a simulation run needs, validated.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Servo period, s.
    pub dt: f64,
    /// Number of servo ticks.
    pub ticks: usize,
    /// Device sub-steps per tick.
    pub substeps: usize,
    /// The controller.
    pub controller: Controller,
    /// The simulated master.
    pub device: SimDevice,
    /// The hand.
    pub input: HandInput,
    /// Warnings found while validating (not errors).
    pub warnings: Vec<String>,
}

impl ScenarioConfig {
    /// Validates every table and builds the scenario.
    pub fn build(&self) -> Result<Scenario, SimError> {
        let dt = check_positive("sim.dt", self.sim.dt)?;
        let duration = check_positive("sim.duration", self.sim.duration)?;
        if self.sim.substeps == 0 || self.sim.substeps > 10_000 {
            return Err(SimError::OutOfRange {
                key: "sim.substeps".into(),
                value: self.sim.substeps.to_string(),
                range: "an integer in [1, 10000]".into(),
            });
        }
        let ticks = (duration / dt).round() as usize;
        if ticks == 0 || ticks > 100_000_000 {
            return Err(SimError::OutOfRange {
                key: "sim.duration".into(),
                value: duration.to_string(),
                range: format!("between dt ({dt}) and 1e8 ticks"),
            });
        }

        let d = &self.device;
        let params = DeviceParams {
            mass: d.mass,
            damping: d.damping,
            coulomb_friction: d.coulomb,
        };
        check_positive("device.mass", d.mass)?;
        check_non_negative("device.damping", d.damping)?;
        check_non_negative("device.coulomb", d.coulomb)?;
        let limit = ForceLimit::new(d.max_force).map_err(core("[device]"))?;

        let (fixture, coupling) = self.fixture_and_coupling()?;

        let (path, speed, pauses) = match self.path.kind {
            PathKind::Guide => self.load_guide()?,
            _ => {
                let path = self.build_path()?;
                let speed = self.build_speed(path.length())?;
                (path, speed, PauseSchedule::empty())
            }
        };
        let f = &self.fixture;
        check_non_negative("path.end_ramp", self.path.end_ramp)?;
        let field = GuidanceField::new(path, speed, f.k_c, self.path.end_ramp)
            .map_err(core("[fixture]"))?
            .with_pauses(pauses);
        let tracking = TrackingConfig {
            window_m: check_positive("tracking.window", self.tracking.window)?,
            hysteresis_m: check_non_negative("tracking.hysteresis", self.tracking.hysteresis)?,
            reacquire_distance_m: check_positive(
                "tracking.reacquire_distance",
                self.tracking.reacquire_distance,
            )?,
            reacquire_ticks: self.tracking.reacquire_ticks,
        };
        tracking.validate().map_err(core("[tracking]"))?;
        let field_at = match f.field_at {
            FieldAtConfig::Master => FieldAt::Master,
            FieldAtConfig::Proxy => FieldAt::Proxy,
        };
        let mut controller = Controller::new(field, fixture, coupling, limit, tracking, field_at)
            .map_err(core("[fixture]"))?;
        controller
            .set_speed_filter(f.speed_filter_hz)
            .map_err(core("[fixture]"))?;
        let device = SimDevice::new(
            params,
            point("initial.position", self.initial.position)?,
            point("initial.velocity", self.initial.velocity)?.coords,
        )?;
        let input = self.build_input(tracking)?;

        let mut warnings = Vec::new();
        if fixture.uses_proxy() {
            if let Some(needed) = coupling.colgate_excess(d.damping, dt) {
                warnings.push(format!(
                    "coupling.stiffness = {} N/m sampled at sim.dt = {dt} s is passive on its own only with device.damping above k_r·T/2 = {needed:.3} N·s/m (Colgate); device.damping is {}. The proxy's dissipation may still keep the loop stable: check the energy in the output.",
                    coupling.stiffness, d.damping
                ));
            }
        }
        Ok(Scenario {
            dt,
            ticks,
            substeps: self.sim.substeps,
            controller,
            device,
            input,
            warnings,
        })
    }

    fn resolve(&self, file: &FsPath) -> PathBuf {
        if file.is_absolute() {
            file.to_path_buf()
        } else {
            self.base_dir.join(file)
        }
    }

    fn load_guide(&self) -> Result<(Path, SpeedProfile, PauseSchedule), SimError> {
        let file = self
            .path
            .file
            .as_ref()
            .ok_or_else(|| SimError::MissingKey {
                key: "path.file".into(),
                context: "path.kind = \"guide\"".into(),
            })?;
        let fraction = check_non_negative("path.min_speed_fraction", self.path.min_speed_fraction)?;
        if fraction > 1.0 {
            return Err(SimError::OutOfRange {
                key: "path.min_speed_fraction".into(),
                value: fraction.to_string(),
                range: "in [0, 1]".into(),
            });
        }
        let path = self.resolve(file);
        let guide = vguide_demo::Guide::load(&path)?;
        let (poly, speed, pauses) = guide
            .to_field_parts(fraction)
            .map_err(core("[path] guide"))?;
        Ok((poly.into(), speed, pauses))
    }

    fn build_path(&self) -> Result<Path, SimError> {
        let p = &self.path;
        let ctx = "[path]";
        Ok(match p.kind {
            PathKind::Line => {
                LineSegment::new(point("path.start", p.start)?, point("path.end", p.end)?)
                    .map_err(core(ctx))?
                    .into()
            }
            PathKind::Circle => Circle::new(
                point("path.center", p.center)?,
                p.radius,
                unit("path.normal", p.normal)?.into_inner(),
            )
            .map_err(core(ctx))?
            .into(),
            PathKind::Helix => Helix::new(
                point("path.center", p.center)?,
                unit("path.normal", p.normal)?.into_inner(),
                p.radius,
                p.pitch,
                p.turns,
            )
            .map_err(core(ctx))?
            .into(),
            PathKind::Guide => self.load_guide()?.0,
            PathKind::Polyline => {
                let file = p.file.as_ref().ok_or_else(|| SimError::MissingKey {
                    key: "path.file".into(),
                    context: "path.kind = \"polyline\"".into(),
                })?;
                load_polyline(&self.resolve(file), p.closed)?.into()
            }
        })
    }

    fn build_speed(&self, length: f64) -> Result<SpeedProfile, SimError> {
        let s = &self.speed;
        let ctx = "[speed]";
        match s.kind {
            SpeedKind::Constant => {
                SpeedProfile::constant(check_non_negative("speed.value", s.value)?)
                    .map_err(core(ctx))
            }
            SpeedKind::Sinusoid => {
                check_non_negative("speed.mean", s.mean)?;
                if s.amplitude.abs() > s.mean {
                    return Err(SimError::OutOfRange {
                        key: "speed.amplitude".into(),
                        value: s.amplitude.to_string(),
                        range: format!(
                            "|amplitude| <= speed.mean ({}) so the speed is never negative",
                            s.mean
                        ),
                    });
                }
                SpeedProfile::sinusoid(s.mean, s.amplitude, s.cycles, s.phase, length)
                    .map_err(core(ctx))
            }
            SpeedKind::Table => SpeedProfile::table(s.s.clone(), s.v.clone()).map_err(core(ctx)),
        }
    }

    /// The `[fixture]` and `[coupling]` tables alone, validated: what a running session
    /// needs to change its fixture or gains.
    pub fn fixture_and_coupling(&self) -> Result<(Fixture, Coupling), SimError> {
        let c = &self.coupling;
        let coupling = Coupling {
            stiffness: c.stiffness,
            damping: c.damping,
            admittance: c.admittance,
            coupling_damping: c.coupling_damping,
        };
        coupling.validate().map_err(core("[coupling]"))?;
        Ok((self.build_fixture()?, coupling))
    }

    /// The fixture, validated by the core; a gain out of range is reported under its
    /// `fixture.` key.
    fn build_fixture(&self) -> Result<Fixture, SimError> {
        let f = &self.fixture;
        let speed_loop = SpeedLoopParams {
            speed_guidance: f.speed_guidance,
            k_pf: f.k_pf,
            f_push: f.f_push,
        };
        let fixture = match f.kind {
            FixtureKind::None => Fixture::None,
            FixtureKind::Free => Fixture::Free,
            FixtureKind::Impedance => Fixture::Impedance(speed_loop),
            FixtureKind::Active => Fixture::Active(speed_loop),
            FixtureKind::Passive => Fixture::Passive(PassiveParams {
                speed_guidance: f.speed_guidance,
                k_v: f.k_v,
                k_sv: f.k_sv,
                k_tau: f.k_tau,
                k_delta_min: f.k_delta_min,
                k_delta_max: f.k_delta_max,
            }),
        };
        fixture.validate().map_err(core("[fixture]"))?;
        Ok(fixture)
    }

    fn build_input(&self, tracking: TrackingConfig) -> Result<HandInput, SimError> {
        let i = &self.input;
        let magnitude = check_finite("input.magnitude", i.magnitude)?;
        let start = check_finite("input.start", i.start)?;
        Ok(match i.kind {
            InputKind::None => HandInput::None,
            InputKind::Step => HandInput::Step {
                magnitude,
                direction: unit("input.direction", i.direction)?,
                start,
            },
            InputKind::Ramp => HandInput::Ramp {
                magnitude,
                direction: unit("input.direction", i.direction)?,
                start,
                duration: check_positive("input.duration", i.duration)?,
            },
            InputKind::Sinusoid => HandInput::Sinusoid {
                magnitude,
                direction: unit("input.direction", i.direction)?,
                start,
                frequency: check_non_negative("input.frequency", i.frequency)?,
                phase: check_finite("input.phase", i.phase)?,
            },
            InputKind::Tangent => {
                HandInput::tangent(magnitude, start, tracking).map_err(core("[tracking]"))?
            }
            InputKind::Csv => {
                let file = i.file.as_ref().ok_or_else(|| SimError::MissingKey {
                    key: "input.file".into(),
                    context: "input.kind = \"csv\"".into(),
                })?;
                let path = self.resolve(file);
                let rows = read_numeric_csv(&path, 4)?;
                if rows.is_empty() {
                    return Err(SimError::DataFile {
                        path,
                        line: 0,
                        message: "no rows of t,fx,fy,fz".into(),
                    });
                }
                for w in rows.windows(2) {
                    if w[1].1[0] <= w[0].1[0] {
                        return Err(SimError::DataFile {
                            path,
                            line: w[1].0,
                            message: format!(
                                "time {} is not after the previous row's {}: times must increase",
                                w[1].1[0], w[0].1[0]
                            ),
                        });
                    }
                }
                HandInput::Table {
                    t: rows.iter().map(|r| r.1[0]).collect(),
                    f: rows
                        .iter()
                        .map(|r| Vector::new(r.1[1], r.1[2], r.1[3]))
                        .collect(),
                }
            }
        })
    }
}
