//! The MCAP writer thread.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use mcap::records::MessageHeader;
use serde_json::{Value, json};
use thiserror::Error;
use vguide_device::servo::{LogEvent, TickRecord};

use crate::{CONFIG_TOPIC, EVENTS_TOPIC, STATE_FIELDS, STATE_TOPIC, TIMING_TOPIC};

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
}

/// Longest time between chunk flushes: bounds what a SIGKILL can lose.
pub const FLUSH_EVERY: Duration = Duration::from_millis(50);

/// The running writer: stop it with [`WriterHandle::finish`].
pub struct WriterHandle {
    done: Arc<AtomicBool>,
    thread: JoinHandle<Result<u64, LogError>>,
}

impl WriterHandle {
    /// Tells the writer the loop has ended, waits for it to drain and close the file, and
    /// returns the number of messages written.
    pub fn finish(self) -> Result<u64, LogError> {
        self.done.store(true, Ordering::SeqCst);
        self.thread.join().unwrap_or_else(|_| {
            Err(LogError::Mcap {
                path: PathBuf::new(),
                message: "the log writer thread panicked".into(),
            })
        })
    }
}

fn state_schema() -> Value {
    let props: serde_json::Map<String, Value> = STATE_FIELDS
        .iter()
        .map(|f| (f.to_string(), json!({ "type": ["number", "null"] })))
        .collect();
    json!({ "title": "vguide.State", "description": "One servo tick: master, proxy, forces (N), tracked s (m), v_d (m/s); SI units", "type": "object", "properties": props })
}

fn tick_json(r: &TickRecord) -> Value {
    let v = [
        r.t, r.xm.x, r.xm.y, r.xm.z, r.vm.x, r.vm.y, r.vm.z, r.xp.x, r.xp.y, r.xp.z, r.vp.x,
        r.vp.y, r.vp.z, r.fcm.x, r.fcm.y, r.fcm.z, r.fh.x, r.fh.y, r.fh.z, r.s, r.v_d,
    ];
    let mut map: serde_json::Map<String, Value> = STATE_FIELDS
        .iter()
        .zip(v)
        .map(|(k, x)| {
            (
                k.to_string(),
                if x.is_finite() { json!(x) } else { Value::Null },
            )
        })
        .collect();
    map.insert("period_us".into(), json!(r.period_ns as f64 / 1e3));
    map.insert("compute_us".into(), json!(r.compute_ns as f64 / 1e3));
    Value::Object(map)
}

struct Channels {
    state: u16,
    events: u16,
    timing: u16,
}

/// Starts the writer thread on `path`, draining `events`. `config` is written once.
/// Log times are wall-clock nanoseconds (the run's start plus each tick's `t`).
pub fn spawn_writer(
    path: &Path,
    mut events: rtrb::Consumer<LogEvent>,
    config: Value,
) -> Result<WriterHandle, LogError> {
    let io = |source| LogError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mcap_err = |e: mcap::McapError| LogError::Mcap {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let file = File::create(path).map_err(io)?;
    let options = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Lz4))
        .profile("")
        .chunk_size(Some(1 << 20));
    let mut writer = options.create(BufWriter::new(file)).map_err(mcap_err)?;
    let meta = BTreeMap::new();
    let json_schema = |w: &mut mcap::Writer<BufWriter<File>>, name: &str, schema: Value| {
        w.add_schema(name, "jsonschema", schema.to_string().as_bytes())
    };
    let s_state = json_schema(&mut writer, "vguide.State", state_schema()).map_err(mcap_err)?;
    let s_config = json_schema(
        &mut writer,
        "vguide.Config",
        json!({"title": "vguide.Config", "type": "object"}),
    )
    .map_err(mcap_err)?;
    let s_event = json_schema(
        &mut writer,
        "vguide.Event",
        json!({"title": "vguide.Event", "type": "object", "properties": {"t": {"type": "number"}, "kind": {"type": "string"}, "message": {"type": "string"}}}),
    )
    .map_err(mcap_err)?;
    let s_timing = json_schema(
        &mut writer,
        "vguide.Timing",
        json!({"title": "vguide.Timing", "type": "object"}),
    )
    .map_err(mcap_err)?;
    let channels = Channels {
        state: writer
            .add_channel(s_state, STATE_TOPIC, "json", &meta)
            .map_err(mcap_err)?,
        events: writer
            .add_channel(s_event, EVENTS_TOPIC, "json", &meta)
            .map_err(mcap_err)?,
        timing: writer
            .add_channel(s_timing, TIMING_TOPIC, "json", &meta)
            .map_err(mcap_err)?,
    };
    let config_channel = writer
        .add_channel(s_config, CONFIG_TOPIC, "json", &meta)
        .map_err(mcap_err)?;
    let epoch_ns = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    writer
        .write_to_known_channel(
            &MessageHeader {
                channel_id: config_channel,
                sequence: 0,
                log_time: epoch_ns,
                publish_time: epoch_ns,
            },
            config.to_string().as_bytes(),
        )
        .map_err(mcap_err)?;
    writer.flush().map_err(mcap_err)?;

    let done = Arc::new(AtomicBool::new(false));
    let done_flag = done.clone();
    let path_buf = path.to_path_buf();
    let thread = std::thread::Builder::new()
        .name("vguide-log".into())
        .spawn(move || {
            let mcap_err = |e: mcap::McapError| LogError::Mcap { path: path_buf.clone(), message: e.to_string() };
            let mut written = 1u64;
            let mut seq = [0u32; 3];
            let mut last_flush = Instant::now();
            let mut window: Vec<u64> = Vec::with_capacity(20_000);
            let mut window_compute: Vec<u64> = Vec::with_capacity(20_000);
            let mut next_timing = 1.0;
            let mut write = |w: &mut mcap::Writer<BufWriter<File>>, channel: u16, slot: usize, t: f64, body: &Value| {
                let time = epoch_ns + (t.max(0.0) * 1e9) as u64;
                seq[slot] += 1;
                w.write_to_known_channel(
                    &MessageHeader { channel_id: channel, sequence: seq[slot], log_time: time, publish_time: time },
                    body.to_string().as_bytes(),
                )
            };
            loop {
                let finishing = done_flag.load(Ordering::SeqCst);
                let mut any = false;
                while let Ok(event) = events.pop() {
                    any = true;
                    match event {
                        LogEvent::Tick(r) => {
                            write(&mut writer, channels.state, 0, r.t, &tick_json(&r)).map_err(mcap_err)?;
                            window.push(r.period_ns);
                            window_compute.push(r.compute_ns);
                            if r.t >= next_timing {
                                let stats = timing_json(r.t, &mut window, &mut window_compute);
                                write(&mut writer, channels.timing, 2, r.t, &stats).map_err(mcap_err)?;
                                written += 1;
                                next_timing += 1.0;
                            }
                        }
                        LogEvent::Fault { t, fault } => {
                            let body = json!({"t": t, "kind": "fault", "message": fault.to_string()});
                            write(&mut writer, channels.events, 1, t, &body).map_err(mcap_err)?;
                        }
                        LogEvent::Engaged { t } => {
                            let body = json!({"t": t, "kind": "engaged", "message": "safe engage complete: full force"});
                            write(&mut writer, channels.events, 1, t, &body).map_err(mcap_err)?;
                        }
                        LogEvent::RecoverableError { t } => {
                            let body = json!({"t": t, "kind": "warning", "message": "recoverable device error"});
                            write(&mut writer, channels.events, 1, t, &body).map_err(mcap_err)?;
                        }
                    }
                    written += 1;
                    if last_flush.elapsed() >= FLUSH_EVERY {
                        writer.flush().map_err(mcap_err)?;
                        last_flush = Instant::now();
                    }
                }
                if last_flush.elapsed() >= FLUSH_EVERY {
                    writer.flush().map_err(mcap_err)?;
                    last_flush = Instant::now();
                }
                if finishing && !any {
                    break;
                }
                if !any {
                    std::thread::sleep(Duration::from_millis(2));
                }
            }
            writer.finish().map_err(mcap_err)?;
            Ok(written)
        })
        .map_err(io)?;
    Ok(WriterHandle { done, thread })
}

fn timing_json(t: f64, periods: &mut Vec<u64>, compute: &mut Vec<u64>) -> Value {
    let q = |v: &mut Vec<u64>, p: f64| {
        if v.is_empty() {
            return 0.0;
        }
        v.sort_unstable();
        v[((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1] as f64 / 1e3
    };
    let body = json!({
        "t": t,
        "ticks": periods.len(),
        "period_p50_us": q(periods, 0.5), "period_p99_us": q(periods, 0.99), "period_max_us": q(periods, 1.0),
        "compute_p50_us": q(compute, 0.5), "compute_p99_us": q(compute, 0.99), "compute_max_us": q(compute, 1.0),
    });
    periods.clear();
    compute.clear();
    body
}
