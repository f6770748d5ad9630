//! Keys that a scenario sets but its chosen kind does not use (`k_sv` with the active
//! fixture, `magnitude` with no hand input). They are legal, so they are not errors, but
//! the user probably meant something else: each one becomes a warning.

use super::{FixtureKind, InputKind, PathKind, SpeedKind};

/// The keys of `[fixture]` each kind uses (`kind` itself aside).
fn fixture_keys(kind: FixtureKind) -> &'static [&'static str] {
    const COMMON: &[&str] = &["k_c", "field_at"];
    match kind {
        FixtureKind::None | FixtureKind::Free => COMMON,
        FixtureKind::Impedance => &["k_c", "field_at", "speed_guidance", "k_pf", "f_push"],
        FixtureKind::Active => &[
            "k_c",
            "field_at",
            "speed_guidance",
            "k_pf",
            "f_push",
            "tank_max_j",
            "tank_trickle_w",
        ],
        FixtureKind::Passive => &[
            "k_c",
            "field_at",
            "speed_guidance",
            "k_v",
            "k_sv",
            "k_tau",
            "k_delta_min",
            "k_delta_max",
            "speed_filter_hz",
        ],
    }
}

/// True when the fixture `kind` reads `[fixture]` key `key`.
pub fn fixture_uses(kind: FixtureKind, key: &str) -> bool {
    fixture_keys(kind).contains(&key)
}

/// The keys of [`fixture_keys`] that only the speed guidance of `kind` reads: without it
/// the passive gain is `k_v` alone (no exponent, no clamp, no speed estimate), and the
/// speed loop's `k_pf` is not run.
fn guidance_only_keys(kind: FixtureKind) -> &'static [&'static str] {
    match kind {
        FixtureKind::Passive => &["k_sv", "k_delta_min", "k_delta_max", "speed_filter_hz"],
        FixtureKind::Active | FixtureKind::Impedance => &["k_pf"],
        FixtureKind::None | FixtureKind::Free => &[],
    }
}

/// True when the fixture `kind`, with speed guidance on or off, reads `[fixture]` key
/// `key`. It may say a key is read that is not (`f_push` with guidance on), never the
/// reverse: a key it calls unread changes nothing the fixture does.
pub fn fixture_reads(kind: FixtureKind, speed_guidance: bool, key: &str) -> bool {
    fixture_uses(kind, key) && (speed_guidance || !guidance_only_keys(kind).contains(&key))
}

fn input_keys(kind: InputKind) -> &'static [&'static str] {
    match kind {
        InputKind::None => &[],
        InputKind::Step => &["magnitude", "direction", "start"],
        InputKind::Ramp => &["magnitude", "direction", "start", "duration"],
        InputKind::Sinusoid => &["magnitude", "direction", "start", "frequency", "phase"],
        InputKind::Tangent => &["magnitude", "start"],
        InputKind::Csv => &["file"],
        InputKind::Pointer => &["magnitude", "stiffness"],
        InputKind::Operator => &["seed"],
    }
}

fn path_keys(kind: PathKind) -> &'static [&'static str] {
    match kind {
        PathKind::Line => &["start", "end", "end_ramp"],
        PathKind::Circle => &["center", "radius", "normal"],
        PathKind::Helix => &["center", "radius", "normal", "pitch", "turns", "end_ramp"],
        PathKind::Polyline => &["file", "closed", "end_ramp"],
        PathKind::Guide => &["file", "min_speed_fraction", "end_ramp"],
    }
}

fn speed_keys(kind: SpeedKind) -> &'static [&'static str] {
    match kind {
        SpeedKind::Constant => &["value"],
        SpeedKind::Sinusoid => &["mean", "amplitude", "cycles", "phase"],
        SpeedKind::Table => &["s", "v"],
    }
}

/// One warning per key of `table` that `used` does not list.
fn unused(doc: &toml::Table, table: &str, kind: &str, used: &[&str], out: &mut Vec<String>) {
    let Some(t) = doc.get(table).and_then(toml::Value::as_table) else {
        return;
    };
    for key in t
        .keys()
        .filter(|k| *k != "kind" && !used.contains(&k.as_str()))
    {
        out.push(format!(
            "{table}.{key} has no effect with {table}.kind = \"{kind}\" (it uses {})",
            if used.is_empty() {
                "no other keys".to_string()
            } else {
                used.join(", ")
            }
        ));
    }
}

/// The warnings for a parsed scenario, given its raw TOML.
pub(super) fn unused_keys(doc: &toml::Table, config: &super::ScenarioConfig) -> Vec<String> {
    let mut out = Vec::new();
    let fixture = format!("{:?}", config.fixture.kind).to_lowercase();
    unused(
        doc,
        "fixture",
        &fixture,
        fixture_keys(config.fixture.kind),
        &mut out,
    );
    let input = format!("{:?}", config.input.kind).to_lowercase();
    unused(
        doc,
        "input",
        &input,
        input_keys(config.input.kind),
        &mut out,
    );
    let path = format!("{:?}", config.path.kind).to_lowercase();
    unused(doc, "path", &path, path_keys(config.path.kind), &mut out);
    if config.path.kind != PathKind::Guide {
        let speed = format!("{:?}", config.speed.kind).to_lowercase();
        unused(
            doc,
            "speed",
            &speed,
            speed_keys(config.speed.kind),
            &mut out,
        );
    } else if doc.contains_key("speed") {
        out.push(
            "[speed] has no effect with path.kind = \"guide\": the guide carries its speed profile"
                .into(),
        );
    }
    out
}
