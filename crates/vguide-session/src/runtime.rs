//! Starting a session and steering it: [`start`] opens the backend, builds the controller
//! and the supervisor, starts the MCAP writer and the servo thread, and returns a
//! [`SessionHandle`].

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use serde_json::json;
use vguide_core::path::Curve;
use vguide_crtk::state::StatePublisher;
use vguide_device::command::LoopCommand;
use vguide_device::device::{Capabilities, HapticDevice};
use vguide_device::probe::VectorCell;
use vguide_device::record::TickRecord;
use vguide_device::servo::{LoopConfig, LoopReport, ServoLoop};
use vguide_device::snapshot::Snapshot;
use vguide_device::supervisor::Supervisor;
use vguide_log::{LogHeader, WriterHandle};
use vguide_sim::ScenarioConfig;

use crate::backend::BackendKind;
use crate::config::SessionConfig;
use crate::driver::SessionDevice;
use crate::error::SessionError;
use crate::guard::{self, Guard};
use crate::open::{Parts, open_crtk, open_dhd, open_hd, open_sim, spin_clock};
use crate::report::SessionReport;

/// Room for commands between two ticks.
const COMMAND_CAPACITY: usize = 256;
/// Room for log events (64 s at 1 kHz) should the writer stall.
const LOG_CAPACITY: usize = 1 << 16;

type ServoOutcome = (Result<(LoopReport, Vec<String>), String>, Vec<String>);

/// A running session.
pub struct SessionHandle {
    snapshot: Arc<Snapshot>,
    commands: Mutex<rtrb::Producer<LoopCommand>>,
    stop: Arc<AtomicBool>,
    scenario: Mutex<ScenarioConfig>,
    servo: JoinHandle<ServoOutcome>,
    writer: WriterHandle,
    config: SessionConfig,
    notes: Vec<String>,
    header: LogHeader,
    capabilities: Capabilities,
    pointer: Option<Arc<VectorCell>>,
    ros_state: Option<StatePublisher>,
    _guard: Guard,
}

/// What the user should know when `[safety] max_force` is above the device's rating: it is
/// capped, or with `--unsafe-limits` it is not.
fn rating_note(config: &SessionConfig, rating_n: f64) -> Option<String> {
    let asked = config.safety.max_force_n;
    if !(rating_n.is_finite() && rating_n > 0.0 && asked > rating_n) {
        return None;
    }
    Some(if config.unsafe_limits {
        format!(
            "warning: --unsafe-limits: safety.max_force = {asked} N applies above the device's rating of {rating_n} N, and its continuous rating no longer caps the mean force (logged as unsafe_limits in the session's metadata)"
        )
    } else {
        format!(
            "note: safety.max_force = {asked} N is above the device's rating; {rating_n} N applies (--unsafe-limits raises it)"
        )
    })
}

/// Starts a session on the configured backend and returns its handle at once.
pub fn start(config: SessionConfig) -> Result<SessionHandle, SessionError> {
    match config.backend {
        BackendKind::Sim => launch(open_sim(&config)?, config),
        BackendKind::OpenHaptics => launch(open_hd(&config)?, config),
        BackendKind::ForceDimension => launch(open_dhd(&config)?, config),
        BackendKind::Crtk => launch(open_crtk(&config)?, config),
    }
}

/// Starts a session and waits for its end, calling `on_status` about five times a second
/// with the newest tick.
pub fn run(
    config: SessionConfig,
    mut on_status: impl FnMut(&TickRecord),
) -> Result<SessionReport, SessionError> {
    let handle = start(config)?;
    while !handle.is_finished() {
        std::thread::sleep(Duration::from_millis(200));
        if let Some((record, _)) = handle.snapshot() {
            on_status(&record);
        }
    }
    handle.wait()
}

fn log_header<D: HapticDevice>(
    config: &SessionConfig,
    device: &D,
    controller: &vguide_core::controller::Controller,
    supervisor: &Supervisor,
) -> LogHeader {
    let caps = device.capabilities();
    let path = controller.field().path();
    let (length, closed) = (path.length(), path.is_closed());
    let s = &config.session;
    let config_json = json!({
        "source": config.origin,
        "device": config.backend.name(),
        "rate_hz": config.rate_hz,
        "ticks": config.ticks,
        "scenario": serde_json::to_value(&config.scenario).unwrap_or_default(),
        "safety": serde_json::to_value(config.safety).unwrap_or_default(),
        "session": serde_json::to_value(s).unwrap_or_default(),
        "path": { "length": length, "closed": closed },
        "force_limit_n": supervisor.force_limit(),
        "unsafe_limits": config.unsafe_limits,
        "capabilities": {
            "model": caps.model,
            "nominal_max_force_n": caps.nominal_max_force_n,
            "continuous_max_force_n": caps.continuous_max_force_n,
            "nominal_rate_hz": caps.nominal_rate_hz,
        },
    });
    let metadata: BTreeMap<String, String> = [
        ("vguide_version", env!("CARGO_PKG_VERSION").to_string()),
        ("device", config.backend.name().to_string()),
        ("model", caps.model.clone()),
        ("rate_hz", config.rate_hz.to_string()),
        ("subject", s.subject.clone()),
        ("condition", s.condition.clone()),
        ("trial", s.trial.map_or(String::new(), |t| t.to_string())),
        ("path_length_m", length.to_string()),
        ("unsafe_limits", config.unsafe_limits.to_string()),
        ("path_closed", closed.to_string()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    LogHeader {
        config: config_json,
        metadata,
    }
}

fn launch<D: SessionDevice>(
    parts: Parts<D>,
    config: SessionConfig,
) -> Result<SessionHandle, SessionError> {
    // Connected before the log is opened: a slave that is not there leaves no file.
    let slave = crate::open::open_slave(&config)?;
    let caps = parts.device.capabilities();
    let mut supervisor = Supervisor::new(config.safety, config.rate_hz, caps.nominal_max_force_n)
        .map_err(|source| SessionError::Safety {
            origin: config.origin.clone(),
            source,
        })?
        .with_device_limits(caps.continuous_max_force_n, caps.workspace);
    let mut parts = parts;
    parts
        .notes
        .extend(rating_note(&config, caps.nominal_max_force_n));
    if config.unsafe_limits {
        supervisor = supervisor.above_device_ratings();
    }
    if let Some(dir) = config.log.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| SessionError::Io {
            what: format!("creating {}", dir.display()),
            source,
        })?;
    }
    let stop = Arc::new(AtomicBool::new(false));
    let guard = Guard::new(stop.clone(), config.signals)?;
    let (log_tx, log_rx) = rtrb::RingBuffer::new(LOG_CAPACITY);
    let header = log_header(&config, &parts.device, &parts.controller, &supervisor);
    let path_vertices = {
        let path = parts.controller.field().path();
        let n = 400;
        (0..=n)
            .map(|i| path.point(path.length() * i as f64 / n as f64))
            .collect::<Vec<_>>()
    };
    let writer = vguide_log::spawn_writer(&config.log, log_rx, header.clone())?;
    let (command_tx, command_rx) = rtrb::RingBuffer::new(COMMAND_CAPACITY);
    let snapshot = Arc::new(Snapshot::default());
    let loop_config = LoopConfig {
        rate_hz: config.rate_hz,
        ticks: config.ticks,
        blend_s: config.session.blend,
        stop_on_fault: config.stop_on_fault,
        end_at_s: config.end_at_s,
        gravity: config.gravity,
        ..LoopConfig::default()
    };
    let mut servo = ServoLoop::new(
        parts.device,
        parts.controller,
        supervisor,
        spin_clock(),
        loop_config,
    )
    .with_log(log_tx)
    .with_stop(stop.clone())
    .with_snapshot(snapshot.clone())
    .with_commands(command_rx);
    if let Some(cell) = parts.hand_force {
        servo = servo.with_hand_force(cell);
    }
    if let Some(slave) = slave {
        servo = servo.with_slave(slave);
    }
    let (realtime, rate) = (config.realtime, config.rate_hz);
    let thread = std::thread::Builder::new()
        .name("vguide-servo".into())
        .spawn(move || {
            let warnings = if realtime {
                vguide_device::rt::make_current_thread_realtime(
                    80,
                    Some(vguide_device::rt::servo_cpu()),
                )
            } else {
                Vec::new()
            };
            (D::drive(servo, rate), warnings)
        })
        .map_err(|source| SessionError::Io {
            what: "starting the servo thread".into(),
            source,
        })?;
    let ros_state = match &config.ros_state {
        Some(c) => Some(StatePublisher::start(
            c,
            snapshot.clone(),
            path_vertices,
            "base",
        )?),
        None => None,
    };
    Ok(SessionHandle {
        ros_state,
        snapshot,
        commands: Mutex::new(command_tx),
        stop,
        scenario: Mutex::new(config.scenario.clone()),
        servo: thread,
        writer,
        config,
        notes: parts.notes,
        header,
        capabilities: caps,
        pointer: parts.pointer,
        _guard: guard,
    })
}

impl SessionHandle {
    /// The newest tick and the number of ticks so far (`None` before the first). Lock-free,
    /// allocation-free, from any thread at any rate.
    pub fn snapshot(&self) -> Option<(TickRecord, u64)> {
        self.snapshot.read()
    }

    /// The snapshot itself, to read from another thread.
    pub fn snapshot_source(&self) -> Arc<Snapshot> {
        self.snapshot.clone()
    }

    /// The session's configuration.
    pub fn config(&self) -> &SessionConfig {
        &self.config
    }

    /// Lines from opening the backend (which library, which device).
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// The device's capabilities (model, ratings, workspace).
    pub fn capabilities(&self) -> &Capabilities {
        &self.capabilities
    }

    /// The target of a pointer-led simulated hand (`[input] kind = "pointer"` on the `sim`
    /// backend), device frame, m.
    pub fn pointer(&self) -> Option<&Arc<VectorCell>> {
        self.pointer.as_ref()
    }

    /// Starts trial `trial`: a log of its own at `path` (the session's header with
    /// `metadata` over it: subject, condition, trial) opens at the mark, and the mark goes
    /// into the session's log too.
    pub fn start_trial(
        &self,
        trial: u32,
        path: &std::path::Path,
        metadata: BTreeMap<String, String>,
    ) -> Result<(), SessionError> {
        let mut header = self.header.clone();
        header.metadata.extend(metadata);
        self.writer.queue_trial_log(vguide_log::TrialLog {
            trial,
            path: path.to_path_buf(),
            header,
        });
        self.send(LoopCommand::TrialStart(trial))
    }

    /// Ends trial `trial`; its log closes at the mark (see
    /// [`closed_trial_logs`](Self::closed_trial_logs)).
    pub fn end_trial(&self, trial: u32) -> Result<(), SessionError> {
        self.send(LoopCommand::TrialEnd(trial))
    }

    /// The latched fault's reason (`None` when there is none, or after a reset). It lags
    /// the loop by the log writer's few milliseconds.
    pub fn fault(&self) -> Option<String> {
        self.writer.fault()
    }

    /// The trial logs closed since the last call.
    pub fn closed_trial_logs(&self) -> Vec<vguide_log::ClosedTrialLog> {
        self.writer.closed_trial_logs()
    }

    /// Sends a command, applied at the start of the next tick.
    pub fn send(&self, command: LoopCommand) -> Result<(), SessionError> {
        let mut tx = self
            .commands
            .lock()
            .map_err(|_| SessionError::CommandsFull)?;
        tx.push(command).map_err(|_| SessionError::CommandsFull)
    }

    /// Changes the fixture or coupling tables of the scenario (kind, gains), validates them
    /// and sends the new fixture and coupling to the loop, which blends to them (bumpless).
    /// A change that does not validate is refused with the key and range, and the session
    /// goes on untouched.
    pub fn update(&self, change: impl FnOnce(&mut ScenarioConfig)) -> Result<(), SessionError> {
        let mut current = self
            .scenario
            .lock()
            .map_err(|_| SessionError::CommandsFull)?;
        let mut next = current.clone();
        change(&mut next);
        let (fixture, coupling) =
            next.fixture_and_coupling()
                .map_err(|source| SessionError::Scenario {
                    origin: "the change".into(),
                    source,
                })?;
        self.send(LoopCommand::SetFixture(fixture))?;
        self.send(LoopCommand::SetCoupling(coupling))?;
        *current = next;
        Ok(())
    }

    /// Asks the loop to stop (zero force, device disabled).
    pub fn stop(&self) {
        self.stop.store(true, Ordering::SeqCst);
    }

    /// True once the servo thread has ended.
    pub fn is_finished(&self) -> bool {
        self.servo.is_finished()
    }

    /// Waits for the session to end, closes the log and reports.
    pub fn wait(mut self) -> Result<SessionReport, SessionError> {
        let joined = self.servo.join();
        if let Some(p) = self.ros_state.take() {
            p.finish();
        }
        let messages = self.writer.finish();
        let (outcome, warnings) = joined.map_err(|_| {
            SessionError::Conflict(format!(
                "the servo thread panicked: force output stopped with it; the log {} was closed",
                self.config.log.display()
            ))
        })?;
        let (servo, backend_notes) = outcome.map_err(SessionError::Conflict)?;
        let mut notes = self.notes;
        notes.extend(warnings);
        notes.extend(backend_notes);
        Ok(SessionReport {
            servo,
            rate_hz: self.config.rate_hz,
            log: self.config.log.clone(),
            messages: messages?,
            notes,
            panicked: guard::panicked(),
        })
    }
}
