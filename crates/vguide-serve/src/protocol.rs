//! The socket protocol: commands from the page as JSON text frames, parsed and checked
//! here before anything acts on them. docs/serve.md is the reference.
//!
//! A frame is an object with a `cmd` and an optional `id` (a number or a string, echoed in
//! the reply). Unknown commands, unknown fields and values out of range are errors that
//! name the field, the value and the valid range; the session goes on untouched.

use serde::Deserialize;
use serde_json::Value;
use thiserror::Error;

/// Largest coordinate of a pointer target, m (a desk-sized device is well inside).
pub const MAX_POINTER_M: f64 = 1.0;
/// Longest text field (subject, condition, guide name), characters.
pub const MAX_TEXT: usize = 64;
/// Most conditions in a study.
pub const MAX_CONDITIONS: usize = 16;
/// Most trials per condition.
pub const MAX_TRIALS: u32 = 200;

/// A command's id, echoed in its reply.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RequestId {
    /// A number.
    Number(u64),
    /// A string.
    Text(String),
}

impl RequestId {
    /// As JSON.
    pub fn to_json(&self) -> Value {
        match self {
            Self::Number(n) => Value::from(*n),
            Self::Text(s) => Value::from(s.clone()),
        }
    }
}

/// The order of conditions in a study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Order {
    /// As given, for every subject.
    Fixed,
    /// Rotated by subject (a Latin square over the conditions).
    Counterbalanced,
}

/// Gains a page may change while the session runs (each change is blended).
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gains {
    /// Passive fixture's admittance ratio `k_τ`.
    pub k_tau: Option<f64>,
    /// Speed-loop gain `k_sv`.
    pub k_sv: Option<f64>,
    /// Impedance fixture's velocity feedback `k_pf`, N·s/m.
    pub k_pf: Option<f64>,
    /// Correction gain `k_c`, 1/s.
    pub k_c: Option<f64>,
    /// Coupling stiffness, N/m.
    pub stiffness: Option<f64>,
}

/// A study's set-up.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySpec {
    /// Subject ID.
    pub subject: String,
    /// Condition names (`freehand`, `passive`, `passive+sg`, ...).
    pub conditions: Vec<String>,
    /// Trials per condition.
    pub trials_per_condition: u32,
    /// Condition order.
    pub order: Order,
}

/// A command from the page.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "cmd", rename_all = "snake_case", deny_unknown_fields)]
pub enum Command {
    /// The scene (path, speeds, workspace) and the status, again.
    Hello {},
    /// Become the controlling tab.
    TakeControl {},
    /// Stop being the controlling tab (the session goes to zero force and waits).
    ReleaseControl {},
    /// Change the fixture kind (blended).
    SetFixture {
        /// `none`, `free`, `passive`, `active`, `impedance`.
        kind: String,
    },
    /// Speed guidance on or off (blended).
    SetSpeedGuidance {
        /// On.
        on: bool,
    },
    /// Change gains (blended).
    SetGains(Gains),
    /// A constant target speed, m/s (the session restarts on it).
    SetSpeed {
        /// m/s.
        value: f64,
    },
    /// Load a guide given as its JSON text (the session restarts on it).
    LoadGuide {
        /// A file name to save it under (letters, digits, `-`, `_`).
        name: String,
        /// The guide file's text.
        json: String,
    },
    /// The mouse: the pointer-led hand's target, device frame, m.
    Pointer {
        /// m.
        x: f64,
        /// m.
        y: f64,
        /// m.
        z: f64,
    },
    /// The mouse let go.
    PointerRelease {},
    /// Put the path's start at the stylus and check that the path fits the workspace.
    PlaceHere {},
    /// Clear a latched fault (force returns through safe engage).
    ResetFault {},
    /// Fade guidance out.
    Pause {},
    /// Fade guidance back in.
    Resume {},
    /// Start a study.
    StudyStart(StudySpec),
    /// Start the next trial (of the study, or a free trial without one).
    TrialStart {},
    /// Abandon the trial under way.
    TrialAbort {},
    /// Start recording a demonstration (the fixture goes free).
    RecordStart {},
    /// Stop recording and turn the motion into a guide to preview.
    RecordStop {},
    /// Save the previewed guide and train on it.
    RecordSave {
        /// A file name (letters, digits, `-`, `_`).
        name: String,
    },
    /// Drop the previewed guide.
    RecordDiscard {},
}

impl Command {
    /// True for commands that change the session (only the controlling tab may send them).
    pub fn needs_control(&self) -> bool {
        !matches!(
            self,
            Self::Hello {} | Self::TakeControl {} | Self::ReleaseControl {}
        )
    }
}

/// A frame that is not a valid command.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{message}")]
pub struct ProtocolError {
    /// The request's id, where one could be read.
    pub id: Option<RequestId>,
    /// What is wrong, naming the field, the value and the valid range.
    pub message: String,
}

/// Parses and checks one text frame.
pub fn parse(text: &str) -> Result<(Option<RequestId>, Command), ProtocolError> {
    let fail = |id: Option<RequestId>, message: String| ProtocolError { id, message };
    let mut value: Value =
        serde_json::from_str(text).map_err(|e| fail(None, format!("not JSON: {e}")))?;
    let object = value
        .as_object_mut()
        .ok_or_else(|| fail(None, "a command is a JSON object with a \"cmd\"".into()))?;
    let id = match object.remove("id") {
        None | Some(Value::Null) => None,
        Some(Value::Number(n)) if n.as_u64().is_some() => n.as_u64().map(RequestId::Number),
        Some(Value::String(s)) if s.len() <= MAX_TEXT => Some(RequestId::Text(s)),
        Some(other) => {
            return Err(fail(
                None,
                format!(
                    "id = {other}: must be a non-negative integer or a string of at most {MAX_TEXT} characters"
                ),
            ));
        }
    };
    let command: Command =
        serde_json::from_value(value).map_err(|e| fail(id.clone(), describe(&e)))?;
    check(&command).map_err(|m| fail(id.clone(), m))?;
    Ok((id, command))
}

fn describe(e: &serde_json::Error) -> String {
    let text = e.to_string();
    if text.contains("missing field `cmd`") {
        "missing \"cmd\": every command names one (see docs/serve.md)".into()
    } else {
        text
    }
}

fn finite(name: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), String> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(format!("{name} = {v}: must be in [{lo}, {hi}] {unit}"))
    }
}

/// A name for a file: 1 to 64 of letters, digits, `-` and `_`.
pub fn check_name(field: &str, name: &str) -> Result<(), String> {
    let ok = !name.is_empty()
        && name.len() <= MAX_TEXT
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if ok {
        Ok(())
    } else {
        Err(format!(
            "{field} = {name:?}: must be 1 to {MAX_TEXT} letters, digits, '-' or '_'"
        ))
    }
}

fn check(command: &Command) -> Result<(), String> {
    match command {
        Command::Pointer { x, y, z } => {
            for (name, v) in [("x", *x), ("y", *y), ("z", *z)] {
                finite(name, v, -MAX_POINTER_M, MAX_POINTER_M, "m")?;
            }
        }
        Command::SetSpeed { value } => finite("value", *value, 0.0, 1.0, "m/s")?,
        Command::LoadGuide { name, .. } | Command::RecordSave { name } => check_name("name", name)?,
        Command::SetGains(g) => {
            let all = [g.k_tau, g.k_sv, g.k_pf, g.k_c, g.stiffness];
            if all.iter().all(Option::is_none) {
                return Err(
                    "set_gains: give at least one of k_tau, k_sv, k_pf, k_c, stiffness".into(),
                );
            }
            for (name, v) in ["k_tau", "k_sv", "k_pf", "k_c", "stiffness"]
                .iter()
                .zip(all)
            {
                if let Some(v) = v {
                    finite(name, v, 0.0, 1e6, "")?;
                }
            }
        }
        Command::StudyStart(spec) => check_study(spec)?,
        _ => {}
    }
    Ok(())
}

fn check_study(spec: &StudySpec) -> Result<(), String> {
    if spec.subject.trim().is_empty() || spec.subject.len() > MAX_TEXT {
        return Err(format!(
            "subject = {:?}: must be 1 to {MAX_TEXT} characters",
            spec.subject
        ));
    }
    check_name("subject", &spec.subject)?;
    if spec.conditions.is_empty() || spec.conditions.len() > MAX_CONDITIONS {
        return Err(format!(
            "conditions: {} given, must be 1 to {MAX_CONDITIONS}",
            spec.conditions.len()
        ));
    }
    for c in &spec.conditions {
        if vguide_experiment::protocol::Condition::parse(c).is_none() {
            let names: Vec<&str> = vguide_experiment::protocol::Condition::all()
                .iter()
                .map(|c| c.name())
                .collect();
            return Err(format!(
                "conditions: {c:?} is not a condition; use one of {}",
                names.join(", ")
            ));
        }
    }
    if !(1..=MAX_TRIALS).contains(&spec.trials_per_condition) {
        return Err(format!(
            "trials_per_condition = {}: must be 1 to {MAX_TRIALS}",
            spec.trials_per_condition
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_parse_with_their_ids() {
        let (id, c) = parse(r#"{"cmd":"pointer","id":7,"x":0.01,"y":-0.02,"z":0}"#).unwrap();
        assert_eq!(id, Some(RequestId::Number(7)));
        assert_eq!(
            c,
            Command::Pointer {
                x: 0.01,
                y: -0.02,
                z: 0.0
            }
        );
        let (id, c) = parse(r#"{"cmd":"set_gains","id":"a","k_sv":30}"#).unwrap();
        assert_eq!(id, Some(RequestId::Text("a".into())));
        assert_eq!(
            c,
            Command::SetGains(Gains {
                k_sv: Some(30.0),
                ..Gains::default()
            })
        );
        let (_, c) = parse(
            r#"{"cmd":"study_start","subject":"S1","conditions":["freehand","passive+sg"],"trials_per_condition":3,"order":"counterbalanced"}"#,
        )
        .unwrap();
        assert!(matches!(c, Command::StudyStart(s) if s.order == Order::Counterbalanced));
    }

    #[test]
    fn bad_frames_are_errors_that_say_what_is_wrong() {
        let cases = [
            ("[1,2]", "JSON object"),
            ("{\"x\":1}", "missing \"cmd\""),
            ("{\"cmd\":\"fly\"}", "unknown variant `fly`"),
            ("{\"cmd\":\"hello\",\"extra\":1}", "unknown field `extra`"),
            (
                "{\"cmd\":\"pointer\",\"x\":5,\"y\":0,\"z\":0}",
                "x = 5: must be in [-1, 1] m",
            ),
            ("{\"cmd\":\"pointer\",\"x\":0,\"y\":0}", "missing field `z`"),
            ("{\"cmd\":\"set_speed\",\"value\":-1}", "value = -1"),
            ("{\"cmd\":\"set_gains\"}", "at least one"),
            (
                "{\"cmd\":\"record_save\",\"name\":\"../x\"}",
                "letters, digits",
            ),
            ("{\"cmd\":\"hello\",\"id\":-3}", "id = -3"),
            (
                "{\"cmd\":\"study_start\",\"subject\":\"S\",\"conditions\":[\"magic\"],\"trials_per_condition\":2,\"order\":\"fixed\"}",
                "\"magic\" is not a condition",
            ),
            (
                "{\"cmd\":\"study_start\",\"subject\":\"S\",\"conditions\":[\"passive\"],\"trials_per_condition\":0,\"order\":\"fixed\"}",
                "trials_per_condition = 0",
            ),
        ];
        for (frame, expected) in cases {
            let e = parse(frame).unwrap_err();
            assert!(e.message.contains(expected), "{frame}: {}", e.message);
        }
    }

    #[test]
    fn the_id_survives_a_bad_command() {
        let e = parse(r#"{"cmd":"pointer","id":12,"x":"a","y":0,"z":0}"#).unwrap_err();
        assert_eq!(e.id, Some(RequestId::Number(12)));
    }
}

#[cfg(test)]
mod properties {
    use super::*;
    use proptest::prelude::*;

    fn json_value() -> impl Strategy<Value = Value> {
        let leaf = prop_oneof![
            Just(Value::Null),
            any::<bool>().prop_map(Value::from),
            any::<f64>()
                .prop_map(|f| serde_json::Number::from_f64(f).map_or(Value::Null, Value::Number)),
            any::<i64>().prop_map(Value::from),
            "[a-z_+]{0,12}".prop_map(Value::from),
        ];
        leaf.prop_recursive(3, 24, 6, |inner| {
            prop_oneof![
                prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
                prop::collection::btree_map("[a-z_]{1,10}", inner, 0..6)
                    .prop_map(|m| Value::Object(m.into_iter().collect())),
            ]
        })
    }

    const NAMES: [&str; 8] = [
        "hello",
        "pointer",
        "set_gains",
        "set_fixture",
        "study_start",
        "record_save",
        "set_speed",
        "trial_start",
    ];

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// Any text: parsed or refused with a message, never a panic.
        #[test]
        fn any_text_is_parsed_or_refused(text in ".{0,200}") {
            if let Err(e) = parse(&text) {
                prop_assert!(!e.message.is_empty());
            }
        }

        /// Objects with a real command name and arbitrary fields: every accepted command
        /// passes the range checks; every refusal says why.
        #[test]
        fn commands_with_arbitrary_fields_are_checked(
            name in prop::sample::select(NAMES.to_vec()),
            fields in prop::collection::btree_map(
                prop::sample::select(vec!["x", "y", "z", "k_tau", "k_sv", "kind", "name", "value", "on", "id", "subject"]),
                json_value(), 0..5),
        ) {
            let mut object: serde_json::Map<String, Value> = fields.into_iter().map(|(k, v)| (k.to_string(), v)).collect();
            object.insert("cmd".into(), Value::from(name));
            match parse(&Value::Object(object).to_string()) {
                Ok((_, Command::Pointer { x, y, z })) => {
                    prop_assert!([x, y, z].iter().all(|v| v.is_finite() && v.abs() <= MAX_POINTER_M));
                }
                Ok((_, Command::SetSpeed { value })) => prop_assert!((0.0..=1.0).contains(&value)),
                Ok((_, Command::RecordSave { name })) => prop_assert!(check_name("name", &name).is_ok()),
                Ok(_) => {}
                Err(e) => prop_assert!(!e.message.is_empty()),
            }
        }

        /// A valid pointer command round-trips exactly, with its id.
        #[test]
        fn valid_pointer_commands_round_trip(x in -1.0f64..1.0, y in -1.0f64..1.0, z in -1.0f64..1.0, id in any::<u32>()) {
            let text = serde_json::json!({"cmd": "pointer", "id": id, "x": x, "y": y, "z": z}).to_string();
            let (rid, c) = parse(&text).unwrap();
            prop_assert_eq!(rid, Some(RequestId::Number(u64::from(id))));
            prop_assert_eq!(c, Command::Pointer { x, y, z });
        }
    }
}
