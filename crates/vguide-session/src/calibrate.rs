//! Gravity calibration of the master: the stylus is held still at a few poses by a session
//! whose proxy barely moves (the free fixture with a near-zero admittance, so the coupling
//! spring anchors the stylus where it was), and the force that held it there, averaged
//! over the end of each hold, is fitted by [`GravityModel::fit`]. Every hold is an ordinary
//! session: the supervisor's limits, faults and zero force at every end all apply.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use vguide_core::gravity::GravityModel;
use vguide_core::path::{Point, Vector};
use vguide_sim::ScenarioConfig;

use crate::{BackendKind, ScenarioSource, SessionError, SessionOptions};

/// Offsets of the simulated stylus's start for each pose, m (not coplanar, so the affine
/// model is determined).
const SIM_POSES: [[f64; 3]; 5] = [
    [0.0, 0.0, 0.0],
    [0.02, 0.0, 0.0],
    [0.0, 0.02, 0.0],
    [0.0, 0.0, 0.02],
    [-0.02, -0.02, 0.01],
];

/// How a calibration runs.
#[derive(Debug, Clone)]
pub struct GravityCalibration {
    /// The device.
    pub backend: BackendKind,
    /// Its vendor library, if any.
    pub lib: Option<PathBuf>,
    /// The scenario whose `[device]`, `[coupling]` stiffness and `[safety]` the holds use.
    pub scenario: ScenarioConfig,
    /// Poses held, in [1, 5]: one fits a constant, four or more an affine model.
    pub poses: usize,
    /// How long each pose is held, s; the force is averaged over its last third.
    pub hold_s: f64,
    /// Where each hold's session log goes (`pose-K.mcap`).
    pub log_dir: PathBuf,
}

/// What a calibration found.
#[derive(Debug, Clone, PartialEq)]
pub struct GravityFit {
    /// The fitted model.
    pub model: GravityModel,
    /// `(pose, mean holding force)` per pose.
    pub samples: Vec<(Point, Vector)>,
}

impl GravityCalibration {
    /// The hold session's scenario for pose `k`: the free fixture with a near-zero
    /// admittance and damping on the coupling (the proxy anchors the stylus), no hand, no
    /// compensation, force from the first tick; on the simulated device the stylus starts
    /// at pose `k`.
    fn hold_scenario(&self, k: usize) -> ScenarioConfig {
        let mut s = self.scenario.clone();
        s.fixture.kind = vguide_sim::scenario::FixtureKind::Free;
        s.fixture.speed_guidance = false;
        s.coupling.admittance = 1e-4;
        let mass = s.device.mass.max(1e-3);
        s.coupling.coupling_damping = 1.4 * (s.coupling.stiffness * mass).sqrt();
        s.input.kind = vguide_sim::scenario::InputKind::None;
        s.device.gravity_compensation = None;
        // No ramp: the stretch (and so the force) starts at zero and builds as the stylus
        // sags into the spring; a ramp would let it fall freely first (25 mm in 0.1 s at
        // 0.3 N on 60 g, past the stretch limit).
        s.safety.engage_ramp = Some(0.0);
        // And engage at once: the hold starts from rest at zero stretch, so the request
        // is the sag's spring force and nothing else; waiting for it to stay small would
        // wait while the stylus falls.
        s.safety.engage_threshold = Some(5.0);
        if self.backend == BackendKind::Sim {
            let o = SIM_POSES[k];
            for (i, d) in o.iter().enumerate() {
                s.initial.position[i] += d;
            }
        }
        s
    }

    /// Holds each pose in turn (calling `before_pose(k, n)` first, where a person moves a
    /// real stylus) and fits the model.
    pub fn run(
        &self,
        before_pose: &mut dyn FnMut(usize, usize) -> Result<(), SessionError>,
    ) -> Result<GravityFit, SessionError> {
        self.validate()?;
        let mut samples = Vec::new();
        for k in 0..self.poses {
            before_pose(k + 1, self.poses)?;
            samples.push(self.hold(k)?);
        }
        let model = GravityModel::fit(&samples)
            .ok_or_else(|| SessionError::Conflict("no pose gave a holding force to fit".into()))?;
        Ok(GravityFit { model, samples })
    }

    /// Checks the pose count and the hold time.
    pub fn validate(&self) -> Result<(), SessionError> {
        if !(1..=SIM_POSES.len()).contains(&self.poses) {
            return Err(SessionError::OutOfRange {
                key: "--poses".into(),
                value: self.poses.to_string(),
                range: format!("in [1, {}]", SIM_POSES.len()),
            });
        }
        if !(0.5..=30.0).contains(&self.hold_s) {
            return Err(SessionError::OutOfRange {
                key: "--hold".into(),
                value: self.hold_s.to_string(),
                range: "in [0.5, 30] s".into(),
            });
        }
        Ok(())
    }

    /// One hold: the mean position and commanded force over the hold's last third.
    fn hold(&self, k: usize) -> Result<(Point, Vector), SessionError> {
        let options = SessionOptions {
            backend: self.backend,
            lib: self.lib.clone(),
            scenario: ScenarioSource::Config(Box::new(self.hold_scenario(k))),
            duration_s: Some(self.hold_s),
            log: self.log_dir.join(format!("pose-{}.mcap", k + 1)),
            signals: false,
            force: true,
            end_at_path_end: false,
            ..SessionOptions::default()
        };
        let handle = crate::start(options.validate()?)?;
        let started = Instant::now();
        let from = Duration::from_secs_f64(self.hold_s * 2.0 / 3.0);
        let (mut x, mut f, mut n, mut last_tick) = (Vector::zeros(), Vector::zeros(), 0, None);
        while started.elapsed() < Duration::from_secs_f64(self.hold_s + 5.0) {
            match handle.snapshot() {
                Some((r, tick)) if last_tick != Some(tick) && r.t >= from.as_secs_f64() => {
                    x += r.xm.coords;
                    f += r.fcm;
                    n += 1;
                    last_tick = Some(tick);
                }
                _ => {}
            }
            if handle.is_finished() {
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        let report = handle.wait()?;
        if let Some(fault) = report.servo.fault {
            return Err(SessionError::Conflict(format!(
                "pose {}: the hold faulted ({fault}); nothing was fitted",
                k + 1
            )));
        }
        if n == 0 {
            return Err(SessionError::Conflict(format!(
                "pose {}: no sample in the hold's last third",
                k + 1
            )));
        }
        Ok((Point::from(x / n as f64), f / n as f64))
    }
}
