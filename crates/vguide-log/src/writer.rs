//! The MCAP writer thread.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use mcap::records::{MessageHeader, Metadata};
use serde_json::{Value, json};
use thiserror::Error;
use vguide_device::record::{COLUMNS, TickRecord};
use vguide_device::servo::LogEvent;

use crate::trial_log::{ClosedTrialLog, OpenTrial, TrialLog, TrialLogs, note_fault, trial_mark};
use crate::{CONFIG_TOPIC, EVENTS_TOPIC, METADATA_NAME, STATE_TOPIC, TIMING_TOPIC, schema};

/// A log could not be written or read.
#[derive(Debug, Error)]
pub enum LogError {
    /// File trouble.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// MCAP trouble.
    #[error("{path}: {message}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// Another session is writing this log.
    #[error("{path}: another session is writing this log; give each session its own --log")]
    InUse {
        /// The file.
        path: PathBuf,
    },
    /// The file is not an MCAP file at all.
    #[error(
        "{path}: not an MCAP file (it does not start with the MCAP magic bytes); give a session log written by `vguide run`"
    )]
    NotMcap {
        /// The file.
        path: PathBuf,
    },
}

/// Longest time between chunk flushes: bounds what a SIGKILL can lose.
pub const FLUSH_EVERY: Duration = Duration::from_millis(50);

/// What a log holds besides the ticks: the configuration message and the metadata record
/// (vguide's version, device, rate, subject, condition, trial).
#[derive(Debug, Clone, Default)]
pub struct LogHeader {
    /// Written once on `/vguide/config`.
    pub config: Value,
    /// Written as the `vguide` metadata record.
    pub metadata: BTreeMap<String, String>,
}

/// The running writer: stop it with [`WriterHandle::finish`].
pub struct WriterHandle {
    done: Arc<AtomicBool>,
    thread: JoinHandle<Result<u64, LogError>>,
    trials: Arc<TrialLogs>,
}

impl WriterHandle {
    /// Tells the writer the loop has ended, waits for it to drain and close the file, and
    /// returns the number of messages written.
    pub fn finish(self) -> Result<u64, LogError> {
        self.finish_all().0
    }

    /// Queues a per-trial log: it opens at the loop's `TrialStart(trial)` mark and closes at
    /// `TrialEnd(trial)`. Queue it before sending the mark.
    pub fn queue_trial_log(&self, log: TrialLog) {
        if let Ok(mut q) = self.trials.queued.lock() {
            q.push(log);
        }
    }

    /// The latched fault, as the log says it (`None` after a reset).
    pub fn fault(&self) -> Option<String> {
        self.trials.fault.lock().ok().and_then(|f| f.clone())
    }

    /// The trial logs closed since the last call.
    pub fn closed_trial_logs(&self) -> Vec<ClosedTrialLog> {
        self.trials
            .closed
            .lock()
            .map(|mut c| std::mem::take(&mut *c))
            .unwrap_or_default()
    }

    /// Like [`finish`](Self::finish), and also returns the trial logs closed at the end.
    pub fn finish_all(self) -> (Result<u64, LogError>, Vec<ClosedTrialLog>) {
        self.done.store(true, Ordering::SeqCst);
        let result = self.thread.join().unwrap_or_else(|_| {
            Err(LogError::Mcap {
                path: PathBuf::new(),
                message: "the log writer thread panicked".into(),
            })
        });
        let closed = self
            .trials
            .closed
            .lock()
            .map(|mut c| std::mem::take(&mut *c))
            .unwrap_or_default();
        (result, closed)
    }
}

/// The state message: every column by name; non-finite values as null.
pub fn tick_json(r: &TickRecord) -> Value {
    let map: serde_json::Map<String, Value> = COLUMNS
        .iter()
        .zip(r.values())
        .map(|(c, x)| {
            let v = if x.is_finite() { json!(x) } else { Value::Null };
            (c.name.to_string(), v)
        })
        .collect();
    Value::Object(map)
}

type McapWriter = mcap::Writer<BufWriter<File>>;

/// Opens `path` for a new log, holding an exclusive lock on it for as long as the file is
/// open: a second session given the same path is refused before it truncates anything.
fn open_exclusive(path: &Path) -> Result<File, LogError> {
    use std::os::fd::AsRawFd;
    let io = |source| LogError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
        .map_err(io)?;
    // SAFETY: `file` owns a valid descriptor for the duration of the call.
    if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 {
        return Err(LogError::InUse {
            path: path.to_path_buf(),
        });
    }
    file.set_len(0).map_err(io)?;
    Ok(file)
}

/// An open file with its channels.
pub(crate) struct Sink {
    path: PathBuf,
    pub(crate) writer: McapWriter,
    channels: [u16; 4],
    sequence: [u32; 4],
    epoch_ns: u64,
    pub(crate) written: u64,
    last_flush: Instant,
}

pub(crate) const STATE: usize = 0;
pub(crate) const EVENTS: usize = 1;
const TIMING: usize = 2;
const CONFIG: usize = 3;

impl Sink {
    pub(crate) fn err(&self, e: mcap::McapError) -> LogError {
        LogError::Mcap {
            path: self.path.clone(),
            message: e.to_string(),
        }
    }

    pub(crate) fn open(path: &Path, header: &LogHeader) -> Result<Self, LogError> {
        let mcap_err = |e: mcap::McapError| LogError::Mcap {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let file = open_exclusive(path)?;
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Lz4))
            .profile("")
            .chunk_size(Some(1 << 20))
            .create(BufWriter::new(file))
            .map_err(mcap_err)?;
        let topics = [
            (STATE_TOPIC, "vguide.State", schema::state()),
            (EVENTS_TOPIC, "vguide.Event", schema::event()),
            (TIMING_TOPIC, "vguide.Timing", schema::timing()),
            (CONFIG_TOPIC, "vguide.Config", schema::config()),
        ];
        let mut channels = [0u16; 4];
        for (slot, (topic, name, body)) in topics.iter().enumerate() {
            let id = writer
                .add_schema(name, "jsonschema", body.to_string().as_bytes())
                .map_err(mcap_err)?;
            channels[slot] = writer
                .add_channel(id, topic, "json", &BTreeMap::new())
                .map_err(mcap_err)?;
        }
        writer
            .write_metadata(&Metadata {
                name: METADATA_NAME.into(),
                metadata: header.metadata.clone(),
            })
            .map_err(mcap_err)?;
        let epoch_ns = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as u64);
        let mut sink = Self {
            path: path.to_path_buf(),
            writer,
            channels,
            sequence: [0; 4],
            epoch_ns,
            written: 0,
            last_flush: Instant::now(),
        };
        sink.write(CONFIG, 0.0, &header.config)?;
        sink.writer.flush().map_err(|e| sink.err(e))?;
        Ok(sink)
    }

    pub(crate) fn write(&mut self, slot: usize, t: f64, body: &Value) -> Result<(), LogError> {
        let time = self.epoch_ns + (t.max(0.0) * 1e9) as u64;
        self.sequence[slot] += 1;
        let header = MessageHeader {
            channel_id: self.channels[slot],
            sequence: self.sequence[slot],
            log_time: time,
            publish_time: time,
        };
        let result = self
            .writer
            .write_to_known_channel(&header, body.to_string().as_bytes());
        result.map_err(|e| self.err(e))?;
        self.written += 1;
        Ok(())
    }

    pub(crate) fn flush_if_due(&mut self) -> Result<(), LogError> {
        if self.last_flush.elapsed() >= FLUSH_EVERY {
            let result = self.writer.flush();
            result.map_err(|e| self.err(e))?;
            self.last_flush = Instant::now();
        }
        Ok(())
    }
}

/// What an event says on `/vguide/events`.
fn event_json(event: &LogEvent) -> Option<(f64, Value)> {
    let body =
        |t: f64, kind: &str, message: String| json!({"t": t, "kind": kind, "message": message});
    Some(match *event {
        LogEvent::Tick(_) => return None,
        LogEvent::Fault { t, fault } => (t, body(t, "fault", fault.to_string())),
        LogEvent::Engaged { t } => (
            t,
            body(t, "engaged", "safe engage complete: full force".into()),
        ),
        LogEvent::RecoverableError { t } => {
            (t, body(t, "warning", "recoverable device error".into()))
        }
        LogEvent::PassivityActing { t, energy_j } => (
            t,
            body(
                t,
                "passivity",
                format!(
                    "passivity controller acting: the loop generated {:.3e} J at the port; force scaled and damped until the port is passive again",
                    -energy_j
                ),
            ),
        ),
        LogEvent::Command { t, command } => {
            use vguide_device::command::LoopCommand;
            match command {
                LoopCommand::TrialStart(n) | LoopCommand::TrialEnd(n) => {
                    let kind = command.name();
                    let mut b = body(t, kind, format!("{kind} {n}"));
                    b["trial"] = json!(n);
                    (t, b)
                }
                other => (t, body(t, "command", format!("{other:?}"))),
            }
        }
    })
}

/// Timing statistics over one window of ticks.
#[derive(Default)]
struct TimingWindow {
    periods_ns: Vec<u64>,
    compute_ns: Vec<u64>,
    next_s: f64,
}

impl TimingWindow {
    fn push(&mut self, r: &TickRecord) -> Option<Value> {
        if r.period_us.is_finite() {
            self.periods_ns.push((r.period_us * 1e3) as u64);
        }
        self.compute_ns.push((r.compute_us.max(0.0) * 1e3) as u64);
        if self.next_s == 0.0 {
            self.next_s = 1.0;
        }
        if r.t < self.next_s {
            return None;
        }
        self.next_s += 1.0;
        let q = |v: &mut Vec<u64>, p: f64| {
            if v.is_empty() {
                return 0.0;
            }
            v.sort_unstable();
            v[((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1] as f64 / 1e3
        };
        let (p, c) = (&mut self.periods_ns, &mut self.compute_ns);
        let body = json!({
            "t": r.t, "ticks": c.len(),
            "period_p50_us": q(p, 0.5), "period_p99_us": q(p, 0.99), "period_max_us": q(p, 1.0),
            "compute_p50_us": q(c, 0.5), "compute_p99_us": q(c, 0.99), "compute_max_us": q(c, 1.0),
        });
        p.clear();
        c.clear();
        Some(body)
    }
}

/// Starts the writer thread on `path`, draining `events`. The header is written first.
/// Log times are wall-clock nanoseconds (the run's start plus each tick's `t`).
pub fn spawn_writer(
    path: &Path,
    mut events: rtrb::Consumer<LogEvent>,
    header: LogHeader,
) -> Result<WriterHandle, LogError> {
    let mut sink = Sink::open(path, &header)?;
    let done = Arc::new(AtomicBool::new(false));
    let done_flag = done.clone();
    let trials = Arc::new(TrialLogs::default());
    let trial_logs = trials.clone();
    let thread = std::thread::Builder::new()
        .name("vguide-log".into())
        .spawn(move || {
            let mut timing = TimingWindow::default();
            let mut trial: Option<OpenTrial> = None;
            loop {
                let finishing = done_flag.load(Ordering::SeqCst);
                let mut any = false;
                while let Ok(event) = events.pop() {
                    any = true;
                    if let LogEvent::Tick(r) = &event {
                        let body = tick_json(r);
                        sink.write(STATE, r.t, &body)?;
                        if let Some(open) = trial.as_mut() {
                            open.write(STATE, r.t, &body);
                        }
                        if let Some(stats) = timing.push(r) {
                            sink.write(TIMING, r.t, &stats)?;
                        }
                    } else if let Some((t, body)) = event_json(&event) {
                        note_fault(&event, &trial_logs);
                        trial_mark(&event, &trial_logs, &mut trial, true);
                        sink.write(EVENTS, t, &body)?;
                        if let Some(open) = trial.as_mut() {
                            open.write(EVENTS, t, &body);
                        }
                        trial_mark(&event, &trial_logs, &mut trial, false);
                    }
                    sink.flush_if_due()?;
                }
                sink.flush_if_due()?;
                if finishing && !any {
                    break;
                }
                if !any {
                    std::thread::sleep(Duration::from_millis(2));
                }
            }
            if let Some(open) = trial.take() {
                open.close(&trial_logs, false);
            }
            let result = sink.writer.finish();
            result.map_err(|e| sink.err(e))?;
            Ok(sink.written)
        })
        .map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    Ok(WriterHandle {
        done,
        thread,
        trials,
    })
}
