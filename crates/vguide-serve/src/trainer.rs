//! The trainer's state: one session (restarted when the path or its speed profile
//! changes), who controls it, the study, the trial under way and the demonstration being
//! recorded. Every socket command lands in [`Trainer::handle`]; the broadcaster calls
//! [`Trainer::poll`] at 60 Hz.

use std::collections::BTreeMap;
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
pub const END_TOLERANCE_M: f64 = 0.002;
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

    fn load_guide(&mut self, name: &str, text: &str) -> Result<Value, String> {
        let file = PathBuf::from(format!("{name}.json"));
        let guide = Guide::from_json(text, &file).map_err(|e| e.to_string())?;
        let path = self.save_guide(name, &guide)?;
        self.train_on(&path, &guide)?;
        Ok(json!({"saved": path.display().to_string()}))
    }

    fn save_guide(&self, name: &str, guide: &Guide) -> Result<PathBuf, String> {
        let dir = self.config.out_dir.join("guides");
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let path = dir.join(format!("{name}.json"));
        if path.exists() {
            return Err(format!(
                "{} exists: give the guide another name",
                path.display()
            ));
        }
        guide.save(&path).map_err(|e| e.to_string())?;
        Ok(path)
    }

    fn train_on(&mut self, path: &Path, guide: &Guide) -> Result<(), String> {
        let mut next = self.scenario.clone();
        next.path.kind = PathKind::Guide;
        next.path.file = Some(std::fs::canonicalize(path).map_err(|e| e.to_string())?);
        next.registration = Default::default();
        next.initial.position = guide.points[0];
        next.initial.velocity = [0.0; 3];
        self.restart(next)
    }

    fn place_here(&mut self) -> Result<Value, String> {
        let (record, _) = self
            .live()?
            .snapshot()
            .ok_or_else(|| "no tick yet: wait for the session to start".to_string())?;
        let mut next = self.scenario.clone();
        let mut in_own_frame = next.clone();
        in_own_frame.registration = Default::default();
        let start_path = in_own_frame
            .build_controller()
            .map_err(|e| e.to_string())?
            .field()
            .path()
            .point(0.0);
        let placed = next
            .registration()
            .map_err(|e| e.to_string())?
            .placed_at(&start_path, &record.xm);
        next.registration.translation = placed.translation_m().into();
        let controller = next.build_controller().map_err(|e| e.to_string())?;
        let workspace = self.live()?.capabilities().workspace;
        scene::check_fits(controller.field().path(), &workspace)?;
        next.initial.position = in_own_frame.initial.position;
        self.restart(next)?;
        Ok(json!({"translation": placed.translation_m().as_slice()}))
    }

    fn start_trial(&mut self) -> Result<Value, String> {
        if self.trial.is_some() || self.recording.is_some() {
            return Err("a trial or a recording is already under way".into());
        }
        let (planned, in_study) = match &self.study {
            Some(study) => match study.upcoming() {
                Some(p) => (p.clone(), true),
                None => return Err("the study is complete: start another one".into()),
            },
            None => (
                Planned {
                    condition: condition_of(&self.scenario),
                    trial: self.free_trials + 1,
                },
                false,
            ),
        };
        if in_study {
            let c = planned.condition;
            self.change(|s| {
                s.fixture.kind = c.fixture;
                s.fixture.speed_guidance = c.speed_guidance;
            })?;
        }
        let log = match &self.study {
            Some(study) => study.log_path(&planned),
            None => {
                let dir = self.config.out_dir.join("trials");
                std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
                fresh_file(&dir, "trial", "mcap")
            }
        };
        let subject = self
            .study
            .as_ref()
            .map_or(String::new(), |s| s.spec.subject.clone());
        let metadata: BTreeMap<String, String> = [
            ("subject", subject),
            ("condition", planned.condition.name().to_string()),
            ("trial", planned.trial.to_string()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
        self.marks += 1;
        let session = self.live()?;
        session
            .send(LoopCommand::ResumeGuidance)
            .map_err(|e| e.to_string())?;
        session
            .start_trial(self.marks, &log, metadata)
            .map_err(|e| e.to_string())?;
        let reply = json!({
            "condition": planned.condition.name(),
            "trial": planned.trial,
            "log": log.display().to_string(),
        });
        self.trial = Some(RunningTrial {
            mark: self.marks,
            planned,
            log,
            in_study,
            progress: 0.0,
            last_s: None,
            started: Instant::now(),
            ending: false,
            completed: false,
        });
        Ok(reply)
    }

    /// Sends the end mark of the trial under way (its log closes; `poll` scores it).
    fn end_trial(&mut self, completed: bool) {
        let Some(trial) = self.trial.as_mut() else {
            return;
        };
        if !trial.ending {
            trial.ending = true;
            trial.completed = completed;
            if let Some(s) = &self.session {
                let _ = s.end_trial(trial.mark);
            }
        }
        if !completed {
            // An abandoned trial is not scored; its log stays on disk.
            let mark = trial.mark;
            self.trial = None;
            self.outbox
                .push(json!({"type": "trial_aborted", "mark": mark}));
        }
    }

    fn record_start(&mut self) -> Result<Value, String> {
        if self.trial.is_some() || self.recording.is_some() {
            return Err("a trial or a recording is already under way".into());
        }
        let fixture = self.scenario.fixture.kind;
        self.change(|s| s.fixture.kind = FixtureKind::Free)?;
        let dir = self.config.out_dir.join("recordings");
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let log = fresh_file(&dir, "demo", "mcap");
        self.marks += 1;
        let metadata = [("recording".to_string(), "demonstration".to_string())].into();
        let session = self.live()?;
        session
            .send(LoopCommand::ResumeGuidance)
            .map_err(|e| e.to_string())?;
        session
            .start_trial(self.marks, &log, metadata)
            .map_err(|e| e.to_string())?;
        self.recording = Some(Recording {
            mark: self.marks,
            log,
            fixture,
        });
        Ok(json!({}))
    }

    /// Waits for trial log `mark` to close.
    fn wait_closed(&mut self, mark: u32) -> Result<ClosedTrialLog, String> {
        let deadline = Instant::now() + CLOSE_WAIT;
        loop {
            if let Some(s) = &self.session {
                self.closed.extend(s.closed_trial_logs());
            }
            if let Some(i) = self.closed.iter().position(|c| c.trial == mark) {
                return Ok(self.closed.remove(i));
            }
            if Instant::now() > deadline {
                return Err("the log did not close in time".into());
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    fn record_stop(&mut self) -> Result<Value, String> {
        let recording = self
            .recording
            .take()
            .ok_or_else(|| "no recording is under way".to_string())?;
        self.live()?
            .end_trial(recording.mark)
            .map_err(|e| e.to_string())?;
        let closed = self.wait_closed(recording.mark)?;
        let previous = recording.fixture;
        self.change(|s| s.fixture.kind = previous)?;
        closed.outcome.map_err(|e| e.to_string())?;
        let csv = recording.log.with_extension("csv");
        crate::recording::write_demonstration(&recording.log, &csv)?;
        let guide = vguide_demo::import(&csv, &vguide_demo::ImportOptions::default())
            .map_err(|e| format!("the recording did not make a guide: {e}"))?;
        let preview = scene::guide_preview(&guide);
        self.preview = Some(guide);
        Ok(json!({"csv": csv.display().to_string(), "preview": preview}))
    }

    fn record_save(&mut self, name: &str) -> Result<Value, String> {
        let guide = self
            .preview
            .clone()
            .ok_or_else(|| "nothing to save: record a demonstration first".to_string())?;
        let path = self.save_guide(name, &guide)?;
        self.train_on(&path, &guide)?;
        self.preview = None;
        Ok(json!({"saved": path.display().to_string()}))
    }

    /// Follows the trial under way: forward progress (unwrapped on a closed path) and the
    /// end of the path or the time limit.
    fn follow_trial(&mut self, s: f64) {
        let (length, closed) = (self.path_length, self.path_closed);
        let Some(trial) = self.trial.as_mut() else {
            return;
        };
        if trial.ending || !s.is_finite() {
            return;
        }
        if let Some(last) = trial.last_s {
            let mut ds = s - last;
            if closed {
                if ds < -length / 2.0 {
                    ds += length;
                } else if ds > length / 2.0 {
                    ds -= length;
                }
            }
            trial.progress += ds;
        }
        trial.last_s = Some(s);
        let done = if closed {
            trial.progress >= length
        } else {
            s >= length - END_TOLERANCE_M
        };
        if done {
            self.end_trial(true);
        } else if trial.started.elapsed().as_secs_f64() > MAX_TRIAL_S {
            self.end_trial(false);
        }
    }

    /// Scores the trial whose log closed.
    fn score(&mut self) {
        let Some(mark) = self.trial.as_ref().filter(|t| t.ending).map(|t| t.mark) else {
            return;
        };
        let Some(i) = self.closed.iter().position(|c| c.trial == mark) else {
            return;
        };
        let closed = self.closed.remove(i);
        let Some(trial) = self.trial.take() else {
            return;
        };
        let message = match crate::recording::score(&closed, &trial.log) {
            Ok(summary) => {
                let subject = self
                    .study
                    .as_ref()
                    .map_or(String::new(), |s| s.spec.subject.clone());
                let profile = scene::profile_label(&self.scenario);
                let row = ResultRow::new(
                    &subject,
                    &trial.planned,
                    &profile,
                    &summary,
                    trial.completed,
                );
                let saved = if trial.in_study {
                    self.study.as_mut().map(|s| s.finish(row.clone()))
                } else {
                    self.free_trials += 1;
                    self.free_rows.push(row.clone());
                    None
                };
                let mut m = json!({"type": "trial_result", "row": row, "log": trial.log.display().to_string()});
                match saved {
                    Some(Ok(path)) => m["results"] = json!(path.display().to_string()),
                    Some(Err(e)) => m["error"] = json!(format!("results.csv: {e}")),
                    None => {}
                }
                if let Some(study) = &self.study {
                    m["study_done"] = json!(study.upcoming().is_none());
                }
                m
            }
            Err(e) => json!({"type": "error", "message": e}),
        };
        self.outbox.push(message);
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
