//! The sampled loop's stability check as a user meets it: silent on every example, a
//! refusal with the limit for the impedance baseline at k_pf = 150 N·s/m (above m/T =
//! 60 N·s/m for the Table I device at 1 kHz with one tick of delay), and `--unchecked`
//! for those who study the instability on purpose.

use std::path::{Path, PathBuf};
use std::process::Command;

fn vguide() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vguide"))
}

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vguide-stability-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn no_example_gets_a_warning() {
    let dir = scratch("examples");
    let mut seen = 0;
    for entry in std::fs::read_dir(examples()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        seen += 1;
        let out = simulate(&path, &dir.join("out.csv"), &[]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{}: {err}", path.display());
        assert!(!err.contains("warning"), "{}: {err}", path.display());
    }
    assert!(seen >= 6, "{seen} examples");
}

/// `vguide simulate --quiet [extra] --config CONFIG --out CSV`.
fn simulate(config: &Path, csv: &Path, extra: &[&str]) -> std::process::Output {
    vguide()
        .args(["simulate", "--quiet"])
        .args(extra)
        .arg("--config")
        .arg(config)
        .arg("--out")
        .arg(csv)
        .output()
        .unwrap()
}

fn impedance_at(k_pf: f64, dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(examples().join("impedance.toml")).unwrap();
    let file = dir.join("impedance.toml");
    std::fs::write(&file, text.replace("k_pf = 5.0", &format!("k_pf = {k_pf}"))).unwrap();
    file
}

#[test]
fn the_impedance_baseline_above_its_limit_is_refused_with_the_limit() {
    let dir = scratch("refused");
    let config = impedance_at(150.0, &dir);
    let csv = dir.join("out.csv");
    let out = simulate(&config, &csv, &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("fixture.k_pf = 150 N·s/m"), "{err}");
    // m/T = 60 N·s/m, a little more with the example's 0.05 N·s/m of device damping.
    let limit: f64 = err
        .split("below its limit of ")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{err}"));
    assert!((60.0..61.0).contains(&limit), "{limit}");
    assert!(err.contains("or shorten sim.dt below"), "{err}");
    assert!(err.contains("--unchecked"), "{err}");
    assert!(!csv.exists(), "nothing written");

    let run = vguide()
        .args(["run", "--quiet", "--duration", "0.5", "--config"])
        .arg(&config)
        .arg("--log")
        .arg(dir.join("run.mcap"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(err.contains("or raise --rate above"), "{err}");
    assert!(!dir.join("run.mcap").exists());

    // Just under the limit it runs, with a warning that the margin is small.
    let near = impedance_at(55.0, &dir);
    let out = simulate(&near, &csv, &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("within a quarter of the sampled loop's stability limit"),
        "{err}"
    );
}

#[test]
fn unchecked_runs_an_unstable_loop_whose_force_stays_saturated_and_finite() {
    let dir = scratch("unchecked");
    let config = impedance_at(150.0, &dir);
    let csv = dir.join("out.csv");
    let out = simulate(&config, &csv, &["--unchecked"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("warning: --unchecked: the sampled loop is unstable"),
        "{err}"
    );
    let mut reader = csv::Reader::from_path(&csv).unwrap();
    let headers = reader.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let (fx, fy, fz) = (col("fcm_x"), col("fcm_y"), col("fcm_z"));
    let mut top: f64 = 0.0;
    for row in reader.records() {
        let row = row.unwrap();
        let f: Vec<f64> = [fx, fy, fz]
            .iter()
            .map(|&i| row[i].parse().unwrap())
            .collect();
        let n = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        assert!(n.is_finite());
        top = top.max(n);
    }
    // It chatters up to the device's 3.3 N limit and never beyond.
    assert!(top <= 3.3 + 1e-9 && top > 1.0, "{top}");
}

/// The same loop in a real-time session with `[safety] passivity = "control"`: the log
/// says when the passivity controller began to act, and every force stays finite and
/// within the device's limit. (The energy bound is tested on the simulator's fixed
/// period, vguide-sim/tests/passivity.rs: a real-time tick's length varies.)
#[test]
fn a_session_forced_through_logs_the_passivity_controller_acting() {
    let dir = scratch("session-pc");
    // Moving near v_d from the start (0.15 N requested), so safe engage passes; a
    // 0.01 N sway of the hand keeps an error for the loop's instability to grow from.
    let config = dir.join("impedance.toml");
    std::fs::write(
        &config,
        r#"
[path]
kind = "line"
start = [0.0, 0.0, 0.0]
end = [0.19, 0.0, 0.0]
[speed]
kind = "constant"
value = 0.04
[fixture]
kind = "impedance"
k_pf = 150.0
[safety]
passivity = "control"
[input]
kind = "sinusoid"
magnitude = 0.01
frequency = 3.0
direction = [0.0, 1.0, 0.0]
[initial]
position = [0.0, 0.0, 0.0]
velocity = [0.041, 0.0, 0.0]
"#,
    )
    .unwrap();
    // At 1 kHz the loop (spectral radius 1.58 by the check) grew far enough for the
    // controller to act only when late ticks kicked it: on an idle VM with regular ticks
    // (p99.9 1.2 ms) it never acted in 2 s or 4 s, under load (ticks up to 5 ms) it did.
    // At 500 Hz (radius 2.24) it acts at t = 0.29 s with regular ticks too. The subject
    // here is what the log says once the controller acts, so a run in which it never
    // needed to is run again (up to four runs), its forces still checked below.
    let log = dir.join("s.mcap");
    let mut summary = String::new();
    for _ in 0..4 {
        let out = vguide()
            .args(["run", "--unchecked", "--realtime", "off", "--duration", "2"])
            .args(["--rate", "500"])
            .arg("--config")
            .arg(&config)
            .arg("--log")
            .arg(&log)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout).to_string()
            + &String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{text}");
        assert!(
            text.contains("--unchecked: the sampled loop is unstable"),
            "{text}"
        );
        let out = vguide()
            .args(["log", "summary"])
            .arg(&log)
            .output()
            .unwrap();
        summary = String::from_utf8_lossy(&out.stdout).into_owned();
        println!("{summary}");
        if summary.contains("passivity controller acting") {
            break;
        }
    }
    assert!(summary.contains("passivity controller acting"), "{summary}");
    let csv = dir.join("s.csv");
    assert!(
        vguide()
            .args(["log", "export", "--csv"])
            .arg(&csv)
            .arg(&log)
            .status()
            .unwrap()
            .success()
    );
    let mut reader = csv::Reader::from_path(&csv).unwrap();
    let headers = reader.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let (fx, scale) = (col("fcm_x"), col("pc_scale"));
    let mut acted = false;
    for row in reader.records() {
        let row = row.unwrap();
        let f: Vec<f64> = (fx..fx + 3).map(|i| row[i].parse().unwrap()).collect();
        let n = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        assert!(n.is_finite() && n <= 3.3 + 1e-9, "{n}");
        acted |= row[scale].parse::<f64>().unwrap() < 1.0;
    }
    assert!(acted, "the force was scaled");
}
