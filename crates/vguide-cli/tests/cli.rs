//! The `vguide` binary as a user runs it.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::{is_png, vguide};

fn scratch(name: &str) -> PathBuf {
    common::scratch_in("cli", name)
}

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

#[test]
fn reproduce_writes_figures_and_a_summary_that_matches_spec() {
    let dir = scratch("reproduce");
    let out = vguide(&["reproduce", "--out", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "fig2_active_step.png",
        "fig3_passive_step.png",
        "zero_input.png",
    ] {
        assert!(is_png(&dir.join(f)), "{f} missing or not a PNG");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let cases = summary["step_cases"].as_array().unwrap();
    let active = cases
        .iter()
        .find(|c| c["fixture"] == "active" && c["dt_s"] == 1e-4)
        .unwrap();
    // method §6: ω_n = 57.735 rad/s, ζ = 0.27276, v_ss = 0.062992 m/s.
    assert!((active["omega_n_rad_per_s"].as_f64().unwrap() - 57.735).abs() < 1e-3);
    assert!((active["zeta"].as_f64().unwrap() - 0.27276).abs() < 1e-5);
    let v_ss = active["steady_speed_sim"].as_f64().unwrap();
    assert!((v_ss - 0.062992).abs() / 0.062992 < 0.005, "{v_ss}");
    let peak_err = (active["peak_speed_sim"].as_f64().unwrap()
        - active["peak_speed_analytic"].as_f64().unwrap())
    .abs();
    assert!(peak_err < 0.02 * active["peak_speed_analytic"].as_f64().unwrap());
    let passive = cases
        .iter()
        .find(|c| c["fixture"] == "passive" && c["dt_s"] == 1e-4)
        .unwrap();
    assert!((passive["steady_speed_sim"].as_f64().unwrap() - 0.24563).abs() / 0.24563 < 0.005);
    let zero = summary["zero_input"].as_array().unwrap();
    for z in zero {
        let (got, want) = (
            z["final_speed_sim"].as_f64().unwrap(),
            z["final_speed_expected"].as_f64().unwrap(),
        );
        assert!((got - want).abs() < 1e-3, "{z}");
    }
}

#[test]
fn simulate_writes_one_row_per_tick_with_the_contract_columns_and_a_plot() {
    let dir = scratch("simulate");
    let csv = dir.join("run.csv");
    let png = dir.join("run.png");
    let config = examples().join("passive.toml");
    let out = vguide(&[
        "simulate",
        "--config",
        config.to_str().unwrap(),
        "--out",
        csv.to_str().unwrap(),
        "--plot",
        png.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for column in "t,xm_x,xm_y,xm_z,vm_x,vm_y,vm_z,xp_x,xp_y,xp_z,vp_x,vp_y,vp_z,fcm_x,fcm_y,fcm_z,fh_x,fh_y,fh_z,s,v_d".split(',') {
        assert!(header.contains(&column), "missing column {column}");
    }
    // duration 6 s at dt 1 ms.
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 6000);
    let t_col = header.iter().position(|c| *c == "t").unwrap();
    let last_t: f64 = rows
        .last()
        .unwrap()
        .split(',')
        .nth(t_col)
        .unwrap()
        .parse()
        .unwrap();
    assert!((last_t - 5.999).abs() < 1e-9);
    assert!(is_png(&png));
}

fn run_config(name: &str, toml: &str) -> Output {
    let dir = scratch(name);
    let config = dir.join("bad.toml");
    std::fs::write(&config, toml).unwrap();
    vguide(&[
        "simulate",
        "--config",
        config.to_str().unwrap(),
        "--out",
        dir.join("x.csv").to_str().unwrap(),
    ])
}

#[test]
fn bad_config_exits_nonzero_naming_key_value_and_range_without_panicking() {
    for (name, toml, needles) in [
        (
            "mass",
            "[device]\nmass = -0.06\n",
            vec!["device.mass", "-0.06", "[0.001, 100]"],
        ),
        (
            "ktau",
            "[fixture]\nk_tau = 2.0\n",
            vec!["fixture.k_tau", "2", "(0, 1]"],
        ),
        (
            "nan",
            "[coupling]\nstiffness = nan\n",
            vec!["coupling.stiffness", "NaN"],
        ),
        ("syntax", "[sim]\ndt = = 1\n", vec!["bad.toml", "line 2"]),
    ] {
        let out = run_config(name, toml);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{name}: {stderr}");
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
        for n in needles {
            assert!(
                stderr.contains(n),
                "{name}: stderr should contain {n:?}: {stderr}"
            );
        }
    }
}

#[test]
fn missing_config_file_is_named() {
    let out = vguide(&[
        "simulate",
        "--config",
        "/no/such/file.toml",
        "--out",
        "/tmp/x.csv",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr.contains("/no/such/file.toml"), "{stderr}");
}

#[test]
fn help_lists_the_subcommands() {
    let out = vguide(&["--help"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    assert!(
        text.contains("simulate") && text.contains("reproduce"),
        "{text}"
    );
}
