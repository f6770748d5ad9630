//! A CRTK arm as the slave of teleoperation through the proxy, over real DDS on loopback:
//! `vguide crtk-sim` serves the simulated device as the arm (`/PSM1`), and `vguide run`
//! guides the simulated master with `[slave] kind = "crtk"`. What is checked comes back
//! from the arm: its `measured_cp`, as crtk-sim moved it under vguide's commands.
//!
//! Each test has its own DDS domain and they run one at a time (the lock of the other
//! CRTK tests). A watchdog of 250 ms where the test is not about it: this VM stalls a
//! process for 20 to 67 ms now and then.

#[path = "crtk/common.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Output, Stdio};

use common::*;
use vguide_device::record::TickRecord;

/// The master's scenario: a hand pushes it along a line under the passive fixture, and the
/// CRTK slave follows at 5:1 with `extra` in `[slave]`.
fn master(dir: &Path, extra: &str) -> PathBuf {
    let file = dir.join("master.toml");
    std::fs::write(
        &file,
        format!(
            r#"
[device]
mass = 0.06
damping = 0.35
[path]
kind = "line"
start = [0.0, 0.0, 0.0]
end = [0.2, 0.0, 0.0]
[speed]
kind = "constant"
value = 0.03
[fixture]
kind = "passive"
[input]
kind = "tangent"
magnitude = 0.05
[slave]
kind = "crtk"
namespace = "/PSM1"
scale = 0.2
watchdog_ms = 250.0
workspace_min = [-0.05, -0.05, -0.05]
{extra}
"#
        ),
    )
    .unwrap();
    file
}

/// The arm: the simulated device at the origin with no hand on it.
fn arm(dir: &Path) -> PathBuf {
    let file = dir.join("arm.toml");
    std::fs::write(
        &file,
        "[device]\nmass = 0.06\ndamping = 0.35\n[input]\nkind = \"none\"\n[initial]\nposition = [0.0, 0.0, 0.0]\n",
    )
    .unwrap();
    file
}

fn serve_arm(dir: &Path, domain: u32, duration_s: f64) -> Child {
    vguide()
        .args(["crtk-sim", "--servo-cp", "--namespace", "/PSM1", "--domain"])
        .arg(domain.to_string())
        .args(["--duration", &duration_s.to_string()])
        .arg("--config")
        .arg(arm(dir))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn run_master(dir: &Path, config: &Path, domain: u32, duration_s: f64) -> (Output, PathBuf) {
    let log = dir.join("master.mcap");
    let out = vguide()
        .args(["run", "--device", "sim", "--quiet", "--realtime", "off"])
        .args(["--domain", &domain.to_string()])
        .args(["--duration", &duration_s.to_string()])
        .arg("--config")
        .arg(config)
        .arg("--log")
        .arg(&log)
        .output()
        .unwrap();
    (out, log)
}

/// A number after `label` in crtk-sim's report.
fn count_after(text: &str, label: &str) -> f64 {
    let at = text
        .find(label)
        .unwrap_or_else(|| panic!("{label:?} in {text}"));
    let before: String = text[..at]
        .trim_end()
        .rsplit(' ')
        .next()
        .unwrap()
        .to_string();
    before
        .parse()
        .unwrap_or_else(|_| panic!("{before:?} in {text}"))
}

/// The set-point crtk-sim was left holding, m.
fn held_target(text: &str) -> [f64; 3] {
    let line = text
        .lines()
        .find(|l| l.contains("servo_cp set-point held at the end"))
        .unwrap_or_else(|| panic!("no held set-point in {text}"));
    let inner = &line[line.find('[').unwrap() + 1..line.find(']').unwrap()];
    let v: Vec<f64> = inner
        .split(',')
        .map(|c| c.trim().parse().unwrap())
        .collect();
    [v[0], v[1], v[2]]
}

/// The ticks of a run with a slave: every one has the arm's state and a set-point.
fn slave_ticks(log: &Path) -> Vec<TickRecord> {
    let ticks = records(log);
    assert!(
        ticks
            .iter()
            .all(|r| r.slave.xs.iter().all(|c| c.is_finite())
                && r.slave.xsd.iter().all(|c| c.is_finite())),
        "the arm's state and set-point are logged every tick"
    );
    ticks
}

#[test]
fn a_crtk_arm_follows_the_proxy_at_its_scale_on_servo_cp_and_servo_cf() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    for (attempt, command) in ["servo_cp", "servo_cf"].iter().enumerate() {
        let dir = scratch(&format!("slave-{command}"));
        let domain = 70 + attempt as u32;
        let config = master(
            &dir,
            &format!("workspace_max = [0.05, 0.05, 0.05]\ncommand = \"{command}\""),
        );
        let sim = serve_arm(&dir, domain, 9.0);
        let (out, log) = run_master(&dir, &config, domain, 4.0);
        let sim_out = finish(sim, "vguide crtk-sim");
        assert!(out.status.success(), "{command}: {}", text(&out));
        let ticks = slave_ticks(&log);
        assert!(ticks.len() >= 3990 && ticks.iter().all(|r| !r.fault));
        let (first, last) = (&ticks[0], &ticks[ticks.len() - 1]);

        // The set-point is the proxy's displacement at a fifth (no tremor filter).
        let proxy = last.xp - first.xp;
        let set = last.slave.xsd - first.slave.xsd;
        assert!(
            (set - proxy * 0.2).norm() < 1e-9,
            "{command}: {set} vs {proxy}"
        );
        assert!(proxy.x > 0.05, "{command}: the master moved {} m", proxy.x);

        // The arm, as crtk-sim reports it, moved with the set-point: the same distance
        // within 5% over the run, and never more than 1 mm behind it once started.
        let arm = last.slave.xs - first.slave.xs;
        assert!(
            (arm.x - set.x).abs() <= 0.05 * set.x,
            "{command}: the arm moved {} m for a set-point's {} m",
            arm.x,
            set.x
        );
        let worst = ticks[500..]
            .iter()
            .map(|r| (r.slave.xs - r.slave.xsd).norm())
            .fold(0.0, f64::max);
        assert!(worst < 1e-3, "{command}: {worst} m behind its set-point");
        println!(
            "{command}: proxy {:.2} mm, set-point {:.3} mm, arm {:.3} mm, worst lag {:.3} mm",
            proxy.x * 1e3,
            set.x * 1e3,
            arm.x * 1e3,
            worst * 1e3
        );

        let sim_text = text(&sim_out);
        let (cp, cf) = (
            count_after(&sim_text, "servo_cp followed"),
            count_after(&sim_text, "servo_cf applied"),
        );
        if *command == "servo_cp" {
            // One per tick (a few may be lost to a stall), and no forces but none.
            assert!(cp >= 3500.0 && cf == 0.0, "{sim_text}");
            // Released at the end: the arm holds where it was measured last.
            let held = held_target(&sim_text);
            assert!(
                (held[0] - last.slave.xs.x).abs() < 1e-3,
                "held at {held:?}, last measured {}",
                last.slave.xs
            );
        } else {
            assert!(cf >= 3500.0 && cp == 0.0, "{sim_text}");
            // Released at the end: the force held is a zero wrench.
            assert!(
                sim_text.contains("command held at the end [0.0000, 0.0000, 0.0000] N"),
                "{sim_text}"
            );
        }
    }
}

#[test]
fn a_crtk_slave_leaving_its_workspace_faults_the_session_and_holds_the_arm() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let dir = scratch("slave-workspace");
    let domain = 72;
    // The set-point reaches x = 4 mm after about 20 mm of the master's travel.
    let config = master(&dir, "workspace_max = [0.004, 0.05, 0.05]");
    let sim = serve_arm(&dir, domain, 8.0);
    let (out, log) = run_master(&dir, &config, domain, 4.0);
    let sim_out = finish(sim, "vguide crtk-sim");
    let said = text(&out);
    assert!(!out.status.success(), "a fault is a failed session: {said}");
    assert!(
        said.contains("slave workspace: set-point") && said.contains("axis 0"),
        "{said}"
    );
    let ticks = slave_ticks(&log);
    let at = ticks.iter().position(|r| r.fault).expect("a fault tick");
    assert!(at > 100, "it ran before the fault ({at} ticks)");
    let before = ticks[..at].iter().map(|r| r.fcm.norm()).fold(0.0, f64::max);
    assert!(before > 0.01, "the master was asked for force: {before} N");
    assert!(ticks[at..].iter().all(|r| r.fcm.norm() == 0.0));
    // The arm was told to hold where it was, inside its workspace.
    let held = held_target(&text(&sim_out));
    assert!(held[0] <= 0.004 && held[0] > 0.002, "held at {held:?}");
}

#[test]
fn a_crtk_slave_that_is_not_there_is_a_clear_error_and_no_log() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let dir = scratch("slave-missing");
    let config = master(
        &dir,
        "workspace_max = [0.05, 0.05, 0.05]\n[crtk]\nconnect_timeout = 0.5",
    );
    let (out, log) = run_master(&dir, &config, 73, 1.0);
    let said = text(&out);
    assert!(!out.status.success());
    assert!(
        said.contains("/PSM1") && said.contains("domain 73"),
        "{said}"
    );
    assert!(!log.exists(), "no log for a session that never started");
    // A CRTK slave without its workspace is refused before anything is opened.
    let config = master(&dir, "");
    let (out, _) = run_master(&dir, &config, 73, 1.0);
    let said = text(&out);
    assert!(!out.status.success());
    assert!(said.contains("slave.workspace_max is required"), "{said}");
    // The example checks, and would connect to its arm (none on this domain).
    let example =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/realtime/teleop-crtk.toml");
    let (out, log) = run_master(&dir, &example, 74, 1.0);
    let said = text(&out);
    assert!(!out.status.success());
    assert!(
        said.contains("no measured_cp") && said.contains("/PSM1"),
        "{said}"
    );
    assert!(!log.exists());
}
