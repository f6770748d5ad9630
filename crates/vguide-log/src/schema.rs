//! The JSON Schemas of every channel, so Foxglove and any reader know each field's type,
//! unit and meaning. The state schema is made from the one column list.

use serde_json::{Value, json};
use vguide_device::record::COLUMNS;

/// `/vguide/state`: one servo tick, every column of [`COLUMNS`].
pub fn state() -> Value {
    let props: serde_json::Map<String, Value> = COLUMNS
        .iter()
        .map(|c| {
            let description = format!("{} ({})", c.description, c.unit);
            (
                c.name.to_string(),
                json!({ "type": ["number", "null"], "description": description }),
            )
        })
        .collect();
    let required: Vec<&str> = COLUMNS.iter().map(|c| c.name).collect();
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "vguide.State",
        "description": "One servo tick, SI units; null where a value is not finite or not measured",
        "type": "object",
        "properties": props,
        "required": required,
    })
}

/// `/vguide/config`: the session configuration, as parsed and validated.
pub fn config() -> Value {
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "vguide.Config",
        "description": "The session's configuration: the scenario tables, the safety limits in force, the session's labels and the device",
        "type": "object",
        "properties": {
            "source": { "type": "string", "description": "where the scenario came from (a file, a guide or the default session)" },
            "device": { "type": "string", "description": "backend name" },
            "rate_hz": { "type": "number", "description": "servo rate (Hz)" },
            "ticks": { "type": ["integer", "null"], "description": "ticks to run (null: until stopped)" },
            "scenario": { "type": "object", "description": "the scenario's TOML tables: sim, device, coupling, path, speed, fixture, tracking, input, initial" },
            "safety": { "type": "object", "description": "the supervisor's limits (SI units)" },
            "session": { "type": "object", "description": "subject, condition, trial, notes" },
            "path": { "type": "object", "description": "length (m) and closed of the path in force" },
        },
        "required": ["device", "rate_hz", "scenario", "safety", "session"],
    })
}

/// `/vguide/events`: faults, engage, warnings, commands, trial marks.
pub fn event() -> Value {
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "vguide.Event",
        "type": "object",
        "properties": {
            "t": { "type": "number", "description": "time since the session started (s)" },
            "kind": { "type": "string", "enum": ["fault", "engaged", "warning", "command", "trial_start", "trial_end"] },
            "message": { "type": "string", "description": "what happened, in words" },
            "trial": { "type": ["integer", "null"], "description": "the trial a trial_start or trial_end marks" },
        },
        "required": ["t", "kind", "message"],
    })
}

/// `/vguide/timing`: period and compute-time percentiles once a second.
pub fn timing() -> Value {
    let us = |d: &str| json!({ "type": "number", "description": format!("{d} (us)") });
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "vguide.Timing",
        "type": "object",
        "properties": {
            "t": { "type": "number", "description": "time since the session started (s)" },
            "ticks": { "type": "integer", "description": "ticks in this window" },
            "period_p50_us": us("median period"),
            "period_p99_us": us("99th percentile period"),
            "period_max_us": us("longest period"),
            "compute_p50_us": us("median compute time"),
            "compute_p99_us": us("99th percentile compute time"),
            "compute_max_us": us("longest compute time"),
        },
        "required": ["t", "ticks"],
    })
}
