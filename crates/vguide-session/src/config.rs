//! The session configuration: options as a front end gives them, parsed and then validated
//! once into a [`SessionConfig`] whose every value is in range.

use std::path::PathBuf;

use vguide_core::range::{Range, check};
use vguide_device::safety::SafetyConfig;
use vguide_sim::ScenarioConfig;
use vguide_sim::scenario::{FixtureKind, InputKind, PathKind, SessionTable, SpeedKind};

use vguide_crtk::config::{CrtkConfig, ReliabilityKind};
use vguide_sim::scenario::CrtkTable;

use crate::backend::BackendKind;
use crate::error::SessionError;

/// Where the scenario comes from.
#[derive(Debug, Clone)]
pub enum ScenarioSource {
    /// The built-in session: a 5 cm circle at 5 cm/s, passive guidance, the simulated
    /// operator as the hand.
    Default,
    /// A scenario file (TOML).
    File(PathBuf),
    /// A guide from `vguide demo import`, on the default session's settings.
    Guide(PathBuf),
    /// Tables given in code (by a front end or a test); relative file names resolve
    /// against its `base_dir`.
    Config(Box<ScenarioConfig>),
}

/// What a front end asks for; [`SessionOptions::validate`] checks it.
#[derive(Debug, Clone)]
pub struct SessionOptions {
    /// The device backend.
    pub backend: BackendKind,
    /// The vendor library (else the backend's environment variable, then the loader path).
    pub lib: Option<PathBuf>,
    /// The scenario.
    pub scenario: ScenarioSource,
    /// Overrides the scenario's fixture.
    pub fixture: Option<FixtureKind>,
    /// Overrides the scenario's speed guidance.
    pub speed_guidance: Option<bool>,
    /// Servo rate, Hz (100 to 10000).
    pub rate_hz: f64,
    /// Session length, s (`None`: the scenario's `sim.duration`).
    pub duration_s: Option<f64>,
    /// Run until stopped (a command or a signal) instead of for a duration.
    pub until_stopped: bool,
    /// The MCAP log.
    pub log: PathBuf,
    /// Try SCHED_FIFO and CPU pinning.
    pub realtime: bool,
    /// Install SIGINT/SIGTERM/SIGHUP handlers that stop the session.
    pub signals: bool,
    /// Accept a session longer than an hour.
    pub force: bool,
    /// End the session when a fault latches (`vguide run`); otherwise the loop goes on at
    /// zero force until a reset (the trainer's reset button).
    pub stop_on_fault: bool,
    /// `--unsafe-limits`: `[safety] max_force` applies even above the device's rating
    /// (logged in the session's metadata and events).
    pub unsafe_limits: bool,
    /// `--namespace`: the CRTK device's namespace (over `[crtk] namespace`).
    pub crtk_namespace: Option<String>,
    /// `--domain`: the DDS domain (over `[crtk] domain_id`).
    pub crtk_domain: Option<u32>,
    /// `--ros-state NAMESPACE`: publish the session's state on ROS 2 under this namespace
    /// (on the CRTK domain).
    pub ros_state: Option<String>,
    /// `--unchecked`: run a loop the stability check finds unstable.
    pub unchecked: bool,
    /// End the session at an open path's end, unless `[session] end_at_path_end = false`
    /// (`vguide run`; the trainer ends trials there instead).
    pub end_at_path_end: bool,
}

/// Longest session accepted without `force`, s.
pub const MAX_UNFORCED_S: f64 = 3600.0;
/// Log bytes per tick at 1 kHz, measured (1.9 MB for a 5 s session).
pub const LOG_BYTES_PER_TICK: f64 = 380.0;

impl Default for SessionOptions {
    fn default() -> Self {
        Self {
            backend: BackendKind::Sim,
            lib: None,
            scenario: ScenarioSource::Default,
            fixture: None,
            speed_guidance: None,
            rate_hz: 1000.0,
            duration_s: None,
            until_stopped: false,
            log: PathBuf::from("out/session.mcap"),
            realtime: true,
            signals: true,
            force: false,
            stop_on_fault: true,
            unsafe_limits: false,
            crtk_namespace: None,
            crtk_domain: None,
            ros_state: None,
            unchecked: false,
            end_at_path_end: true,
        }
    }
}

/// A validated session.
#[derive(Debug, Clone)]
pub struct SessionConfig {
    /// The device backend.
    pub backend: BackendKind,
    /// The vendor library to load, if given.
    pub lib: Option<PathBuf>,
    /// The scenario tables, overrides applied.
    pub scenario: ScenarioConfig,
    /// Where the scenario came from, for messages and the log.
    pub origin: String,
    /// The supervisor's limits.
    pub safety: SafetyConfig,
    /// Subject, condition, trial, notes.
    pub session: SessionTable,
    /// Servo rate, Hz.
    pub rate_hz: f64,
    /// Ticks to run (`None`: until stopped).
    pub ticks: Option<u64>,
    /// The MCAP log.
    pub log: PathBuf,
    /// Try SCHED_FIFO and CPU pinning.
    pub realtime: bool,
    /// Install signal handlers.
    pub signals: bool,
    /// End the session when a fault latches.
    pub stop_on_fault: bool,
    /// The configured force limit applies above the device's ratings.
    pub unsafe_limits: bool,
    /// Where the CRTK device is (used by `--device crtk` and the state publisher).
    pub crtk: CrtkConfig,
    /// Publish the session's state on ROS 2 under this configuration's namespace.
    pub ros_state: Option<CrtkConfig>,
    /// Where a CRTK slave (`[slave] kind = "crtk"`) is: its namespace and domain, the rest
    /// as `[crtk]`.
    pub slave_crtk: Option<CrtkConfig>,
    /// End the session once the tracked arclength reaches this, m.
    pub end_at_s: Option<f64>,
    /// `[device] gravity_compensation`, checked: added to the controller's force before
    /// the supervisor.
    pub gravity: Option<vguide_core::gravity::GravityModel>,
    /// Things the user should know that do not stop the session.
    pub warnings: Vec<String>,
}

/// How close to an open path's end counts as there, m.
pub const END_TOLERANCE_M: f64 = 0.002;

/// The default session: a 5 cm circle at 5 cm/s, passive guidance, the experiments'
/// simulated operator as the hand (subject seed 1).
pub fn default_scenario() -> ScenarioConfig {
    let mut c = ScenarioConfig::default();
    c.path.kind = PathKind::Circle;
    c.path.radius = 0.05;
    c.speed.kind = SpeedKind::Constant;
    c.speed.value = 0.05;
    c.fixture.kind = FixtureKind::Passive;
    c.fixture.k_sv = 20.0;
    c.fixture.speed_filter_hz = 20.0;
    c.input.kind = InputKind::Operator;
    c.initial.position = [0.05, 0.0, 0.0];
    c.sim.duration = 5.0;
    c
}

fn scenario(source: &ScenarioSource) -> Result<(ScenarioConfig, String), SessionError> {
    Ok(match source {
        ScenarioSource::Default => (default_scenario(), "the default session".to_string()),
        ScenarioSource::File(path) => {
            let origin = path.display().to_string();
            let config =
                ScenarioConfig::from_file(path).map_err(|source| SessionError::Scenario {
                    origin: origin.clone(),
                    source,
                })?;
            (config, origin)
        }
        ScenarioSource::Config(config) => ((**config).clone(), "the given scenario".to_string()),
        ScenarioSource::Guide(path) => {
            let guide = vguide_demo::Guide::load(path)?;
            let mut c = default_scenario();
            c.path.kind = PathKind::Guide;
            c.path.file = Some(
                std::fs::canonicalize(path).map_err(|source| SessionError::Io {
                    what: path.display().to_string(),
                    source,
                })?,
            );
            c.initial.position = guide.points[0];
            (c, path.display().to_string())
        }
    })
}

/// `value` in `range` (with its unit), or the option's error.
fn bad_option(
    flag: &'static str,
    value: f64,
    range: Range,
    unit: &str,
) -> Result<f64, SessionError> {
    check(flag, value, range).map_err(|e| SessionError::BadOption {
        flag,
        value: vguide_core::range::number(value),
        range: format!("{} {unit}", e.range),
    })
}

/// The CRTK configuration: the command line over `[crtk]` over the defaults.
fn crtk_config(
    table: &CrtkTable,
    namespace: Option<&str>,
    domain: Option<u32>,
    origin: &str,
) -> Result<CrtkConfig, SessionError> {
    let d = CrtkConfig::default();
    let bad = |source| SessionError::CrtkConfig {
        origin: origin.to_string(),
        source,
    };
    let reliability = match &table.reliability {
        Some(r) => ReliabilityKind::parse(r).map_err(bad)?,
        None => d.reliability(),
    };
    CrtkConfig::new(
        domain.or(table.domain_id).unwrap_or(d.domain_id().into()),
        namespace
            .or(table.namespace.as_deref())
            .unwrap_or(d.namespace()),
        reliability,
        table.depth.unwrap_or(d.depth()),
        table.require_homed.unwrap_or(d.require_homed()),
        table
            .connect_timeout
            .unwrap_or(d.connect_timeout().as_secs_f64()),
    )
    .map_err(bad)
}

impl SessionOptions {
    fn crtk(
        &self,
        scenario: &ScenarioConfig,
        origin: &str,
    ) -> Result<(CrtkConfig, Option<CrtkConfig>), SessionError> {
        let from_cli = if self.crtk_namespace.is_some() || self.crtk_domain.is_some() {
            format!("{origin} and the command line")
        } else {
            origin.to_string()
        };
        let crtk = crtk_config(
            &scenario.crtk,
            self.crtk_namespace.as_deref(),
            self.crtk_domain,
            &from_cli,
        )?;
        if self.backend != BackendKind::Crtk && self.crtk_namespace.is_some() {
            return Err(SessionError::Conflict(
                "--namespace is for --device crtk (--ros-state NAMESPACE names where vguide's own state goes)".into(),
            ));
        }
        let state = match &self.ros_state {
            Some(ns) => Some(
                crtk_config(&scenario.crtk, Some(ns), self.crtk_domain, "--ros-state").map_err(
                    |e| match e {
                        SessionError::CrtkConfig { source, .. } => SessionError::CrtkConfig {
                            origin: "--ros-state".into(),
                            source,
                        },
                        other => other,
                    },
                )?,
            ),
            None => None,
        };
        Ok((crtk, state))
    }

    /// Checks every option and the scenario, and builds the session's configuration.
    /// Nothing is opened or written.
    pub fn validate(&self) -> Result<SessionConfig, SessionError> {
        bad_option("--rate", self.rate_hz, Range::Closed(100.0, 10_000.0), "Hz")?;
        if self.lib.is_some() && !self.backend.loads_library() {
            return Err(SessionError::Conflict(
                "--lib is for --device openhaptics or forcedimension".into(),
            ));
        }
        let (mut scenario, origin) = scenario(&self.scenario)?;
        if let Some(kind) = self.fixture {
            scenario.fixture.kind = kind;
        }
        if let Some(on) = self.speed_guidance {
            scenario.fixture.speed_guidance = on;
        }
        let duration = self.duration_s.unwrap_or(scenario.sim.duration);
        bad_option("--duration", duration, Range::Closed(1e-3, 1e6), "s")?;
        let ticks = (duration * self.rate_hz).round() as u64;
        if ticks == 0 {
            return Err(SessionError::BadOption {
                flag: "--duration",
                value: vguide_core::range::number(duration),
                range: format!(
                    "at least one tick ({} s at {} Hz)",
                    1.0 / self.rate_hz,
                    self.rate_hz
                ),
            });
        }
        let log_bytes = ticks as f64 * LOG_BYTES_PER_TICK;
        if duration > MAX_UNFORCED_S && !self.force {
            return Err(SessionError::BadOption {
                flag: "--duration",
                value: vguide_core::range::number(duration),
                range: format!(
                    "at most {MAX_UNFORCED_S} s unless --force is given (this one would log about {:.1} GB)",
                    log_bytes / 1e9
                ),
            });
        }
        // A simulated session needs every table; a real device only the controller's. The
        // loop's stability is checked below at the session's period, not at sim.dt.
        // The slave is checked on its own, at the session's period: a CRTK slave is
        // not something a simulation can build.
        scenario.unchecked = true;
        let slave = scenario.slave.take();
        let built = match self.backend {
            BackendKind::Sim => scenario.build().map(drop),
            _ => scenario.build_controller().map(drop),
        };
        scenario.slave = slave;
        scenario.unchecked = self.unchecked;
        let built = built.and_then(|()| {
            scenario
                .slave
                .as_ref()
                .map_or(Ok(()), |t| t.check(1.0 / self.rate_hz))
        });
        let in_scenario = |source| SessionError::Scenario {
            origin: origin.clone(),
            source,
        };
        built.map_err(in_scenario)?;
        let controller = scenario.build_controller().map_err(in_scenario)?;
        let path = controller.field().path();
        let end_at_s = (self.end_at_path_end
            && scenario.session.end_at_path_end != Some(false)
            && !vguide_core::path::Curve::is_closed(path))
        .then(|| (vguide_core::path::Curve::length(path) - END_TOLERANCE_M).max(0.0));
        let gravity = scenario.gravity_model().map_err(in_scenario)?;
        let stability = scenario
            .check_stability(
                &controller,
                1.0 / self.rate_hz,
                vguide_sim::scenario::PeriodSource::Rate,
            )
            .map_err(in_scenario)?;
        let blend = scenario.session.blend;
        check(
            &format!("{origin}: session.blend"),
            blend,
            Range::Closed(0.0, 10.0),
        )
        .map_err(|e| SessionError::OutOfRange {
            key: e.name,
            value: vguide_core::range::number(blend),
            range: format!("{} s", e.range),
        })?;
        let safety =
            scenario
                .safety
                .to_config(self.rate_hz)
                .map_err(|source| SessionError::Safety {
                    origin: origin.clone(),
                    source,
                })?;
        let (crtk, ros_state) = self.crtk(&scenario, &origin)?;
        let slave_crtk = match &scenario.slave {
            Some(t) if t.kind == "crtk" => Some(crtk_config(
                &scenario.crtk,
                Some(&t.namespace),
                t.domain_id.or(self.crtk_domain),
                &format!("{origin}: [slave]"),
            )?),
            _ => None,
        };
        let mut warnings = scenario.notes.clone();
        warnings.extend(stability);
        let period = 1.0 / self.rate_hz;
        if (scenario.sim.dt - period).abs() > 1e-12 {
            warnings.push(format!(
                "{origin}: [sim] dt = {} s is not used by a real-time session: its period is 1/--rate = {period} s",
                scenario.sim.dt
            ));
        }
        Ok(SessionConfig {
            end_at_s,
            gravity,
            warnings,
            backend: self.backend,
            lib: self.lib.clone(),
            session: scenario.session.clone(),
            scenario,
            origin,
            safety,
            rate_hz: self.rate_hz,
            ticks: (!self.until_stopped).then_some(ticks),
            log: self.log.clone(),
            realtime: self.realtime,
            signals: self.signals,
            stop_on_fault: self.stop_on_fault,
            unsafe_limits: self.unsafe_limits,
            crtk,
            ros_state,
            slave_crtk,
        })
    }
}
