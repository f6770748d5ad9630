//! Helpers shared by the CRTK test files: the binaries, scratch folders, the test
//! scenario, the Cyclone DDS peer, and reading a run's log.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::Mutex;
use std::time::{SystemTime, UNIX_EPOCH};

use vguide_device::record::TickRecord;

pub static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

pub fn vguide() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vguide"))
}

pub fn scratch(name: &str) -> PathBuf {
    let nanos = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_nanos();
    let dir = std::env::temp_dir().join(format!("vguide-crtk-{name}-{nanos}"));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The default session's scenario as a file, with a 250 ms watchdog where the test is not
/// about the watchdog: this VM stalls for 20 to 67 ms now and then, and a stall must not
/// end a run whose subject is something else.
pub fn scenario(dir: &Path, duration_s: f64, watchdog_ms: f64, max_force_n: f64) -> PathBuf {
    let file = dir.join("scenario.toml");
    std::fs::write(
        &file,
        format!(
            r#"
[sim]
duration = {duration_s}
[path]
kind = "circle"
radius = 0.05
[speed]
kind = "constant"
value = 0.05
[fixture]
kind = "passive"
k_sv = 20.0
speed_filter_hz = 20.0
[input]
kind = "tangent"
magnitude = 0.2
[initial]
position = [0.05, 0.0, 0.0]
[safety]
watchdog_ms = {watchdog_ms}
max_force = {max_force_n}
"#
        ),
    )
    .unwrap();
    file
}

pub fn python_peer(args: &[&str]) -> Child {
    let ok = Command::new("python3")
        .args(["-c", "import cyclonedds"])
        .status()
        .is_ok_and(|s| s.success());
    assert!(
        ok,
        "python3 with the cyclonedds package is needed for the DDS interoperability tests: `.ci/run` installs it (pip install cyclonedds)"
    );
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/crtk/peer.py");
    Command::new("python3")
        .arg(script)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

pub fn finish(child: Child, what: &str) -> Output {
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{what} failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

pub fn run_crtk(dir: &Path, config: &Path, domain: u32, extra: &[&str]) -> (Output, PathBuf) {
    let log = dir.join("crtk.mcap");
    let out = vguide()
        .args(["run", "--device", "crtk", "--quiet", "--realtime", "off"])
        .args(["--domain", &domain.to_string()])
        .arg("--config")
        .arg(config)
        .arg("--log")
        .arg(&log)
        .args(extra)
        .output()
        .unwrap();
    (out, log)
}

pub fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

pub fn records(log: &Path) -> Vec<TickRecord> {
    vguide_log::reader::records(log).unwrap()
}

pub fn percentile(values: &mut [f64], p: f64) -> f64 {
    values.sort_by(f64::total_cmp);
    values[((values.len() - 1) as f64 * p).round() as usize]
}
