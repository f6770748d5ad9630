//! A session driven from code: start the built-in simulated trainee on the default 5 cm
//! circle, watch the latest state at 10 Hz, raise the speed gain `k_sv` after 1 s and
//! switch to the active fixture after 2 s (both blended), then print the report.
//!
//!     cargo run --release --example steer -p vguide-session

use std::time::Duration;

use vguide_session::{SessionOptions, start};
use vguide_sim::scenario::FixtureKind;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let config = SessionOptions {
        duration_s: Some(3.0),
        log: "out/steer.mcap".into(),
        ..SessionOptions::default()
    }
    .validate()?;
    let session = start(config)?;
    let (mut changed_gain, mut changed_fixture) = (false, false);
    while !session.is_finished() {
        std::thread::sleep(Duration::from_millis(100));
        let Some((r, ticks)) = session.snapshot() else {
            continue;
        };
        println!(
            "t = {:5.2} s  tick {ticks:5}  s = {:.4} m  |v| = {:.4} m/s  v_d = {:.3} m/s  |f| = {:.3} N",
            r.t,
            r.s,
            r.speed(),
            r.v_d,
            r.fcm.norm()
        );
        if r.t > 1.0 && !changed_gain {
            session.update(|s| s.fixture.k_sv = 40.0)?;
            changed_gain = true;
        }
        if r.t > 2.0 && !changed_fixture {
            session.update(|s| s.fixture.kind = FixtureKind::Active)?;
            changed_fixture = true;
        }
    }
    let report = session.wait()?;
    for line in report.lines() {
        println!("{line}");
    }
    Ok(())
}
