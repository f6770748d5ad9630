//! A session driven through the library API on the simulated device: snapshots read from
//! another thread at 200 Hz while the servo runs at 1 kHz, `k_sv` and then the fixture kind
//! changed mid-run, and the force kept within the impulse limit without a fault, because
//! the change is blended. The same changes with blending off break the limit: the test
//! scenario really exercises the blend.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use vguide_device::record::TickRecord;
use vguide_session::{ScenarioSource, SessionOptions, SessionReport, default_scenario, start};
use vguide_sim::scenario::FixtureKind;

/// The impulse limit of these sessions, N/s: 0.02 N per 1 ms tick.
const MAX_FORCE_RATE: f64 = 20.0;

fn options(log: &Path, blend_s: f64) -> SessionOptions {
    let mut scenario = default_scenario();
    scenario.session.blend = blend_s;
    scenario.safety.max_force_rate = Some(MAX_FORCE_RATE);
    scenario.device.damping = 1.0;
    scenario.fixture.k_pf = 5.0;
    SessionOptions {
        scenario: ScenarioSource::Config(Box::new(scenario)),
        duration_s: Some(3.0),
        log: log.to_path_buf(),
        signals: false,
        ..SessionOptions::default()
    }
}

struct Run {
    report: SessionReport,
    records: Vec<TickRecord>,
    snapshots: Vec<(f64, u64)>,
}

/// Runs a session; with `changes`, sets k_sv at 1 s and the impedance fixture at 2 s; with
/// `reader`, reads snapshots at 200 Hz from another thread.
fn session(log: &Path, blend_s: f64, changes: bool, reader: bool) -> Run {
    let handle = start(options(log, blend_s).validate().unwrap()).unwrap();
    let done = Arc::new(AtomicBool::new(false));
    let source = handle.snapshot_source();
    let reader_thread = reader.then(|| {
        let done = done.clone();
        std::thread::spawn(move || {
            let mut seen = Vec::new();
            while !done.load(Ordering::Relaxed) {
                if let Some((r, n)) = source.read() {
                    seen.push((r.t, n));
                }
                std::thread::sleep(Duration::from_millis(5));
            }
            seen
        })
    });
    if changes {
        let at = |t: f64| {
            while handle.snapshot().is_none_or(|(r, _)| r.t < t) {
                std::thread::sleep(Duration::from_millis(1));
            }
        };
        at(1.0);
        handle.update(|s| s.fixture.k_sv = 60.0).unwrap();
        at(2.0);
        handle
            .update(|s| s.fixture.kind = FixtureKind::Impedance)
            .unwrap();
    }
    let report = handle.wait().unwrap();
    done.store(true, Ordering::Relaxed);
    let snapshots = reader_thread.map_or(Vec::new(), |t| t.join().unwrap());
    let records = vguide_log::records(log).unwrap();
    Run {
        report,
        records,
        snapshots,
    }
}

/// Largest change of the requested force between consecutive ticks after `from_s`, N.
fn largest_step(records: &[TickRecord], from_s: f64) -> f64 {
    records
        .windows(2)
        .filter(|w| w[0].t >= from_s)
        .map(|w| (w[1].f_requested - w[0].f_requested).norm())
        .fold(0.0, f64::max)
}

#[test]
fn a_session_through_the_library_blends_changes_and_serves_snapshots() {
    let dir = std::env::temp_dir().join(format!("vguide-session-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();

    let quiet = session(&dir.join("quiet.mcap"), 0.2, false, false);
    let watched = session(&dir.join("watched.mcap"), 0.2, true, true);
    let unblended = session(&dir.join("unblended.mcap"), 0.0, true, false);

    for run in [&quiet, &watched] {
        assert_eq!(run.report.servo.ticks, 3000);
        assert_eq!(run.report.failure(), None, "no fault, no panic");
        assert_eq!(run.records.len(), 3000, "every tick logged");
    }

    // Snapshots: about 200 Hz for 3 s, never going back, each a tick the servo ran.
    let n = watched.snapshots.len();
    assert!((300..=700).contains(&n), "{n} snapshots in 3 s at 200 Hz");
    assert!(watched.snapshots.windows(2).all(|w| w[1].1 >= w[0].1));
    assert!(watched.snapshots.last().unwrap().1 > 2500);

    // Both changes reached the loop (two commands each: fixture and coupling).
    let commands = vguide_log::summarise(&dir.join("watched.mcap")).unwrap();
    assert_eq!(
        commands
            .events
            .iter()
            .filter(|e| e.contains("SetFixture"))
            .count(),
        2,
        "{:?}",
        commands.events
    );
    let after = watched.records.last().unwrap();
    assert!(after.speed() > 0.0);

    // The force step: within the impulse limit with blending (and so the supervisor never
    // had to clip it); beyond it at the switch without blending.
    let limit_per_tick = MAX_FORCE_RATE * 1e-3;
    let blended = largest_step(&watched.records, 0.7);
    let jump = largest_step(&unblended.records, 0.7);
    println!(
        "largest requested-force step after engage: blended {blended:.5} N, unblended {jump:.5} N, impulse limit {limit_per_tick} N per tick"
    );
    assert!(blended <= limit_per_tick, "{blended} N in one tick");
    assert!(
        jump > limit_per_tick,
        "the test's change must jump without the blend: {jump}"
    );
    let sent = watched
        .records
        .windows(2)
        .map(|w| (w[1].fcm - w[0].fcm).norm())
        .fold(0.0, f64::max);
    assert!(sent <= limit_per_tick + 1e-12, "{sent}");

    // The servo's compute time with and without the readers, as a ratio. Printed, not
    // asserted: on a shared VM a microsecond-scale p99 swings (1.5 to 12.5 us alone), and
    // tests never assert timing (a fake clock drives the loop logic elsewhere).
    let ratio = watched.report.servo.compute.p99_us / quiet.report.servo.compute.p99_us;
    println!(
        "compute p99: {:.1} us watched, {:.1} us alone, ratio {ratio:.2}",
        watched.report.servo.compute.p99_us, quiet.report.servo.compute.p99_us
    );
    let _ = std::fs::remove_dir_all(&dir);
}
