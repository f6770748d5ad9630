//! `fixture_reads` says which `[fixture]` keys a fixture reads with speed guidance on or
//! off; a sweep shares work between grid points on its word. Its promise: a key it calls
//! unread changes nothing. Checked here by running the simulated operator twice, with the
//! key at two valid values, for every fixture and both guidance settings: the two runs
//! must agree tick for tick, bit for bit.

use std::path::Path;

use vguide_sim::ScenarioConfig;
use vguide_sim::scenario::{FixtureKind, fixture_reads};

/// Each fixture, by its config name.
const FIXTURES: [(&str, FixtureKind); 5] = [
    ("none", FixtureKind::None),
    ("free", FixtureKind::Free),
    ("passive", FixtureKind::Passive),
    ("active", FixtureKind::Active),
    ("impedance", FixtureKind::Impedance),
];

fn fixture(name: &str) -> FixtureKind {
    FIXTURES.into_iter().find(|f| f.0 == name).unwrap().1
}

/// Each numeric `[fixture]` key with two valid values that differ.
const KEYS: [(&str, f64, f64); 8] = [
    ("k_pf", 5.0, 15.0),
    ("f_push", 0.4, 1.5),
    ("k_v", 1.0, 2.0),
    ("k_sv", 1.0, 30.0),
    ("k_tau", 0.25, 0.6),
    ("k_delta_min", 0.2, 0.6),
    ("k_delta_max", 10.0, 1.0),
    ("speed_filter_hz", 0.0, 15.0),
];

/// The run's records, each written out in full: `{:?}` prints every value to the bit
/// (and NaN, which the records hold where a quantity does not apply, equals itself).
fn run(kind: &str, guided: bool, key: &str, value: f64) -> Vec<String> {
    let text = format!(
        r#"
[sim]
duration = 3.0
[path]
kind = "circle"
radius = 0.05
[speed]
kind = "sinusoid"
mean = 0.06
amplitude = 0.03
[fixture]
kind = "{kind}"
speed_guidance = {guided}
{key} = {value:?}
[input]
kind = "operator"
seed = 3
"#
    );
    ScenarioConfig::from_toml_str(&text, Path::new("reads.toml"), Path::new("."))
        .and_then(|c| c.build())
        .unwrap_or_else(|e| panic!("{kind}, guidance {guided}, {key} = {value}: {e}"))
        .run_to_vec()
        .iter()
        .map(|r| format!("{r:?}"))
        .collect()
}

#[test]
fn a_key_the_fixture_does_not_read_changes_nothing() {
    let mut unread = 0;
    for (kind, fixture) in FIXTURES {
        for guided in [false, true] {
            for (key, a, b) in KEYS {
                if fixture_reads(fixture, guided, key) {
                    continue;
                }
                unread += 1;
                assert!(
                    run(kind, guided, key, a) == run(kind, guided, key, b),
                    "{kind}, guidance {guided}: {key} = {a} and {b} differ"
                );
            }
        }
    }
    // Of the 80 (fixture, guidance, key) triples, the passive fixture reads 2 of the keys
    // without guidance (k_v, k_tau) and 6 with it; active and impedance read f_push
    // without guidance and k_pf with f_push with it; none and free read none of them.
    assert_eq!(unread, 80 - (2 + 6) - 2 * (1 + 2), "triples checked");
}

/// The check above has teeth: the keys that only speed guidance reads do change the run
/// once guidance is on.
#[test]
fn the_guidance_only_keys_change_the_run_with_guidance_on() {
    for (kind, key) in [
        ("passive", "k_sv"),
        ("passive", "k_delta_max"),
        ("passive", "speed_filter_hz"),
        ("active", "k_pf"),
        ("impedance", "k_pf"),
    ] {
        assert!(fixture_reads(fixture(kind), true, key), "{kind} {key}");
        assert!(!fixture_reads(fixture(kind), false, key), "{kind} {key}");
        let (_, a, b) = KEYS.into_iter().find(|k| k.0 == key).unwrap();
        assert!(
            run(kind, true, key, a) != run(kind, true, key, b),
            "{kind}, guided: {key} = {a} and {b} give the same run"
        );
    }
}
