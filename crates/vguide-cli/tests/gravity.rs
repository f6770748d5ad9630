//! `[device] gravity_compensation` in a real-time session on the simulated device: every
//! tick logs the compensation, and the force sent is the controller's plus it.

mod common;

use std::process::Command;

#[test]
fn a_session_adds_the_compensation_to_the_controllers_force_and_logs_it() {
    let dir = common::scratch_in("gravity", "run");
    let (h, rows) = common::session_rows(
        &dir,
        "[device]\nweight = 0.3\ndamping = 2.0\ngravity_compensation = [0.0, 0.0, 0.3]\n\
         [fixture]\nkind = \"none\"\n[input]\nkind = \"none\"\n[safety]\nengage_ramp = 0.0\n",
        "1.0",
    );
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let (fg, fcm, fctrl) = (col("fg_z"), col("fcm_z"), col("fctrl_z"));
    assert!(rows.len() >= 400, "{} ticks", rows.len());
    let num = |r: &csv::StringRecord, i: usize| r[i].parse::<f64>().unwrap();
    assert!(
        rows.iter().all(|r| num(r, fg) == 0.3),
        "every tick compensates"
    );
    // Once the supervisor's soft start is over, the force sent is the sum, and the
    // compensated stylus has not fallen.
    let last = &rows[rows.len() - 1];
    assert!(
        (num(last, fcm) - (num(last, fctrl) + 0.3)).abs() < 1e-9,
        "sent {} for {} + 0.3",
        num(last, fcm),
        num(last, fctrl)
    );
    let z = num(last, col("xm_z"));
    assert!(z.abs() < 0.005, "the stylus sagged to {z} m");
}

#[test]
fn calibration_on_the_simulated_device_prints_the_weight_it_was_given() {
    let dir = common::scratch_in("gravity", "calibrate");
    let config = dir.join("w.toml");
    std::fs::write(&config, "[device]\nweight = 0.3\n[path]\nkind = \"line\"\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_vguide"))
        .args([
            "devices",
            "--calibrate-gravity",
            "--config",
            config.to_str().unwrap(),
        ])
        .args(["--hold", "1.0", "--out", dir.join("logs").to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let line = stdout
        .lines()
        .find(|l| l.starts_with("gravity_compensation = ["))
        .unwrap_or_else(|| panic!("no constant model line:\n{stdout}"));
    let numbers: Vec<f64> = line["gravity_compensation = [".len()..]
        .split(']')
        .next()
        .unwrap()
        .split(',')
        .map(|v| v.trim().parse().unwrap())
        .collect();
    assert!((numbers[2] - 0.3).abs() <= 0.015, "{line}");
    assert!(numbers[0].abs() < 0.01 && numbers[1].abs() < 0.01, "{line}");
    assert_eq!(stdout.lines().filter(|l| l.starts_with("pose ")).count(), 5);
    // A bad option is refused with its name.
    let bad = Command::new(env!("CARGO_BIN_EXE_vguide"))
        .args(["devices", "--calibrate-gravity", "--poses", "0"])
        .args(["--out", dir.join("bad").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--poses"));
    assert!(
        !dir.join("bad").exists(),
        "nothing written for a bad option"
    );
}
