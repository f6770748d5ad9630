//! From a demonstration to a fixture, end to end through the `vguide` binary:
//! synth → import → inspect round trip, branch-by-branch tracking on a figure-eight, and
//! pause-aware guidance.

use std::path::{Path, PathBuf};
use std::process::Output;

use vguide_core::prelude::*;

/// Runs `vguide`, which must succeed.
fn vguide(args: &[&str]) -> Output {
    let out = common::vguide(args);
    assert!(
        out.status.success(),
        "vguide {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

mod common;

fn scratch(name: &str) -> PathBuf {
    common::scratch_in("demo", name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// synth → import, returning (truth JSON, guide path).
fn make_guide(dir: &Path, shape: &str, extra: &[&str]) -> (serde_json::Value, PathBuf) {
    let csv = dir.join("demo.csv");
    let guide = dir.join("guide.json");
    let mut args = vec![
        "demo",
        "synth",
        "--shape",
        shape,
        "--rate",
        "100",
        "--noise-mm",
        "0.2",
        "--out",
        s(&csv),
    ];
    args.extend_from_slice(extra);
    let truth: serde_json::Value = serde_json::from_slice(&vguide(&args).stdout).unwrap();
    vguide(&["demo", "import", s(&csv), "--out", s(&guide)]);
    (truth, guide)
}

#[test]
fn synth_import_inspect_recovers_length_duration_speed_and_dwell() {
    for (shape, pause) in [
        ("line", "0.08:1.0"),
        ("circle", "0.15:1.5"),
        ("suture", "0.2:0.7"),
    ] {
        let dir = scratch(&format!("rt-{shape}"));
        let (truth, guide) = make_guide(&dir, shape, &["--pause", pause]);
        let png = dir.join("inspect.png");
        let out = vguide(&["demo", "inspect", s(&guide), "--json", "--plot", s(&png)]);
        let got: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let f = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap();
        let rel = |k: &str| (f(&got, k) - f(&truth, k)).abs() / f(&truth, k);
        assert!(
            rel("length_m") < 0.02,
            "{shape}: length {} vs {}",
            got["length_m"],
            truth["length_m"]
        );
        assert!(rel("duration_s") < 0.02, "{shape}: duration");
        assert!(
            rel("speed_mean") < 0.03,
            "{shape}: mean speed {} vs {}",
            got["speed_mean"],
            truth["speed_mean"]
        );
        let (gp, tp) = (
            got["pauses"].as_array().unwrap(),
            truth["pauses"].as_array().unwrap(),
        );
        assert_eq!(gp.len(), 1, "{shape}: {gp:?}");
        assert!(
            (f(&gp[0], "dwell_s") - f(&tp[0], "dwell_s")).abs() <= 0.1,
            "{shape}: dwell {gp:?} vs {tp:?}"
        );
        for key in ["samples", "speed_max"] {
            assert!(got.get(key).is_some(), "inspect --json lacks {key}");
        }
        assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    }
}

fn simulate(dir: &Path, toml: &str) -> Vec<Vec<f64>> {
    let config = dir.join("run.toml");
    let csv = dir.join("run.csv");
    let png = dir.join("run.png");
    std::fs::write(&config, toml).unwrap();
    vguide(&[
        "simulate",
        "--config",
        s(&config),
        "--out",
        s(&csv),
        "--plot",
        s(&png),
    ]);
    let text = std::fs::read_to_string(&csv).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

// Column indices of `simulate`'s CSV, looked up in the one column list.
fn col(name: &str) -> usize {
    vguide_device::record::column_index(name).unwrap()
}
const T: usize = 0;
const XM: usize = 1;
static S: std::sync::LazyLock<usize> = std::sync::LazyLock::new(|| col("s"));
static VD: std::sync::LazyLock<usize> = std::sync::LazyLock::new(|| col("v_d"));
static FCM: std::sync::LazyLock<usize> = std::sync::LazyLock::new(|| col("fcm_x"));

#[test]
fn tracked_s_rises_monotonically_through_both_crossings_of_a_figure_eight() {
    let dir = scratch("figure8");
    let (_, guide) = make_guide(&dir, "figure8", &[]);
    let rows = simulate(
        &dir,
        &format!(
            "[sim]\nduration = 9.0\n[path]\nkind = \"guide\"\nfile = {:?}\n[fixture]\nkind = \"passive\"\n[input]\nkind = \"tangent\"\nmagnitude = 0.2\n[initial]\nposition = [0.1, 0.0, 0.0]\n",
            s(&guide)
        ),
    );
    let g = vguide_demo::Guide::load(&guide).unwrap();
    let (path, _, _) = g.to_field_parts(0.2).unwrap();
    let length = path.length();
    let xm = |r: &Vec<f64>| Point::new(r[XM], r[XM + 1], r[XM + 2]);

    // The follower passes the crossing (the origin) twice, in two separate visits.
    let near: Vec<bool> = rows.iter().map(|r| xm(r).coords.norm() < 0.003).collect();
    let visits = near.windows(2).filter(|w| !w[0] && w[1]).count();
    assert_eq!(visits, 2, "expected two passes through the crossing");
    assert!(
        rows.last().unwrap()[*S] > 0.9 * length,
        "the follower should reach the end"
    );

    // Past the end the follower keeps pushing: the force stays smooth (no chatter).
    let end_row = rows
        .iter()
        .position(|r| r[*S] >= length - 1e-9)
        .expect("reaches the end");
    let force = |r: &Vec<f64>| (r[*FCM].powi(2) + r[*FCM + 1].powi(2) + r[*FCM + 2].powi(2)).sqrt();
    let tail = &rows[end_row + 200..];
    let ripple = tail
        .windows(2)
        .map(|w| (force(&w[1]) - force(&w[0])).abs())
        .sum::<f64>()
        / tail.len() as f64;
    assert!(
        ripple < 1e-3,
        "force chatters past the end: {ripple:e} N per tick"
    );

    // Up to the end of the path (past it the follower is off the guide), tracked s never
    // steps back, while the global nearest point jumps between branches.
    let end = rows
        .iter()
        .position(|r| r[*S] >= length - 0.01)
        .unwrap_or(rows.len());
    let rows = &rows[..end];
    assert_eq!(
        rows.iter()
            .map(|r| xm(r).coords.norm() < 0.003)
            .collect::<Vec<_>>()
            .windows(2)
            .filter(|w| !w[0] && w[1])
            .count(),
        2
    );
    let mut global_jumps = 0;
    let mut prev_global = path.nearest(&xm(&rows[0])).s;
    for w in rows.windows(2) {
        assert!(
            w[1][*S] >= w[0][*S],
            "tracked s fell from {} to {} at t = {}",
            w[0][*S],
            w[1][*S],
            w[1][T]
        );
        let g = path.nearest(&xm(&w[1])).s;
        if (g - prev_global).abs() > 0.25 * length {
            global_jumps += 1;
        }
        prev_global = g;
    }
    assert!(
        global_jumps >= 2,
        "the global nearest point should jump at the crossings ({global_jumps} jumps)"
    );
}

#[test]
fn a_demonstrated_pause_holds_v_d_at_zero_for_its_dwell_then_guidance_resumes() {
    let dir = scratch("pause");
    let (_, guide) = make_guide(&dir, "line", &["--pause", "0.08:1.0"]);
    let rows = simulate(
        &dir,
        &format!(
            "[sim]\nduration = 8.0\n[path]\nkind = \"guide\"\nfile = {:?}\n[fixture]\nkind = \"active\"\nspeed_guidance = true\n[input]\nkind = \"none\"\n",
            s(&guide)
        ),
    );
    let dwell = vguide_demo::Guide::load(&guide).unwrap().pauses[0].dwell_s;
    // Longest run of exactly-zero v_d before the end of the path.
    let (mut best, mut start) = ((0.0, 0.0, 0.0), None);
    for r in &rows {
        match (r[*VD] == 0.0 && r[*S] < 0.15, start) {
            (true, None) => start = Some((r[T], r[*S])),
            (false, Some((t0, s0))) => {
                if r[T] - t0 > best.0 {
                    best = (r[T] - t0, t0, s0);
                }
                start = None;
            }
            _ => {}
        }
    }
    let (held, t0, s0) = best;
    assert!(
        (held - 1.0).abs() <= 0.1,
        "v_d held at zero for {held:.3} s (guide dwell {dwell:.3} s)"
    );
    assert!(
        (s0 - 0.08).abs() < 0.003,
        "the hold starts at the pause, s = {s0}"
    );
    // Guidance resumes: v_d comes back and the follower moves on past the pause.
    let after: Vec<&Vec<f64>> = rows.iter().filter(|r| r[T] > t0 + held + 0.5).collect();
    assert!(after.iter().any(|r| r[*VD] > 0.0), "v_d never came back");
    assert!(
        after.last().unwrap()[*S] > s0 + 0.02,
        "the follower did not move on after the pause"
    );
}

#[test]
fn a_recorded_demonstration_imports_into_a_guide_of_the_motion() {
    let dir = scratch("record");
    let csv = dir.join("rec.csv");
    let _ = std::fs::remove_file(&csv);
    let _ = std::fs::remove_file(dir.join("rec.mcap"));
    let out = vguide(&["demo", "record", "--duration", "2", "--out", s(&csv)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(text.starts_with("t,x,y,z\n"));
    // Every tick of the 2 s session at 1 kHz, from t = 0.
    assert!((1990..=2010).contains(&rows.len()), "{} rows", rows.len());
    assert_eq!(rows[0][0], 0.0);
    // It starts where the default session puts the hand, (0.05, 0, 0), and the hand's
    // push moves it (the free fixture does not hold it on the circle).
    assert!(
        (rows[0][1] - 0.05).abs() < 1e-4 && rows[0][2].abs() < 1e-4,
        "{:?}",
        rows[0]
    );
    let moved = ((rows[rows.len() - 1][1] - rows[0][1]).powi(2)
        + (rows[rows.len() - 1][2] - rows[0][2]).powi(2))
    .sqrt();
    assert!(moved > 0.01, "moved {moved} m");
    let guide = dir.join("rec.json");
    let _ = std::fs::remove_file(&guide);
    let out = vguide(&["demo", "import", s(&csv), "--out", s(&guide)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        dir.join("rec.mcap").exists(),
        "the session log is kept beside it"
    );
}
