//! `vguide serve`'s options, parsed by the front end and checked here once into a
//! [`ServeConfig`] before anything is opened.

use std::net::IpAddr;
use std::path::PathBuf;

use vguide_core::path::Curve;
use vguide_session::{BackendKind, ScenarioSource, SessionOptions};
use vguide_sim::ScenarioConfig;
use vguide_sim::scenario::{FixtureKind, InputKind, PathKind, SpeedKind};

use crate::error::ServeError;

/// What the front end asks for.
#[derive(Debug, Clone)]
pub struct ServeOptions {
    /// The device backend.
    pub backend: BackendKind,
    /// The vendor library.
    pub lib: Option<PathBuf>,
    /// A scenario file (TOML).
    pub config: Option<PathBuf>,
    /// A guide to train on.
    pub guide: Option<PathBuf>,
    /// The address to bind (loopback by default).
    pub bind: IpAddr,
    /// The port (0: any free port).
    pub port: u16,
    /// The token every socket must present (required on a non-loopback bind).
    pub token: Option<String>,
    /// Where logs, studies, recordings and guides go.
    pub out_dir: PathBuf,
    /// Servo rate, Hz.
    pub rate_hz: f64,
    /// Try SCHED_FIFO and CPU pinning.
    pub realtime: bool,
    /// Install the session's signal handlers.
    pub signals: bool,
    /// The CRTK device's namespace (`--device crtk`).
    pub crtk_namespace: Option<String>,
    /// The DDS domain.
    pub crtk_domain: Option<u32>,
    /// Publish the session's state on ROS 2 under this namespace.
    pub ros_state: Option<String>,
}

impl Default for ServeOptions {
    fn default() -> Self {
        Self {
            backend: BackendKind::Sim,
            lib: None,
            config: None,
            guide: None,
            bind: IpAddr::from([127, 0, 0, 1]),
            port: 8080,
            token: None,
            out_dir: PathBuf::from("out/serve"),
            rate_hz: 1000.0,
            realtime: true,
            signals: true,
            crtk_namespace: None,
            crtk_domain: None,
            ros_state: None,
        }
    }
}

/// Checked options.
#[derive(Debug, Clone)]
pub struct ServeConfig {
    /// The session template (backend, library, rate, signals).
    pub session: SessionOptions,
    /// The first scenario.
    pub scenario: ScenarioConfig,
    /// The address to bind.
    pub bind: IpAddr,
    /// The port.
    pub port: u16,
    /// The token, if any.
    pub token: Option<String>,
    /// Output folder.
    pub out_dir: PathBuf,
}

/// The trainer's default scene: three quarters of a 5 cm circle (an open path, so a
/// trial has an end), a target speed that swings between 3 and 7 cm/s along it, passive
/// guidance with speed guidance, and on the simulated device the mouse as the hand.
pub fn default_trainer_scenario() -> ScenarioConfig {
    let mut c = vguide_session::default_scenario();
    c.path.kind = PathKind::Helix;
    c.path.radius = 0.05;
    c.path.pitch = 0.0;
    c.path.turns = 0.75;
    c.path.end_ramp = 0.01;
    c.speed.kind = SpeedKind::Sinusoid;
    c.speed.mean = 0.05;
    c.speed.amplitude = 0.02;
    c.speed.cycles = 1.0;
    c.fixture.kind = FixtureKind::Passive;
    c.fixture.speed_guidance = true;
    c
}

/// Puts the simulated master at rest at the path's start (in the path's frame).
fn start_at_path_start(c: &mut ScenarioConfig) -> Result<(), ServeError> {
    let mut own = c.clone();
    own.registration = Default::default();
    let controller = own
        .build_controller()
        .map_err(|e| ServeError::Option(e.to_string()))?;
    let p = controller.field().path().point(0.0);
    c.initial.position = [p.x, p.y, p.z];
    c.initial.velocity = [0.0; 3];
    Ok(())
}

fn token_ok(token: &str) -> bool {
    (8..=128).contains(&token.len())
        && token
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

impl ServeOptions {
    /// Checks the options and the scenario.
    pub fn validate(&self) -> Result<ServeConfig, ServeError> {
        if !self.bind.is_loopback() && self.token.is_none() {
            return Err(ServeError::Option(format!(
                "--bind {}: not a loopback address, so anyone on the network could drive the device; give --token with a secret every tab must present",
                self.bind
            )));
        }
        if let Some(t) = &self.token {
            if !token_ok(t) {
                return Err(ServeError::Option(format!(
                    "--token: {} characters given; must be 8 to 128 letters, digits, '-' or '_'",
                    t.len()
                )));
            }
        }
        if self.config.is_some() && self.guide.is_some() {
            return Err(ServeError::Option(
                "--config and --guide: give one (a guide can be named inside the config's [path])"
                    .into(),
            ));
        }
        let source = match (&self.config, &self.guide) {
            (Some(f), _) => ScenarioSource::File(f.clone()),
            (_, Some(g)) => ScenarioSource::Guide(g.clone()),
            _ => ScenarioSource::Config(Box::new(default_trainer_scenario())),
        };
        let session = SessionOptions {
            backend: self.backend,
            lib: self.lib.clone(),
            scenario: source,
            rate_hz: self.rate_hz,
            until_stopped: true,
            realtime: self.realtime,
            signals: self.signals,
            log: self.out_dir.join("session.mcap"),
            // A fault latches at zero force and waits for the page's reset button.
            stop_on_fault: false,
            // Trials end at the path's end; the session waits for the next one.
            end_at_path_end: false,
            crtk_namespace: self.crtk_namespace.clone(),
            crtk_domain: self.crtk_domain,
            ros_state: self.ros_state.clone(),
            ..SessionOptions::default()
        };
        let mut scenario = session.validate()?.scenario;
        if self.backend == BackendKind::Sim {
            scenario.input.kind = InputKind::Pointer;
            scenario.input.magnitude = 5.0;
            if self.config.is_none() {
                start_at_path_start(&mut scenario)?;
            }
        }
        // Checked once more as the trainer will start it.
        SessionOptions {
            scenario: ScenarioSource::Config(Box::new(scenario.clone())),
            ..session.clone()
        }
        .validate()?;
        Ok(ServeConfig {
            session,
            scenario,
            bind: self.bind,
            port: self.port,
            token: self.token.clone(),
            out_dir: self.out_dir.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_non_loopback_bind_needs_a_token() {
        let options = ServeOptions {
            bind: "0.0.0.0".parse().unwrap(),
            ..ServeOptions::default()
        };
        let e = options.validate().unwrap_err().to_string();
        assert!(e.contains("--bind 0.0.0.0") && e.contains("--token"), "{e}");
        let with = ServeOptions {
            token: Some("a-long-secret".into()),
            ..options.clone()
        };
        assert!(with.validate().is_ok());
        let short = ServeOptions {
            token: Some("abc".into()),
            ..options
        };
        assert!(
            short
                .validate()
                .unwrap_err()
                .to_string()
                .contains("8 to 128")
        );
    }

    #[test]
    fn the_default_scene_is_an_open_path_starting_at_the_hand() {
        let c = ServeOptions::default().validate().unwrap();
        let controller = c.scenario.build_controller().unwrap();
        let path = controller.field().path();
        assert!(!path.is_closed());
        let start = path.point(0.0);
        assert!(
            (start.coords - vguide_core::path::Vector::from(c.scenario.initial.position)).norm()
                < 1e-12
        );
        assert_eq!(c.scenario.input.kind, InputKind::Pointer);
    }
}
