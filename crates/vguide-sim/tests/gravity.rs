//! Gravity compensation of the master in simulation: a stylus with a 0.3 N weight and no
//! hand stays at rest with the compensation on and falls without it, and the compensation
//! sits inside the force limit.

use std::path::Path as FsPath;

use vguide_sim::ScenarioConfig;
use vguide_sim::runner::Record;

fn run(device: &str) -> Vec<Record> {
    let text = format!(
        r#"
[sim]
dt = 0.001
duration = 2.0
[device]
mass = 0.06
{device}
[path]
kind = "line"
[fixture]
kind = "none"
[input]
kind = "none"
"#
    );
    ScenarioConfig::from_toml_str(&text, FsPath::new("test"), FsPath::new("."))
        .unwrap()
        .build()
        .unwrap()
        .run_to_vec()
}

#[test]
fn a_compensated_stylus_stays_at_rest_and_an_uncompensated_one_falls() {
    let held = run("weight = 0.3\ngravity_compensation = [0.0, 0.0, 0.3]");
    let drift = held.iter().map(|r| r.xm.coords.norm()).fold(0.0, f64::max);
    assert!(drift < 1e-9, "drifted {drift} m");
    // The device was asked for the compensation every tick, and it is logged.
    assert!(
        held.iter()
            .all(|r| (r.fcm.z - 0.3).abs() < 1e-12 && r.fg.z == 0.3)
    );
    let fell = run("weight = 0.3");
    let z = fell[fell.len() - 1].xm.z;
    // Free fall at 0.3/0.06 = 5 m/s² for 2 s: 10 m down (within a tick).
    assert!((z + 0.5 * 5.0 * 4.0).abs() < 0.02, "fell to {z} m");
    assert!(
        fell.iter()
            .all(|r| r.fg == vguide_core::path::Vector::zeros())
    );
}

#[test]
fn the_compensation_is_inside_the_force_limit() {
    let limited = run("weight = 0.3\nmax_force = 0.2\ngravity_compensation = [0.0, 0.0, 0.3]");
    assert!(
        limited.iter().all(|r| r.fcm.norm() <= 0.2 + 1e-12),
        "limited to 0.2 N"
    );
    assert!(limited.iter().any(|r| r.fg.z == 0.3));
}

#[test]
fn a_bad_compensation_is_refused_with_its_key() {
    let text = "[device]\ngravity_compensation = [0.0, 0.0, 50.0]\n[fixture]\nkind = \"none\"\n";
    let err = ScenarioConfig::from_toml_str(text, FsPath::new("t.toml"), FsPath::new("."))
        .and_then(|c| c.build().map(|_| ()))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("device.gravity_compensation") && err.contains("10 N"),
        "{err}"
    );
}
