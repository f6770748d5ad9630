//! `vguide run` on the simulated device as a user runs it: rate, statistics, a log that the
//! `mcap` Python package reads, SIGINT and SIGKILL.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

fn vguide() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vguide"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vguide-run-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The `mcap` Python package's view of a log.
fn python_read(log: &Path) -> serde_json::Value {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/read_mcap.py");
    let out = Command::new("python3")
        .arg(&script)
        .arg(log)
        .output()
        .expect("python3 runs");
    assert!(
        out.status.success(),
        "the mcap Python package could not read {} (install it with `pip install mcap`, as .ci/run does): {}",
        log.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn number_after(text: &str, key: &str) -> f64 {
    let i = text
        .find(key)
        .unwrap_or_else(|| panic!("{key:?} not in output:\n{text}"))
        + key.len();
    text[i..]
        .split_whitespace()
        .next()
        .unwrap()
        .trim_end_matches(',')
        .parse()
        .unwrap()
}

#[test]
fn a_five_second_session_runs_at_1khz_and_logs_every_tick() {
    let dir = scratch("five");
    let log = dir.join("x.mcap");
    let out: Output = vguide()
        .args([
            "run",
            "--device",
            "sim",
            "--duration",
            "5",
            "--log",
            log.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The achieved rate is timing, printed and not asserted (tests never assert
    // deadlines); the tick count below is what must hold.
    let rate = number_after(&stdout, "achieved");
    println!("achieved {rate} Hz");
    assert!(rate.is_finite() && rate > 0.0, "{stdout}");
    for stat in [
        "p50",
        "p99",
        "p99.9",
        "max",
        "overruns",
        "late wake-ups",
        "fault: none",
    ] {
        assert!(stdout.contains(stat), "statistics lack {stat:?}:\n{stdout}");
    }
    let read = python_read(&log);
    assert_eq!(read["truncated"], false);
    assert_eq!(
        read["counts"]["/vguide/state"], 5000,
        "rate × duration state messages: {read}"
    );
    assert_eq!(read["counts"]["/vguide/config"], 1);
    assert!(read["counts"]["/vguide/timing"].as_u64().unwrap() >= 4);
    let span_s =
        (read["last_ns"].as_u64().unwrap() - read["first_ns"].as_u64().unwrap()) as f64 / 1e9;
    // 5000 ticks at absolute deadlines span at least 4.999 s; how much more is timing (a
    // VM stall of 163 ms has been seen), printed, not asserted.
    println!("log span {span_s} s");
    assert!(span_s >= 4.999 - 1e-3, "{span_s}");

    let names = check_summary_and_export(&dir, &log);
    check_structured_log(&read, &names);
    // The summary reports eq. 23 and the speed error from the log itself.
    let summary = vguide()
        .args(["log", "summary", log.to_str().unwrap()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&summary.stdout);
    assert!(
        text.contains("Err (eq. 23)") && text.contains("|v| - v_d mean"),
        "{text}"
    );
}

/// `log summary --json` counts every tick; `log export` writes exactly `simulate`'s columns,
/// with the simulated hand's 0.2 N and the speed columns consistent. Returns the columns.
fn check_summary_and_export(dir: &Path, log: &Path) -> Vec<String> {
    // Our own reader agrees, and exports the simulate columns.
    let summary = vguide()
        .args(["log", "summary", log.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    let s: serde_json::Value = serde_json::from_slice(&summary.stdout).unwrap();
    assert_eq!(s["state_messages"], 5000);
    assert!(s["faults"].as_array().unwrap().is_empty());
    let csv = dir.join("x.csv");
    let export = vguide()
        .args([
            "log",
            "export",
            log.to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(export.status.success());
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 5001);
    // Exactly the columns of `vguide simulate`'s CSV, in order.
    let scenario = dir.join("s.toml");
    std::fs::write(&scenario, "[sim]\nduration = 0.01\n").unwrap();
    let sim_csv = dir.join("sim.csv");
    let sim = vguide()
        .args([
            "simulate",
            "--config",
            scenario.to_str().unwrap(),
            "--out",
            sim_csv.to_str().unwrap(),
            "-q",
        ])
        .output()
        .unwrap();
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let sim_header = std::fs::read_to_string(&sim_csv).unwrap();
    let header = text.lines().next().unwrap();
    assert_eq!(header, sim_header.lines().next().unwrap());
    for column in [
        "path_dist",
        "saturated",
        "fault",
        "period_us",
        "compute_us",
        "speed",
        "speed_err",
    ] {
        assert!(
            header.split(',').any(|c| c == column),
            "{column} missing from {header}"
        );
    }
    // The hand force of the simulated device reaches the log: the simulated operator's,
    // which drives the device along the circle in the middle of the session.
    let row: Vec<f64> = text
        .lines()
        .nth(2500)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let names: Vec<String> = header.split(',').map(String::from).collect();
    let at = |name: &str| row[names.iter().position(|c| *c == name).unwrap()];
    let hand = (at("fh_x").powi(2) + at("fh_y").powi(2) + at("fh_z").powi(2)).sqrt();
    assert!(hand > 1e-3 && hand < 5.0, "hand force {hand} N");
    let tangent = nalgebra::Vector3::new(-at("xm_y"), at("xm_x"), 0.0).normalize();
    let push = at("fh_x") * tangent.x + at("fh_y") * tangent.y;
    assert!(push > 0.0, "the operator pushes along the path: {push} N");
    let speed = (at("vm_x").powi(2) + at("vm_y").powi(2) + at("vm_z").powi(2)).sqrt();
    assert!(
        (at("speed") - speed).abs() < 1e-9 && (at("speed_err") - (speed - at("v_d"))).abs() < 1e-9
    );

    names
}

/// What the Python package reads: the metadata record, the config as JSON with the
/// scenario's tables, and every channel's schema with properties.
fn check_structured_log(read: &serde_json::Value, names: &[String]) {
    // The structured parts, read by the Python package: metadata, config JSON, schemas.
    assert_eq!(read["metadata"]["device"], "sim", "{read}");
    assert_eq!(read["metadata"]["rate_hz"], "1000");
    assert!(read["metadata"]["vguide_version"].is_string());
    for key in ["path", "speed", "fixture", "coupling", "input"] {
        assert!(
            read["config"]["scenario"][key].is_object(),
            "config lacks scenario.{key}: {}",
            read["config"]
        );
    }
    assert_eq!(read["config"]["scenario"]["fixture"]["kind"], "passive");
    assert!(read["config"]["safety"]["max_force_n"].is_number());
    for schema in [
        "vguide.State",
        "vguide.Config",
        "vguide.Event",
        "vguide.Timing",
    ] {
        assert!(
            read["schema_properties"][schema].as_u64().unwrap() >= 3,
            "{schema}: {read}"
        );
    }
    assert_eq!(read["schema_properties"]["vguide.State"], names.len());
}

#[test]
fn a_file_that_is_not_mcap_is_refused() {
    let readme = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md");
    let out = vguide()
        .args(["log", "summary", readme.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("README.md") && err.contains("not an MCAP file"),
        "{err}"
    );
    let dir = scratch("notmcap");
    let csv = dir.join("x.csv");
    let out = vguide()
        .args([
            "log",
            "export",
            readme.to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(!csv.exists(), "no output is made from a bad input");
    // An earlier file is never destroyed by a bad input (a typo in the log's name here).
    let keep = dir.join("keep.csv");
    std::fs::write(&keep, "data\n").unwrap();
    let out = vguide()
        .args(["log", "export", "--csv", keep.to_str().unwrap()])
        .arg(dir.join("typo.mcap"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("typo.mcap"));
    assert_eq!(std::fs::read_to_string(&keep).unwrap(), "data\n");
}

fn start_long_run(log: &Path) -> std::process::Child {
    vguide()
        .args([
            "run",
            "--duration",
            "30",
            "--quiet",
            "--log",
            log.to_str().unwrap(),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

#[test]
fn sigkill_mid_run_leaves_a_readable_log_missing_at_most_100_ms() {
    let dir = scratch("kill");
    let log = dir.join("k.mcap");
    let mut child = start_long_run(&log);
    std::thread::sleep(Duration::from_millis(2500));
    let killed_at = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64;
    // SAFETY: sending a signal to our own child process.
    unsafe { libc::kill(child.id() as i32, libc::SIGKILL) };
    child.wait().unwrap();
    let read = python_read(&log);
    assert_eq!(read["truncated"], true, "a killed run has no footer");
    let states = read["counts"]["/vguide/state"].as_u64().unwrap();
    assert!(states > 1000, "only {states} ticks survived");
    let lost_ms = (killed_at as f64 - read["last_ns"].as_u64().unwrap() as f64) / 1e6;
    assert!(
        lost_ms <= 100.0,
        "the log ends {lost_ms:.1} ms before the kill"
    );
    // Our summary reads it too, and says it was cut short.
    let summary = vguide()
        .args(["log", "summary", log.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    let s: serde_json::Value = serde_json::from_slice(&summary.stdout).unwrap();
    assert_eq!(s["truncated"], true);
    assert_eq!(s["state_messages"].as_u64().unwrap(), states);
}

#[test]
fn sigint_sigterm_and_sighup_stop_cleanly_with_a_complete_log() {
    // SIGHUP is the terminal closing: it must end the session like Ctrl-C, not kill it.
    let signals = [
        ("int", libc::SIGINT),
        ("term", libc::SIGTERM),
        ("hup", libc::SIGHUP),
    ];
    let runs: Vec<_> = signals
        .iter()
        .map(|(name, signal)| {
            let log = scratch(name).join("s.mcap");
            (start_long_run(&log), log, *signal)
        })
        .collect();
    std::thread::sleep(Duration::from_millis(1500));
    for (child, _, signal) in &runs {
        // SAFETY: sending a signal to our own child process.
        unsafe { libc::kill(child.id() as i32, *signal) };
    }
    for (child, log, signal) in runs {
        let out = child.wait_with_output().unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        // A stall of the VM (163 ms seen) trips the supervisor's timing check before the
        // signal: a correct fault, not what this test is about, so that run is reported
        // and its signal assertions skipped; anything else must stop cleanly.
        if !out.status.success() && stdout.contains("fault: timing:") {
            println!("signal {signal}: a stall faulted the run first: {stdout}");
            continue;
        }
        assert!(
            out.status.success(),
            "signal {signal}: no fault, so exit 0: {stdout}"
        );
        assert!(
            stdout.contains("stopped: stopped"),
            "signal {signal}: {stdout}"
        );
        let read = python_read(&log);
        assert_eq!(
            read["truncated"], false,
            "signal {signal}: the log was finished with its footer"
        );
        let states = read["counts"]["/vguide/state"].as_u64().unwrap();
        assert!((1000..5000).contains(&states), "signal {signal}: {states}");
    }
}

#[test]
fn bad_run_options_are_rejected() {
    let out = vguide().args(["run", "--rate", "50000"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--rate 50000"));
    let dir = scratch("bad");
    let config = dir.join("s.toml");
    std::fs::write(&config, "[safety]\nwatchdog_ms = 0.5\n").unwrap();
    let out = vguide()
        .args([
            "run",
            "--config",
            config.to_str().unwrap(),
            "--duration",
            "0.1",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("watchdog_ms") && err.contains("two ticks"),
        "{err}"
    );
}

#[test]
fn unsafe_limits_raise_the_force_limit_above_the_rating_only_when_asked_and_are_logged() {
    let dir = common::scratch_in("run", "unsafe");
    let config = dir.join("limits.toml");
    std::fs::write(
        &config,
        "[device]\nmax_force = 3.3\n[safety]\nmax_force = 6\n",
    )
    .unwrap();
    let limit_in = |log: &std::path::Path| -> (f64, String) {
        let config = vguide_log::read_config(log).unwrap().unwrap();
        let meta = vguide_log::read_metadata(log).unwrap();
        (
            config["force_limit_n"].as_f64().unwrap(),
            meta["unsafe_limits"].clone(),
        )
    };
    // A 0.2 s run of `config` logged to `log`, with or without the flag.
    let run_logged = |log: &std::path::Path, unsafe_limits: bool| {
        let mut args = vec![
            "run",
            "--config",
            config.to_str().unwrap(),
            "--duration",
            "0.2",
            "-q",
            "--log",
            log.to_str().unwrap(),
        ];
        if unsafe_limits {
            args.push("--unsafe-limits");
        }
        common::vguide(&args)
    };
    let capped = dir.join("capped.mcap");
    let out = run_logged(&capped, false);
    assert!(out.status.success());
    let said = |o: &std::process::Output| {
        format!(
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        )
    };
    assert!(
        said(&out).contains("3.3 N applies (--unsafe-limits raises it)"),
        "{}",
        said(&out)
    );
    assert_eq!(limit_in(&capped), (3.3, "false".to_string()));
    let raised = dir.join("raised.mcap");
    let out = run_logged(&raised, true);
    assert!(out.status.success());
    assert!(
        said(&out).contains("warning: --unsafe-limits"),
        "{}",
        said(&out)
    );
    assert_eq!(limit_in(&raised), (6.0, "true".to_string()));
    let summary = common::vguide(&["log", "summary", raised.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&summary.stdout).contains("UNSAFE"));
    // The physical bound still holds with the flag.
    std::fs::write(&config, "[safety]\nmax_force = 80\n").unwrap();
    let out = run_logged(&dir.join("x.mcap"), true);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("safety.max_force = 80"));
}
