//! The trainer's state: one session (restarted when the path or its speed profile
//! changes), who controls it, the study, the trial under way and the demonstration being
//! recorded. Every socket command lands in [`Trainer::handle`]; the broadcaster calls
//! [`Trainer::poll`] at 60 Hz. Trials and their scoring are in [`trials`]; guides,
//! registration and recording in [`guides`].

mod guides;
mod trials;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde_json::{Value, json};
use vguide_core::path::{Curve, Point, Vector};
use vguide_demo::Guide;
use vguide_device::command::LoopCommand;
use vguide_experiment::protocol::Condition;
use vguide_log::ClosedTrialLog;
use vguide_session::{ScenarioSource, SessionHandle, SessionOptions};
use vguide_sim::ScenarioConfig;
use vguide_sim::scenario::{FixtureKind, PathKind, SpeedKind};

use crate::options::ServeConfig;
use crate::protocol::{Command, Gains};
use crate::scene;
use crate::study::{Planned, ResultRow, Study};

/// Distance before an open path's end at which a trial is done, m.
pub const END_TOLERANCE_M: f64 = vguide_session::config::END_TOLERANCE_M;
/// Longest trial, s; a trial still running then ends as not completed.
pub const MAX_TRIAL_S: f64 = 300.0;
/// Longest wait for a trial log to close, s.
const CLOSE_WAIT: Duration = Duration::from_secs(3);

/// A trial under way.
#[derive(Debug)]
struct RunningTrial {
    mark: u32,
    planned: Planned,
    log: PathBuf,
    in_study: bool,
    progress: f64,
    last_s: Option<f64>,
    started: Instant,
    ending: bool,
    completed: bool,
}

/// A demonstration being recorded.
#[derive(Debug)]
struct Recording {
    mark: u32,
    log: PathBuf,
    fixture: FixtureKind,
}

/// The trainer.
pub struct Trainer {
    config: ServeConfig,
    scenario: ScenarioConfig,
    session: Option<SessionHandle>,
    controller: Option<u64>,
    study: Option<Study>,
    trial: Option<RunningTrial>,
    marks: u32,
    free_trials: u32,
    free_rows: Vec<ResultRow>,
    recording: Option<Recording>,
    preview: Option<Guide>,
    closed: Vec<ClosedTrialLog>,
    outbox: Vec<Value>,
    scene: Value,
    path_length: f64,
    path_closed: bool,
}

/// The first free name `stem-NNN.ext` in `dir`.
fn fresh_file(dir: &Path, stem: &str, ext: &str) -> PathBuf {
    (1..)
        .map(|n| dir.join(format!("{stem}-{n:03}.{ext}")))
        .find(|p| !p.exists())
        .unwrap_or_else(|| dir.join(format!("{stem}.{ext}")))
}

fn condition_of(s: &ScenarioConfig) -> Condition {
    Condition {
        fixture: s.fixture.kind,
        speed_guidance: s.fixture.speed_guidance && s.fixture.kind != FixtureKind::None,
        fading: false,
    }
}

impl Trainer {
    /// Starts the first session.
    pub fn new(config: ServeConfig) -> Result<Self, String> {
        std::fs::create_dir_all(&config.out_dir)
            .map_err(|e| format!("{}: {e}", config.out_dir.display()))?;
        let scenario = config.scenario.clone();
        let mut trainer = Self {
            config,
            scenario: scenario.clone(),
            session: None,
            controller: None,
            study: None,
            trial: None,
            marks: 0,
            free_trials: 0,
            free_rows: Vec::new(),
            recording: None,
            preview: None,
            closed: Vec::new(),
            outbox: Vec::new(),
            scene: Value::Null,
            path_length: 0.0,
            path_closed: false,
        };
        trainer.restart(scenario)?;
        Ok(trainer)
    }

    /// The session running now.
    pub fn session(&self) -> Option<&SessionHandle> {
        self.session.as_ref()
    }

    /// The scene message (path, speeds, workspace, device).
    pub fn scene(&self) -> &Value {
        &self.scene
    }

    /// The connection in control, if any.
    pub fn controller(&self) -> Option<u64> {
        self.controller
    }

    fn live(&self) -> Result<&SessionHandle, String> {
        self.session
            .as_ref()
            .ok_or_else(|| "no session is running".to_string())
    }

    /// Validates `scenario` as a session, then replaces the running session with it. On a
    /// refusal the running session goes on untouched.
    fn restart(&mut self, scenario: ScenarioConfig) -> Result<(), String> {
        if self.trial.is_some() || self.recording.is_some() {
            return Err("finish or abort the trial (or recording) under way first".into());
        }
        let options = SessionOptions {
            scenario: ScenarioSource::Config(Box::new(scenario.clone())),
            until_stopped: true,
            log: fresh_file(&self.config.out_dir, "session", "mcap"),
            ..self.config.session.clone()
        };
        let session_config = options.validate().map_err(|e| e.to_string())?;
        let controller = scenario.build_controller().map_err(|e| e.to_string())?;
        if let Some(old) = self.session.take() {
            old.stop();
            let _ = old.wait();
        }
        let handle = vguide_session::start(session_config).map_err(|e| e.to_string())?;
        let path = controller.field().path();
        self.path_length = path.length();
        self.path_closed = path.is_closed();
        self.scene = scene::scene(&scenario, &controller, &handle);
        self.outbox.push(self.scene.clone());
        self.scenario = scenario;
        self.session = Some(handle);
        Ok(())
    }

    /// Ends the session (zero force, device disabled), closes its logs and reports.
    pub fn shutdown(&mut self) -> Result<vguide_session::SessionReport, String> {
        self.end_trial(false);
        let session = self
            .session
            .take()
            .ok_or_else(|| "no session was running".to_string())?;
        session.stop();
        session.wait().map_err(|e| e.to_string())
    }

    /// Zero force at once, and the pointer hand lets go: the session waits.
    fn release_force(&mut self) {
        if let Some(s) = &self.session {
            let _ = s.send(LoopCommand::Release);
            if let Some(p) = s.pointer() {
                p.clear();
            }
        }
    }

    /// A socket went away. If it was in control, force goes to zero at the next tick and
    /// the trial under way is abandoned.
    pub fn disconnected(&mut self, conn: u64) {
        if self.controller == Some(conn) {
            self.release_force();
            self.end_trial(false);
            self.controller = None;
        }
    }

    fn take_control(&mut self, conn: u64) -> Result<(), String> {
        match self.controller {
            Some(c) if c != conn => Err(
                "another tab controls this session; this one watches (release control there, or close it)"
                    .into(),
            ),
            _ => {
                self.controller = Some(conn);
                Ok(())
            }
        }
    }

    /// Carries out one command from connection `conn`; the reply's payload or an error.
    pub fn handle(&mut self, conn: u64, command: Command) -> Result<Value, String> {
        if command.needs_control() {
            self.take_control(conn)?;
        }
        match command {
            Command::Hello {} => Ok(json!({"scene": self.scene, "you": conn})),
            Command::TakeControl {} => self.take_control(conn).map(|()| json!({})),
            Command::ReleaseControl {} => {
                if self.controller == Some(conn) {
                    self.release_force();
                    self.end_trial(false);
                    self.controller = None;
                }
                Ok(json!({}))
            }
            Command::SetFixture { kind } => {
                let kind: FixtureKind = serde_json::from_value(Value::String(kind.clone()))
                    .map_err(|_| {
                        format!(
                            "kind = {kind:?}: must be one of none, free, passive, active, impedance"
                        )
                    })?;
                self.change(|s| s.fixture.kind = kind)
            }
            Command::SetSpeedGuidance { on } => self.change(|s| s.fixture.speed_guidance = on),
            Command::SetGains(g) => self.change(|s| apply_gains(s, &g)),
            Command::SetSpeed { value } => {
                let mut next = self.scenario.clone();
                next.speed.kind = SpeedKind::Constant;
                next.speed.value = value;
                if next.path.kind == PathKind::Guide {
                    return Err("a guide carries its own speed profile: load another path to set a constant speed".into());
                }
                self.restart(next).map(|()| json!({}))
            }
            Command::LoadGuide { name, json } => self.load_guide(&name, &json),
            Command::Pointer { x, y, z } => self.pointer(Some(Vector::new(x, y, z))),
            Command::PointerRelease {} => self.pointer(None),
            Command::PlaceHere {} => self.place_here(),
            Command::ResetFault {} => self.send(LoopCommand::ResetFault),
            Command::Pause {} => self.send(LoopCommand::PauseGuidance),
            Command::Resume {} => self.send(LoopCommand::ResumeGuidance),
            Command::StudyStart(spec) => {
                if self.trial.is_some() {
                    return Err("finish or abort the trial under way first".into());
                }
                let study = Study::new(spec, &self.config.out_dir)?;
                let plan: Vec<Value> = study
                    .plan
                    .iter()
                    .map(|p| json!({"condition": p.condition.name(), "trial": p.trial}))
                    .collect();
                let dir = study.dir.display().to_string();
                self.study = Some(study);
                Ok(json!({"plan": plan, "dir": dir}))
            }
            Command::TrialStart {} => self.start_trial(),
            Command::TrialAbort {} => {
                if self.trial.is_none() {
                    return Err("no trial is under way".into());
                }
                self.end_trial(false);
                Ok(json!({}))
            }
            Command::RecordStart {} => self.record_start(),
            Command::RecordStop {} => self.record_stop(),
            Command::RecordSave { name } => self.record_save(&name),
            Command::RecordDiscard {} => {
                self.preview = None;
                Ok(json!({}))
            }
        }
    }

    fn send(&self, command: LoopCommand) -> Result<Value, String> {
        self.live()?
            .send(command)
            .map(|()| json!({}))
            .map_err(|e| e.to_string())
    }

    /// A blended change of the fixture or coupling; the scene's copy follows.
    fn change(&mut self, f: impl Fn(&mut ScenarioConfig)) -> Result<Value, String> {
        self.live()?.update(&f).map_err(|e| e.to_string())?;
        f(&mut self.scenario);
        self.scene["fixture"] = scene::fixture_json(&self.scenario);
        self.outbox.push(self.scene.clone());
        Ok(json!({}))
    }

    fn pointer(&self, target: Option<Vector>) -> Result<Value, String> {
        let cell = self.live()?.pointer().ok_or_else(|| {
            "this session's hand is a real device, not the mouse (start with --device sim)"
                .to_string()
        })?;
        match target {
            Some(p) => cell.store(&p),
            None => cell.clear(),
        }
        Ok(json!({}))
    }

    /// One broadcaster step: follows the trial, scores closed trials, and returns the state
    /// frame and the messages for every socket. `Err` once the session ended on its own (a
    /// signal): the server then stops.
    pub fn poll(&mut self) -> Result<(Option<String>, Vec<Value>), String> {
        let session = self.live()?;
        if session.is_finished() {
            return Err("the session ended".into());
        }
        let (closed, snapshot, fault) = (
            session.closed_trial_logs(),
            session.snapshot(),
            session.fault(),
        );
        self.closed.extend(closed);
        if let Some((record, _)) = &snapshot {
            self.follow_trial(record.s);
        }
        self.score();
        let frame = snapshot.map(|(record, tick)| self.state_frame(&record, tick, fault));
        Ok((frame, std::mem::take(&mut self.outbox)))
    }

    fn state_frame(
        &self,
        record: &vguide_device::record::TickRecord,
        tick: u64,
        fault: Option<String>,
    ) -> String {
        let mut v = vguide_log::writer::tick_json(record);
        v["type"] = json!("state");
        v["tick"] = json!(tick);
        v["controller"] = json!(self.controller);
        v["fault_reason"] = json!(fault);
        v["recording"] = json!(self.recording.is_some());
        v["trial"] = match &self.trial {
            Some(t) => json!({
                "condition": t.planned.condition.name(),
                "trial": t.planned.trial,
                "progress": t.progress,
                "in_study": t.in_study,
            }),
            None => Value::Null,
        };
        v.to_string()
    }

    /// The master's position now, device frame, m.
    pub fn master(&self) -> Option<Point> {
        self.session.as_ref()?.snapshot().map(|(r, _)| r.xm)
    }
}

fn apply_gains(s: &mut ScenarioConfig, g: &Gains) {
    let f = &mut s.fixture;
    for (slot, v) in [
        (&mut f.k_tau, g.k_tau),
        (&mut f.k_sv, g.k_sv),
        (&mut f.k_pf, g.k_pf),
        (&mut f.k_c, g.k_c),
        (&mut s.coupling.stiffness, g.stiffness),
    ] {
        if let Some(v) = v {
            *slot = v;
        }
    }
}
