//! Bad input, as a hostile user gives it, through the binary: each case exits 1 (never 0,
//! never a panic's 101 or an abort) with a message naming what is wrong, and touches no
//! output. The cases are the ones found by trying vguide with generated bad inputs.

mod common;

use std::path::Path;

use common::{scratch_in, vguide};

/// Runs `args`; asserts exit 1 and that stderr holds every one of `needles`.
fn refused(args: &[&str], needles: &[&str]) {
    let out = vguide(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{args:?} must exit 1: {err}");
    for needle in needles {
        assert!(
            err.contains(needle),
            "{args:?}: stderr lacks {needle:?}: {err}"
        );
    }
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A straight motion of `length` units at 100 Hz over 2 s, as `t,x,y,z`.
fn straight_csv(path: &Path, length: f64) {
    let mut text = String::from("t,x,y,z\n");
    for k in 0..=200 {
        let u = k as f64 / 200.0;
        text += &format!("{},{},0,0\n", u * 2.0, u * length);
    }
    std::fs::write(path, text).unwrap();
}

#[test]
fn imports_that_no_hand_made_are_refused_with_the_units_hint() {
    let dir = scratch_in("bad", "import");
    let out = dir.join("g.json");
    // 1e4 m of motion: no device reaches it (it used to abort allocating 40 GB).
    let far = dir.join("far.csv");
    straight_csv(&far, 1e4);
    refused(
        &["demo", "import", s(&far), "--out", s(&out)],
        &["far.csv", "spans", "--units mm"],
    );
    // A 0.3 m motion written in mm and read as metres: 300 m at 150 m/s.
    let mm = dir.join("mm.csv");
    straight_csv(&mm, 300.0);
    refused(
        &["demo", "import", s(&mm), "--out", s(&out)],
        &["mm.csv", "--units mm"],
    );
    // The same file read as mm is fine.
    let ok = vguide(&["demo", "import", s(&mm), "--units", "mm", "--out", s(&out)]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    std::fs::remove_file(&out).unwrap();
    // A resampling step that would make billions of points.
    refused(
        &[
            "demo",
            "import",
            s(&mm),
            "--units",
            "mm",
            "--resample-step",
            "1e-9",
            "--out",
            s(&out),
        ],
        &["--resample-step", "1e-9"],
    );
    assert!(!out.exists(), "no guide written from refused input");
}

#[test]
fn synthetic_demonstrations_are_bounded() {
    let dir = scratch_in("bad", "synth");
    let out = dir.join("d.csv");
    for (flag, value) in [
        ("--rate", "1e9"),
        ("--speed", "1e-9"),
        ("--pause", "0.1:1e9"),
        ("--size", "1e10"),
        ("--size", "1e300"),
    ] {
        refused(
            &[
                "demo",
                "synth",
                "--shape",
                "circle",
                flag,
                value,
                "--out",
                s(&out),
            ],
            &[flag],
        );
    }
    assert!(!out.exists());
}

#[test]
fn guides_whose_derived_fields_disagree_are_refused() {
    let dir = scratch_in("bad", "guide");
    let demo = dir.join("d.csv");
    let guide = dir.join("g.json");
    assert!(
        vguide(&["demo", "synth", "--shape", "line", "--out", s(&demo)])
            .status
            .success()
    );
    assert!(
        vguide(&["demo", "import", s(&demo), "--out", s(&guide)])
            .status
            .success()
    );
    let good: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&guide).unwrap()).unwrap();
    let cases: [(&str, serde_json::Value, &str); 5] = [
        ("duration_s", serde_json::json!(0.0), "duration_s"),
        ("duration_s", serde_json::json!(-3.0), "duration_s"),
        ("length_m", serde_json::json!(-1.0), "length_m"),
        ("length_m", serde_json::json!(1e9), "length_m"),
        ("s", serde_json::json!("shifted"), "s["),
    ];
    for (key, value, needle) in cases {
        let mut g = good.clone();
        if value == "shifted" {
            let s = g["s"].as_array_mut().unwrap();
            let v = s[3].as_f64().unwrap();
            s[3] = serde_json::json!(v + 0.01);
        } else {
            g[key] = value;
        }
        let bad = dir.join(format!("bad-{key}.json"));
        std::fs::write(&bad, g.to_string()).unwrap();
        refused(&["demo", "inspect", s(&bad)], &["bad-", needle]);
    }
}

#[test]
fn scenarios_that_switch_a_limit_off_or_block_the_loop_are_refused() {
    let dir = scratch_in("bad", "scenario");
    for (text, needle) in [
        ("[safety]\nmax_force = 1e308\n", "max_force"),
        ("[safety]\nwatchdog_ms = 1e308\n", "watchdog_ms"),
        ("[safety]\nmax_velocity = 1e308\n", "max_velocity"),
        ("[safety]\nmax_stretch = 1e308\n", "max_stretch"),
        ("[safety]\ntiming_factor = 1e308\n", "timing_factor"),
        (
            "[safety]\nengage_ticks = 0\nengage_ramp = 0.0\n",
            "engage_ticks",
        ),
        (
            "[path]\nkind = \"helix\"\nturns = 1e5\n[input]\nkind = \"none\"\n",
            "path.turns",
        ),
    ] {
        let file = dir.join("s.toml");
        std::fs::write(&file, text).unwrap();
        refused(
            &["run", "--config", s(&file), "--duration", "0.1", "-q"],
            &[needle],
        );
    }
}

#[test]
fn files_that_are_not_logs_are_refused() {
    let dir = scratch_in("bad", "logs");
    let empty = dir.join("empty.mcap");
    std::fs::write(&empty, b"").unwrap();
    let noise = dir.join("noise.mcap");
    std::fs::write(
        &noise,
        (0..4096u32)
            .map(|i| (i.wrapping_mul(2_654_435_761) >> 24) as u8)
            .collect::<Vec<u8>>(),
    )
    .unwrap();
    let json = dir.join("x.json");
    std::fs::write(&json, "{\"t\": 1}").unwrap();
    let png = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/fonts/DejaVuSans.ttf");
    for file in [
        s(&empty),
        s(&noise),
        s(&json),
        png.to_str().unwrap(),
        "/dev/null",
    ] {
        refused(&["log", "summary", file], &["not an MCAP file"]);
    }
}

#[test]
fn runaway_jobs_say_what_they_would_cost_and_need_force() {
    let dir = scratch_in("bad", "runaway");
    refused(&["run", "--duration", "1e30"], &["--duration", "1e30"]);
    refused(
        &["run", "--duration", "7200", "-q"],
        &["--duration", "--force", "GB"],
    );
    refused(&["run", "--duration", "1e-9"], &["--duration"]);
    refused(
        &["run", "--rate", "100", "--duration", "0.001"],
        &["at least one tick"],
    );
    refused(&["run", "--duration", "-1"], &["--duration -1"]);
    let long = dir.join("long.toml");
    std::fs::write(&long, "[sim]\nduration = 1e5\n").unwrap();
    let out = dir.join("long.csv");
    refused(
        &["simulate", "--config", s(&long), "--out", s(&out)],
        &["GB of CSV", "--force"],
    );
    assert!(!out.exists(), "nothing written before the refusal");
    refused(
        &[
            "sweep",
            "--experiment",
            "circle",
            "--vary",
            "k_tau=0.1:1:1000",
            "--vary",
            "k_sv=0:40:1000",
            "--out",
            s(&dir),
            "-q",
        ],
        &["1000000 points", "--force"],
    );
}

#[test]
fn small_things_that_were_accepted_silently() {
    let dir = scratch_in("bad", "small");
    // A four-number position was cut to three.
    let file = dir.join("arr.toml");
    std::fs::write(&file, "[initial]\nposition = [0.0, 0.0, 0.0, 5.0]\n").unwrap();
    let out = dir.join("x.csv");
    refused(
        &["simulate", "--config", s(&file), "--out", s(&out)],
        &["expected 3 numbers", "got 4"],
    );
    // Hand forces no hand makes.
    let force = dir.join("f.toml");
    std::fs::write(&force, "[input]\nkind = \"step\"\nmagnitude = 1e300\n").unwrap();
    refused(
        &["simulate", "--config", s(&force), "--out", s(&out)],
        &["input.magnitude", "1e300"],
    );
    let csv = dir.join("hand.csv");
    std::fs::write(&csv, "t,fx,fy,fz\n0,0.2,0,0\n1,1e300,0,0\n").unwrap();
    let table = dir.join("t.toml");
    std::fs::write(
        &table,
        format!("[input]\nkind = \"csv\"\nfile = {:?}\n", s(&csv)),
    )
    .unwrap();
    refused(
        &["simulate", "--config", s(&table), "--out", s(&out)],
        &["hand.csv:3", "100 N"],
    );
    // Keys that do nothing for the chosen kind, and [sim] dt in a real-time session: warnings.
    let unused = dir.join("u.toml");
    std::fs::write(
        &unused,
        "[sim]\ndt = 0.002\n[fixture]\nkind = \"active\"\nk_sv = 30.0\n[input]\nkind = \"none\"\nmagnitude = 2.0\n",
    )
    .unwrap();
    let run = vguide(&[
        "run",
        "--config",
        s(&unused),
        "--duration",
        "0.2",
        "-q",
        "--log",
        s(&dir.join("u.mcap")),
    ]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{err}");
    for needle in [
        "fixture.k_sv has no effect with fixture.kind = \"active\"",
        "input.magnitude has no effect with input.kind = \"none\"",
        "[sim] dt = 0.002 s is not used by a real-time session",
    ] {
        assert!(err.contains(needle), "lacks {needle:?}: {err}");
    }
}

#[test]
fn a_refused_experiment_leaves_no_folder_behind() {
    let dir = scratch_in("bad", "experiment");
    let out = dir.join("study");
    refused(
        &[
            "experiment",
            "speed-matching",
            "--subjects",
            "0",
            "--out",
            s(&out),
            "-q",
        ],
        &["--subjects"],
    );
    refused(
        &[
            "experiment",
            "circle",
            "--set",
            "k_tau=7",
            "--out",
            s(&out),
            "-q",
        ],
        &["k_tau"],
    );
    assert!(!out.exists(), "no folder made for a refused study");
}

#[test]
fn the_trainer_refuses_an_open_bind_without_a_token_and_a_weak_token() {
    refused(
        &["serve", "--bind", "0.0.0.0", "--port", "0"],
        &["--bind 0.0.0.0", "--token"],
    );
    refused(
        &["serve", "--token", "abc", "--port", "0"],
        &["--token", "8 to 128"],
    );
    refused(&["serve", "--rate", "5", "--port", "0"], &["--rate", "100"]);
}

#[test]
fn a_recording_never_overwrites_and_checks_its_duration_first() {
    let dir = scratch_in("bad", "record");
    let existing = dir.join("demo.csv");
    std::fs::write(&existing, "t,x,y,z\n0,0,0,0\n").unwrap();
    refused(
        &["demo", "record", "--duration", "1", "--out", s(&existing)],
        &["demo.csv", "exists"],
    );
    assert_eq!(
        std::fs::read_to_string(&existing).unwrap(),
        "t,x,y,z\n0,0,0,0\n"
    );
    let fresh = dir.join("fresh.csv");
    refused(
        &["demo", "record", "--duration", "0", "--out", s(&fresh)],
        &["--duration", "0"],
    );
    assert!(!fresh.exists() && !fresh.with_extension("mcap").exists());
}
