//! `vguide crtk-sim`: the built-in simulated device served as a CRTK device over ROS 2, as
//! sawSensablePhantom serves an Omni, for tests and demos without hardware. The scenario's
//! `[device]`, `[input]` and `[initial]` tables make the device and its scripted hand;
//! the hand's script starts at each `enable`.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use vguide_crtk::CrtkConfig;
use vguide_crtk::peer::{self, PeerOptions, PeerReport};
use vguide_device::clock::MonotonicClock;
use vguide_sim::realtime::SimulatedDevice;

use crate::config::{ScenarioSource, SessionOptions};
use crate::error::SessionError;
use crate::guard::Guard;

/// What `vguide crtk-sim` asks for.
#[derive(Debug, Clone)]
pub struct CrtkSimOptions {
    /// The scenario whose device and hand are served.
    pub scenario: ScenarioSource,
    /// Namespace (over `[crtk] namespace`).
    pub namespace: Option<String>,
    /// Domain (over `[crtk] domain_id`).
    pub domain: Option<u32>,
    /// `measured_cp` rate, Hz (1 to 1000).
    pub publish_hz: f64,
    /// Serve this long, s (`None`: until a signal).
    pub duration_s: Option<f64>,
    /// Take `servo_cp` set-points too (serve as a position-controlled arm).
    pub servo_cp: bool,
    /// Install SIGINT/SIGTERM/SIGHUP handlers.
    pub signals: bool,
}

impl Default for CrtkSimOptions {
    fn default() -> Self {
        Self {
            scenario: ScenarioSource::Default,
            namespace: None,
            domain: None,
            publish_hz: 500.0,
            duration_s: None,
            servo_cp: false,
            signals: true,
        }
    }
}

/// Checks the options, then serves until stopped or the duration has passed; `on_ready`
/// is called with the checked configuration just before serving starts.
pub fn run(
    options: &CrtkSimOptions,
    on_ready: impl FnOnce(&CrtkConfig, &PeerOptions),
) -> Result<PeerReport, SessionError> {
    if !(1.0..=1000.0).contains(&options.publish_hz) {
        return Err(SessionError::BadOption {
            flag: "--rate",
            value: vguide_core::range::number(options.publish_hz),
            range: "1 to 1000 Hz".into(),
        });
    }
    let session = SessionOptions {
        scenario: options.scenario.clone(),
        crtk_namespace: options.namespace.clone(),
        crtk_domain: options.domain,
        duration_s: Some(options.duration_s.unwrap_or(1.0)),
        ..SessionOptions::default()
    };
    let config = SessionOptions {
        backend: crate::BackendKind::Crtk,
        ..session
    }
    .validate()?;
    let scenario = config
        .scenario
        .build()
        .map_err(|source| SessionError::Scenario {
            origin: config.origin.clone(),
            source,
        })?;
    let (device, input) = (scenario.device, scenario.input);
    let path = scenario.controller.field().path().clone();
    let max_force = config.scenario.device.max_force;
    let make = move || {
        SimulatedDevice::new(
            device.clone(),
            input.clone(),
            path.clone(),
            MonotonicClock::default(),
            max_force,
        )
    };
    let peer_options = PeerOptions {
        publish_hz: options.publish_hz,
        duration: options.duration_s.map(Duration::from_secs_f64),
        position_commands: options.servo_cp,
        ..PeerOptions::default()
    };
    let stop = Arc::new(AtomicBool::new(false));
    let _guard = Guard::new(stop.clone(), options.signals)?;
    on_ready(&config.crtk, &peer_options);
    Ok(peer::serve(&config.crtk, &peer_options, make, &stop)?)
}
