//! Reading session logs back: summary (with the paper's speed-matching error per trial) and
//! CSV export. Files cut short (a killed run) are read up to their last complete record.

use std::collections::BTreeMap;
use std::path::Path;

use serde_json::Value;
use vguide_device::record::{COLUMN_COUNT, COLUMNS, TickRecord};

use crate::writer::LogError;
use crate::{CONFIG_TOPIC, EVENTS_TOPIC, STATE_TOPIC};

/// Speed matching over one trial (or the whole session where no trial is marked).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TrialSummary {
    /// The trial number (`None`: the whole session).
    pub trial: Option<u32>,
    /// First and last state time, s.
    pub t_start: f64,
    /// Last state time, s.
    pub t_end: f64,
    /// The paper's eq. 23, `Err = ∫ |v_d(s) − |v_m|| ds` over the arclength covered, m²/s.
    pub err: f64,
    /// Arclength covered (forward progress along the path), m.
    pub covered_m: f64,
    /// Mean of `|v_m| − v_d` over ticks, m/s.
    pub speed_err_mean: f64,
    /// RMS of `|v_m| − v_d` over ticks, m/s.
    pub speed_err_rms: f64,
    /// Mean distance from the path over ticks, m.
    pub path_dev_mean: f64,
    /// Largest distance from the path, m.
    pub path_dev_max: f64,
    /// Ticks in the trial.
    pub ticks: u64,
}

/// What `vguide log summary` prints.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LogSummary {
    /// State messages.
    pub state_messages: u64,
    /// First to last state time, s.
    pub duration_s: f64,
    /// State messages per second.
    pub rate_hz: f64,
    /// Fault messages.
    pub faults: Vec<String>,
    /// Other events.
    pub events: Vec<String>,
    /// Mean commanded force, N.
    pub force_mean_n: f64,
    /// Max commanded force, N.
    pub force_max_n: f64,
    /// Mean master speed, m/s.
    pub speed_mean: f64,
    /// Furthest tracked arclength, m.
    pub s_max: f64,
    /// Speed matching per marked trial, or once for the whole session.
    pub trials: Vec<TrialSummary>,
    /// The `vguide` metadata record.
    pub metadata: BTreeMap<String, String>,
    /// True when the file ended early (no footer): a killed run.
    pub truncated: bool,
    /// Why the file counts as damaged, if it does (it was read up to the bad record).
    pub damaged: Option<String>,
}

fn read_file(path: &Path) -> Result<Vec<u8>, LogError> {
    let bytes = std::fs::read(path).map_err(|source| LogError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(LogError::NotMcap {
            path: path.to_path_buf(),
        });
    }
    Ok(bytes)
}

/// A log read into memory and checked once (`check::untrusted`).
struct Log {
    path: std::path::PathBuf,
    bytes: Vec<u8>,
    /// Why the mcap reader may not see the file, if it may not.
    untrusted: Option<String>,
}

/// How much of a log could be read.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub enum Integrity {
    /// Every record read, footer present.
    Complete,
    /// The file ends early (a killed run): read up to its last complete chunk.
    CutShort,
    /// The file is whole but a record failed its check (a chunk's CRC, say): read up to it.
    Damaged(String),
}

impl Log {
    fn open(path: &Path) -> Result<Self, LogError> {
        let bytes = read_file(path)?;
        let untrusted = crate::check::untrusted(&bytes);
        Ok(Self {
            path: path.to_path_buf(),
            bytes,
            untrusted,
        })
    }

    fn mcap_error(&self, e: mcap::McapError) -> LogError {
        LogError::Mcap {
            path: self.path.clone(),
            message: e.to_string(),
        }
    }

    /// The `vguide` metadata record, where the file has one it can be trusted with.
    fn metadata(&self) -> Result<BTreeMap<String, String>, LogError> {
        if self.untrusted.is_some() {
            return Ok(BTreeMap::new());
        }
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| self.metadata_unguarded()))
            .unwrap_or_else(|_| Ok(BTreeMap::new()))
    }

    fn metadata_unguarded(&self) -> Result<BTreeMap<String, String>, LogError> {
        let mut options = enumset::EnumSet::new();
        options.insert(mcap::read::Options::IgnoreEndMagic);
        let reader = mcap::read::LinearReader::new_with_options(&self.bytes, options)
            .map_err(|e| self.mcap_error(e))?;
        for record in reader {
            match record {
                Ok(mcap::records::Record::Metadata(m)) if m.name == crate::METADATA_NAME => {
                    return Ok(m.metadata);
                }
                Ok(_) => {}
                Err(_) => break,
            }
        }
        Ok(BTreeMap::new())
    }

    /// Calls `each(topic, json)` for every message that could be read, chunk CRCs checked.
    /// A panic inside the mcap reader (it has some on malformed records the structural
    /// check does not model) is reported as damage, never passed on.
    fn messages(&self, each: impl FnMut(&str, &Value)) -> Result<Integrity, LogError> {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            self.messages_unguarded(each)
        }))
        .unwrap_or_else(|_| {
            Ok(Integrity::Damaged(
                "the MCAP reader failed on a malformed record".into(),
            ))
        })
    }

    fn messages_unguarded(
        &self,
        mut each: impl FnMut(&str, &Value),
    ) -> Result<Integrity, LogError> {
        if let Some(why) = &self.untrusted {
            return Ok(Integrity::Damaged(why.clone()));
        }
        let mut options = enumset::EnumSet::new();
        options.insert(mcap::read::Options::IgnoreEndMagic);
        options.insert(mcap::read::Options::ValidateChunkCrcs);
        let stream = mcap::MessageStream::new_with_options(&self.bytes, options)
            .map_err(|e| self.mcap_error(e))?;
        let whole = self.bytes.len() > 8 && self.bytes.ends_with(mcap::MAGIC);
        for message in stream {
            match message {
                Ok(m) => {
                    if let Ok(v) = serde_json::from_slice::<Value>(&m.data) {
                        each(&m.channel.topic, &v);
                    }
                }
                Err(e) if whole => return Ok(Integrity::Damaged(e.to_string())),
                Err(_) => return Ok(Integrity::CutShort),
            }
        }
        Ok(if whole {
            Integrity::Complete
        } else {
            Integrity::CutShort
        })
    }
}

/// The `vguide` metadata record, where the file has one.
pub fn read_metadata(path: &Path) -> Result<BTreeMap<String, String>, LogError> {
    Log::open(path)?.metadata()
}

/// Calls `each(topic, json)` for every message that could be read.
fn for_each_message(path: &Path, each: impl FnMut(&str, &Value)) -> Result<Integrity, LogError> {
    Log::open(path)?.messages(each)
}

/// A state message back as a record (missing or null values are NaN).
pub fn record_from_json(v: &Value) -> TickRecord {
    let mut values = [f64::NAN; COLUMN_COUNT];
    for (x, c) in values.iter_mut().zip(COLUMNS.iter()) {
        *x = v.get(c.name).and_then(Value::as_f64).unwrap_or(f64::NAN);
    }
    TickRecord::from_values(&values)
}

/// Accumulates eq. 23 and the speed error over one trial. Arclength is unwrapped on a
/// closed path, and only forward progress past the furthest point reached counts.
struct SpeedMatching {
    summary: TrialSummary,
    path_length: f64,
    closed: bool,
    last_s: Option<f64>,
    progress: f64,
    sum: f64,
    sum_sq: f64,
}

impl SpeedMatching {
    fn new(trial: Option<u32>, path_length: f64, closed: bool) -> Self {
        Self {
            summary: TrialSummary {
                trial,
                t_start: f64::NAN,
                t_end: f64::NAN,
                err: 0.0,
                covered_m: 0.0,
                speed_err_mean: 0.0,
                speed_err_rms: 0.0,
                path_dev_mean: 0.0,
                path_dev_max: 0.0,
                ticks: 0,
            },
            path_length,
            closed,
            last_s: None,
            progress: 0.0,
            sum: 0.0,
            sum_sq: 0.0,
        }
    }

    fn push(&mut self, r: &TickRecord) {
        if !(r.s.is_finite() && r.v_d.is_finite() && r.speed().is_finite()) {
            return;
        }
        let s = &mut self.summary;
        if s.ticks == 0 {
            s.t_start = r.t;
        }
        s.t_end = r.t;
        s.ticks += 1;
        let e = r.speed() - r.v_d;
        if r.path_dist.is_finite() {
            s.path_dev_mean += r.path_dist;
            s.path_dev_max = s.path_dev_max.max(r.path_dist);
        }
        self.sum += e;
        self.sum_sq += e * e;
        if let Some(last) = self.last_s {
            let mut ds = r.s - last;
            if self.closed && self.path_length > 0.0 {
                if ds < -self.path_length / 2.0 {
                    ds += self.path_length;
                } else if ds > self.path_length / 2.0 {
                    ds -= self.path_length;
                }
            }
            self.progress += ds;
            let forward = (self.progress - s.covered_m).max(0.0);
            s.err += e.abs() * forward;
            s.covered_m += forward;
        }
        self.last_s = Some(r.s);
    }

    fn finish(mut self) -> TrialSummary {
        let n = self.summary.ticks.max(1) as f64;
        self.summary.speed_err_mean = self.sum / n;
        self.summary.speed_err_rms = (self.sum_sq / n).sqrt();
        self.summary.path_dev_mean /= n;
        self.summary
    }
}

/// Running totals over the whole log.
#[derive(Default)]
struct Totals {
    n: u64,
    t0: f64,
    t1: f64,
    f_sum: f64,
    f_max: f64,
    v_sum: f64,
    s_max: f64,
    faults: Vec<String>,
    events: Vec<String>,
    trials: Vec<TrialSummary>,
    path: (f64, bool),
    whole: Option<SpeedMatching>,
    current: Option<SpeedMatching>,
}

impl Totals {
    fn state(&mut self, r: &TickRecord) {
        if self.n == 0 {
            self.t0 = r.t;
        }
        self.n += 1;
        self.t1 = r.t;
        let f = r.fcm.norm();
        self.f_sum += f;
        self.f_max = self.f_max.max(f);
        self.v_sum += r.speed();
        self.s_max = self.s_max.max(r.s);
        let (length, closed) = self.path;
        self.whole
            .get_or_insert_with(|| SpeedMatching::new(None, length, closed))
            .push(r);
        if let Some(m) = self.current.as_mut() {
            m.push(r);
        }
    }

    fn event(&mut self, v: &Value) {
        let get = |k: &str| v.get(k).and_then(Value::as_f64).unwrap_or(f64::NAN);
        let kind = v.get("kind").and_then(Value::as_str).unwrap_or("?");
        let text = format!(
            "t = {:.3} s: {}",
            get("t"),
            v.get("message").and_then(Value::as_str).unwrap_or("?")
        );
        let trial = v.get("trial").and_then(Value::as_u64).map(|n| n as u32);
        match kind {
            "fault" => self.faults.push(text),
            "trial_start" => {
                self.end_trial();
                let (length, closed) = self.path;
                self.current = Some(SpeedMatching::new(trial, length, closed));
            }
            "trial_end" => self.end_trial(),
            _ => self.events.push(text),
        }
    }

    fn end_trial(&mut self) {
        if let Some(m) = self.current.take() {
            self.trials.push(m.finish());
        }
    }
}

/// Summarises a log.
pub fn summarise(path: &Path) -> Result<LogSummary, LogError> {
    let log = Log::open(path)?;
    let metadata = log.metadata()?;
    let number = |k: &str| metadata.get(k).and_then(|v| v.parse::<f64>().ok());
    let mut totals = Totals {
        path: (
            number("path_length_m").unwrap_or(0.0),
            metadata.get("path_closed").is_some_and(|v| v == "true"),
        ),
        ..Totals::default()
    };
    let integrity = log.messages(|topic, v| {
        if topic == STATE_TOPIC {
            totals.state(&record_from_json(v));
        } else if topic == EVENTS_TOPIC {
            totals.event(v);
        }
    })?;
    totals.end_trial();
    let n = totals.n;
    let duration_s = if n > 1 { totals.t1 - totals.t0 } else { 0.0 };
    let mean = |x: f64| if n > 0 { x / n as f64 } else { 0.0 };
    let mut trials = std::mem::take(&mut totals.trials);
    if trials.is_empty() {
        trials.extend(totals.whole.take().map(SpeedMatching::finish));
    }
    Ok(LogSummary {
        state_messages: n,
        duration_s,
        rate_hz: if duration_s > 0.0 {
            (n - 1) as f64 / duration_s
        } else {
            0.0
        },
        faults: totals.faults,
        events: totals.events,
        force_mean_n: mean(totals.f_sum),
        force_max_n: totals.f_max,
        speed_mean: mean(totals.v_sum),
        s_max: totals.s_max,
        trials,
        metadata,
        truncated: integrity == Integrity::CutShort,
        damaged: match integrity {
            Integrity::Damaged(why) => Some(why),
            _ => None,
        },
    })
}

/// The configuration message, where the file has one.
pub fn read_config(path: &Path) -> Result<Option<Value>, LogError> {
    let mut config = None;
    for_each_message(path, |topic, v| {
        if topic == CONFIG_TOPIC && config.is_none() {
            config = Some(v.clone());
        }
    })?;
    Ok(config)
}

/// Every state message of a log as a record, in order.
pub fn records(path: &Path) -> Result<Vec<TickRecord>, LogError> {
    let mut out = Vec::new();
    for_each_message(path, |topic, v| {
        if topic == STATE_TOPIC {
            out.push(record_from_json(v));
        }
    })?;
    Ok(out)
}

/// Writes the state messages as CSV with `vguide simulate`'s columns; returns the rows and
/// how much of the log could be read. The log is checked before anything is written, and
/// the CSV is written beside `out` and renamed over it only when complete, so a bad input
/// or a failure never destroys an earlier file.
pub fn export_csv(path: &Path, out: &Path) -> Result<(u64, Integrity), LogError> {
    use std::io::Write;
    let log = Log::open(path)?;
    let io = |source| LogError::Io {
        path: out.to_path_buf(),
        source,
    };
    let dir = out.parent().filter(|d| !d.as_os_str().is_empty());
    let tmp = tempfile::Builder::new()
        .permissions(<std::fs::Permissions as std::os::unix::fs::PermissionsExt>::from_mode(0o644))
        .tempfile_in(dir.unwrap_or(Path::new(".")))
        .map_err(io)?;
    let mut w = std::io::BufWriter::new(tmp);
    let header: Vec<&str> = COLUMNS.iter().map(|c| c.name).collect();
    writeln!(w, "{}", header.join(",")).map_err(io)?;
    let mut rows = 0u64;
    let mut error = None;
    let integrity = log.messages(|topic, v| {
        if topic != STATE_TOPIC || error.is_some() {
            return;
        }
        let line: Vec<String> = record_from_json(v)
            .values()
            .iter()
            .map(f64::to_string)
            .collect();
        if let Err(e) = writeln!(w, "{}", line.join(",")) {
            error = Some(e);
        }
        rows += 1;
    })?;
    if let Some(e) = error {
        return Err(io(e));
    }
    let tmp = w.into_inner().map_err(|e| io(e.into_error()))?;
    tmp.persist(out).map_err(|e| io(e.error))?;
    Ok((rows, integrity))
}
