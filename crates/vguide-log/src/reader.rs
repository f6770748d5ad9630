//! Reading session logs back: summary and CSV export. Files cut short (a killed run) are
//! read up to their last complete record.

use std::path::Path;

use serde_json::Value;

use crate::writer::LogError;
use crate::{EVENTS_TOPIC, STATE_FIELDS, STATE_TOPIC};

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
    /// Mean and max commanded force, N.
    pub force_mean_n: f64,
    /// Max commanded force, N.
    pub force_max_n: f64,
    /// Mean master speed, m/s.
    pub speed_mean: f64,
    /// Furthest tracked arclength, m.
    pub s_max: f64,
    /// True when the file ended early (no footer): a killed run.
    pub truncated: bool,
}

/// Calls `each(topic, json)` for every message that could be read.
fn for_each_message(path: &Path, mut each: impl FnMut(&str, &Value)) -> Result<bool, LogError> {
    let bytes = std::fs::read(path).map_err(|source| LogError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut options = enumset::EnumSet::new();
    options.insert(mcap::read::Options::IgnoreEndMagic);
    let stream =
        mcap::MessageStream::new_with_options(&bytes, options).map_err(|e| LogError::Mcap {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
    let mut truncated = false;
    for message in stream {
        match message {
            Ok(m) => {
                if let Ok(v) = serde_json::from_slice::<Value>(&m.data) {
                    each(&m.channel.topic, &v);
                }
            }
            Err(_) => {
                truncated = true;
                break;
            }
        }
    }
    Ok(truncated || !bytes.ends_with(mcap::MAGIC))
}

/// Summarises a log.
pub fn summarise(path: &Path) -> Result<LogSummary, LogError> {
    let (mut n, mut t0, mut t1) = (0u64, f64::NAN, f64::NAN);
    let (mut f_sum, mut f_max, mut v_sum, mut s_max) = (0.0, 0.0f64, 0.0, 0.0f64);
    let (mut faults, mut events) = (Vec::new(), Vec::new());
    let get = |v: &Value, k: &str| v.get(k).and_then(Value::as_f64).unwrap_or(0.0);
    let truncated = for_each_message(path, |topic, v| {
        if topic == STATE_TOPIC {
            n += 1;
            let t = get(v, "t");
            if t0.is_nan() {
                t0 = t;
            }
            t1 = t;
            let f = (get(v, "fcm_x").powi(2) + get(v, "fcm_y").powi(2) + get(v, "fcm_z").powi(2))
                .sqrt();
            f_sum += f;
            f_max = f_max.max(f);
            v_sum +=
                (get(v, "vm_x").powi(2) + get(v, "vm_y").powi(2) + get(v, "vm_z").powi(2)).sqrt();
            s_max = s_max.max(get(v, "s"));
        } else if topic == EVENTS_TOPIC {
            let text = format!(
                "t = {:.3} s: {}",
                get(v, "t"),
                v.get("message").and_then(Value::as_str).unwrap_or("?")
            );
            if v.get("kind").and_then(Value::as_str) == Some("fault") {
                faults.push(text);
            } else {
                events.push(text);
            }
        }
    })?;
    let duration_s = if n > 1 { t1 - t0 } else { 0.0 };
    Ok(LogSummary {
        state_messages: n,
        duration_s,
        rate_hz: if duration_s > 0.0 {
            (n - 1) as f64 / duration_s
        } else {
            0.0
        },
        faults,
        events,
        force_mean_n: if n > 0 { f_sum / n as f64 } else { 0.0 },
        force_max_n: f_max,
        speed_mean: if n > 0 { v_sum / n as f64 } else { 0.0 },
        s_max,
        truncated,
    })
}

/// Writes the state messages as CSV with `vguide simulate`'s columns; returns the rows.
pub fn export_csv(path: &Path, out: &Path) -> Result<u64, LogError> {
    use std::io::Write;
    let io = |source| LogError::Io {
        path: out.to_path_buf(),
        source,
    };
    let mut w = std::io::BufWriter::new(std::fs::File::create(out).map_err(io)?);
    writeln!(w, "{}", STATE_FIELDS.join(",")).map_err(io)?;
    let mut rows = 0u64;
    let mut error = None;
    for_each_message(path, |topic, v| {
        if topic != STATE_TOPIC || error.is_some() {
            return;
        }
        let line: Vec<String> = STATE_FIELDS
            .iter()
            .map(|k| {
                v.get(*k)
                    .and_then(Value::as_f64)
                    .map_or_else(|| "NaN".to_string(), |x| x.to_string())
            })
            .collect();
        if let Err(e) = writeln!(w, "{}", line.join(",")) {
            error = Some(e);
        }
        rows += 1;
    })?;
    if let Some(e) = error {
        return Err(io(e));
    }
    w.flush().map_err(io)?;
    Ok(rows)
}
