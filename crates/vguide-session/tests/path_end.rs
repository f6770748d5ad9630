//! An open path's end ends a session (`[session] end_at_path_end`, on by default): the
//! simulated operator drives the active fixture's 12 cm line to its end and stops there,
//! the session ends with "path end reached" and no fault, and its last logged tick is at
//! the end. A closed path, or the setting off, leaves the end to the duration.

use std::path::Path;

use vguide_session::config::END_TOLERANCE_M;
use vguide_session::{ScenarioSource, SessionOptions, default_scenario, start};
use vguide_sim::ScenarioConfig;
use vguide_sim::scenario::{FixtureKind, PathKind};

const LENGTH_M: f64 = 0.12;

fn line(fixture: FixtureKind) -> ScenarioConfig {
    let mut c = default_scenario();
    c.path.kind = PathKind::Line;
    c.path.start = [0.0; 3];
    c.path.end = [LENGTH_M, 0.0, 0.0];
    c.initial.position = [0.0; 3];
    c.fixture.kind = fixture;
    c
}

fn options(scenario: ScenarioConfig, log: &Path) -> SessionOptions {
    SessionOptions {
        scenario: ScenarioSource::Config(Box::new(scenario)),
        duration_s: Some(20.0),
        log: log.to_path_buf(),
        signals: false,
        realtime: false,
        ..SessionOptions::default()
    }
}

#[test]
fn the_end_is_where_an_open_path_ends_unless_turned_off() {
    let log = Path::new("unused.mcap");
    let open = options(line(FixtureKind::Passive), log).validate().unwrap();
    assert_eq!(open.end_at_s, Some(LENGTH_M - END_TOLERANCE_M));
    let closed = options(default_scenario(), log).validate().unwrap();
    assert_eq!(closed.end_at_s, None, "a circle has no end");
    let mut off = line(FixtureKind::Passive);
    off.session.end_at_path_end = Some(false);
    assert_eq!(options(off, log).validate().unwrap().end_at_s, None);
    let front_end_off = SessionOptions {
        end_at_path_end: false,
        ..options(line(FixtureKind::Passive), log)
    };
    assert_eq!(front_end_off.validate().unwrap().end_at_s, None);
}

#[test]
fn the_operator_reaches_the_end_of_an_active_line_and_the_session_ends_there() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("end.mcap");
    let handle = start(options(line(FixtureKind::Active), &log).validate().unwrap()).unwrap();
    let report = handle.wait().unwrap();
    let records = vguide_log::records(&log).unwrap();
    let last = records.last().unwrap();
    println!(
        "ended after {} ticks ({:.2} s): {}; last s = {:.4} m, speed {:.4} m/s",
        report.servo.ticks,
        last.t,
        report.servo.stop_reason,
        last.s,
        last.vm.norm()
    );
    assert_eq!(report.servo.stop_reason, "path end reached");
    assert_eq!(report.servo.fault, None);
    assert!(last.s >= LENGTH_M - END_TOLERANCE_M, "last s {}", last.s);
    assert!(report.servo.ticks < 20_000, "before the duration");
    // The device was driven there: force was really commanded on the way, and the master
    // stayed on the line.
    assert!(records.iter().any(|r| r.fcm.norm() > 0.01));
    assert!(records.iter().all(|r| r.path_dist < 0.01));
}
