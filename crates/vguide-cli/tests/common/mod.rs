//! Helpers shared by the tests that run the `vguide` binary.

#![allow(dead_code)] // each test file uses its own subset

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `vguide` with `args` and collects its output.
pub fn vguide(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vguide"))
        .args(args)
        .output()
        .expect("run vguide")
}

/// A fresh, empty scratch directory for one test (`group` keeps test files apart).
pub fn scratch_in(group: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vguide-{group}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A real PNG of some size.
pub fn is_png(path: &Path) -> bool {
    std::fs::read(path).is_ok_and(|b| b.len() > 1000 && b.starts_with(b"\x89PNG\r\n\x1a\n"))
}

/// The ticks of a session: `vguide run --device sim` on the scenario `toml` for
/// `duration` s (not real time), its log exported to CSV; the header and the rows.
pub fn session_rows(
    dir: &Path,
    toml: &str,
    duration: &str,
) -> (csv::StringRecord, Vec<csv::StringRecord>) {
    let config = dir.join("session.toml");
    std::fs::write(&config, toml).unwrap();
    let (log, csv_path) = (dir.join("session.mcap"), dir.join("session.csv"));
    let ok = |args: &[&str]| {
        let out = vguide(args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    ok(&[
        "run",
        "--device",
        "sim",
        "--config",
        config.to_str().unwrap(),
        "--duration",
        duration,
        "--realtime",
        "off",
        "--log",
        log.to_str().unwrap(),
        "-q",
    ]);
    ok(&[
        "log",
        "export",
        "--csv",
        csv_path.to_str().unwrap(),
        log.to_str().unwrap(),
    ]);
    let mut reader = csv::Reader::from_path(&csv_path).unwrap();
    let header = reader.headers().unwrap().clone();
    (header, reader.records().map(Result::unwrap).collect())
}

/// Asserts that a run succeeded, showing its exit status and both streams otherwise.
pub fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "exit {:?}\nstdout: {}\nstderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}
