//! `[device] gravity_compensation` in a real-time session on the simulated device: every
//! tick logs the compensation, and the force sent is the controller's plus it.

mod common;

use std::process::Command;

#[test]
fn a_session_adds_the_compensation_to_the_controllers_force_and_logs_it() {
    let dir = common::scratch_in("gravity", "run");
    let config = dir.join("g.toml");
    std::fs::write(
        &config,
        "[device]\nweight = 0.3\ndamping = 2.0\ngravity_compensation = [0.0, 0.0, 0.3]\n[fixture]\nkind = \"none\"\n[input]\nkind = \"none\"\n[safety]\nengage_ramp = 0.0\n",
    )
    .unwrap();
    let log = dir.join("g.mcap");
    let vguide = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_vguide"))
            .args(args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    vguide(&[
        "run",
        "--device",
        "sim",
        "--config",
        config.to_str().unwrap(),
        "--duration",
        "1.0",
        "--realtime",
        "off",
        "--log",
        log.to_str().unwrap(),
        "-q",
    ]);
    let csv = dir.join("g.csv");
    vguide(&[
        "log",
        "export",
        "--csv",
        csv.to_str().unwrap(),
        log.to_str().unwrap(),
    ]);
    let mut reader = csv::Reader::from_path(&csv).unwrap();
    let h = reader.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let (fg, fcm, fctrl) = (col("fg_z"), col("fcm_z"), col("fctrl_z"));
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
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
