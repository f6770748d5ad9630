//! Scenario files: defaults, every example parses and runs, and bad input is rejected with
//! a message naming the key or line, the value and the valid range.

use std::path::{Path, PathBuf};

use vguide_sim::ScenarioConfig;

fn parse(text: &str) -> Result<vguide_sim::Scenario, String> {
    ScenarioConfig::from_toml_str(text, Path::new("test.toml"), Path::new("."))
        .and_then(|c| c.build())
        .map_err(|e| e.to_string())
}

fn examples_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

#[test]
fn an_empty_file_is_a_valid_scenario_with_documented_defaults() {
    let s = parse("").unwrap();
    assert_eq!(s.dt, 1e-3);
    assert_eq!(s.ticks, 2000);
    assert_eq!(s.substeps, 10);
    assert_eq!(s.controller.limit().max_force(), 3.3);
    assert_eq!(s.controller.coupling().stiffness, 200.0);
}

#[test]
fn every_example_builds_and_runs_without_faults() {
    let mut seen = 0;
    for entry in std::fs::read_dir(examples_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let mut scenario = ScenarioConfig::from_file(&path).unwrap().build().unwrap();
            let records = scenario.run_to_vec();
            assert!(records.iter().all(|r| !r.fault), "{}", path.display());
            assert!(
                records.iter().any(|r| r.vm.norm() > 1e-3),
                "{}: nothing moved",
                path.display()
            );
            seen += 1;
        }
    }
    assert!(seen >= 5, "one example per fixture, found {seen}");
}

fn rejects(text: &str, expected: &[&str]) {
    let err = parse(text).expect_err(text);
    for needle in expected {
        assert!(
            err.contains(needle),
            "error for {text:?} should mention {needle:?}: {err}"
        );
    }
}

#[test]
fn out_of_range_values_are_named_with_value_and_range() {
    rejects(
        "[device]\nmass = -1.0",
        &["device.mass", "-1", "[0.001, 100]"],
    );
    rejects(
        "[coupling]\nstiffness = -5.0",
        &["coupling.stiffness", "-5", "> 0"],
    );
    rejects(
        "[fixture]\nk_tau = 1.5",
        &["fixture.k_tau", "1.5", "(0, 1]"],
    );
    rejects("[fixture]\nk_tau = 0.0", &["fixture.k_tau", "(0, 1]"]);
    rejects("[sim]\ndt = 0.0", &["sim.dt", "> 0"]);
    rejects("[sim]\ndt = -0.001", &["sim.dt", "-0.001"]);
    rejects("[sim]\nsubsteps = 0", &["sim.substeps", "[1, 10000]"]);
    rejects("[device]\nmax_force = 0.0", &["device.max_force"]);
    rejects(
        "[speed]\nkind = \"sinusoid\"\nmean = 0.1\namplitude = 0.2",
        &["speed.amplitude", "0.2"],
    );
    // Checked once, by the core, and reported under the TOML key.
    rejects(
        "[fixture]\nkind = \"active\"\nk_pf = -1.0",
        &["fixture.k_pf = -1", ">= 0"],
    );
    rejects(
        "[path]\nkind = \"circle\"\nradius = 0.0",
        &["path.radius = 0", "> 0"],
    );
    rejects(
        "[fixture]\nspeed_filter_hz = -2.0",
        &["fixture.speed_filter_hz = -2", ">= 0"],
    );
    rejects(
        "[fixture]\nk_delta_min = 2.0\nk_delta_max = 1.0",
        &["k_delta_max", ">= k_delta_min"],
    );
}

#[test]
fn nan_anywhere_is_rejected() {
    rejects("[device]\nmass = nan", &["device.mass", "NaN"]);
    rejects("[coupling]\ndamping = nan", &["coupling.damping", "NaN"]);
    rejects("[fixture]\nk_c = nan", &["fixture.k_c", "NaN"]);
    rejects("[path]\nstart = [0.0, nan, 0.0]", &["path.start[1]", "NaN"]);
    rejects("[input]\nmagnitude = inf", &["input.magnitude", "inf"]);
    rejects(
        "[initial]\nvelocity = [nan, 0.0, 0.0]",
        &["initial.velocity[0]"],
    );
}

#[test]
fn unknown_keys_and_kinds_are_rejected_with_their_line() {
    rejects("[device]\nmas = 0.1", &["line 2", "mas"]);
    rejects("[fixture]\nkind = \"magnetic\"", &["magnetic", "passive"]);
    rejects(
        "[path]\nkind = \"circle\"\nradius = \"big\"",
        &["line 3", "radius"],
    );
}

#[test]
fn degenerate_paths_are_rejected() {
    rejects(
        "[path]\nstart = [0.1, 0.0, 0.0]\nend = [0.1, 0.0, 0.0]",
        &["[path]", "coincide"],
    );
    rejects(
        "[path]\nkind = \"circle\"\nnormal = [0.0, 0.0, 0.0]",
        &["path.normal", "non-zero"],
    );
    rejects("[path]\nkind = \"polyline\"", &["path.file", "required"]);
}

fn polyline_error(csv: &str) -> String {
    let dir = std::env::temp_dir().join(format!("vguide-config-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("p{}.csv", csv.len()));
    std::fs::write(&file, csv).unwrap();
    let toml = format!(
        "[path]\nkind = \"polyline\"\nfile = {:?}\n",
        file.display().to_string()
    );
    parse(&toml).expect_err(csv)
}

#[test]
fn malformed_polylines_are_rejected_with_file_and_line() {
    let e = polyline_error("x,y,z\n0,0,0\n0.1,0,0\n0.1,0,0\n0.2,0,0\n");
    assert!(e.contains(".csv:4") && e.contains("repeats"), "{e}");
    let e = polyline_error("x,y,z\n0,0,0\n0.1,abc,0\n");
    assert!(e.contains(".csv:3") && e.contains("abc"), "{e}");
    let e = polyline_error("x,y,z\n0,0,0\n0.1,NaN,0\n");
    assert!(e.contains(".csv:3") && e.contains("finite"), "{e}");
    let e = polyline_error("x,y,z\n0,0,0\n");
    assert!(e.contains("at least 2 distinct points"), "{e}");
    let e = polyline_error("x,y,z\n0,0\n0.1,0,0\n");
    assert!(e.contains(".csv:2") && e.contains("3 columns"), "{e}");
    let missing = parse("[path]\nkind = \"polyline\"\nfile = \"/nonexistent/p.csv\"").unwrap_err();
    assert!(missing.contains("/nonexistent/p.csv"), "{missing}");
}

#[test]
fn guide_paths_need_a_readable_current_guide() {
    rejects("[path]\nkind = \"guide\"", &["path.file", "required"]);
    rejects(
        "[path]\nkind = \"guide\"\nfile = \"/nonexistent/g.json\"",
        &["/nonexistent/g.json"],
    );
    let dir = std::env::temp_dir().join(format!("vguide-guide-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("old.json");
    std::fs::write(&file, r#"{"format":"vguide-guide","version":99}"#).unwrap();
    let toml = format!(
        "[path]\nkind = \"guide\"\nfile = {:?}\n",
        file.display().to_string()
    );
    let e = parse(&toml).unwrap_err();
    assert!(e.contains("old.json"), "{e}");
    std::fs::write(&file, "{ not json").unwrap();
    let e = parse(&toml).unwrap_err();
    assert!(e.contains("old.json") && e.contains("line 1"), "{e}");
    rejects(
        "[path]\nkind = \"guide\"\nfile = \"x.json\"\nmin_speed_fraction = 2.0",
        &["path.min_speed_fraction", "[0, 1]"],
    );
}

#[test]
fn a_registration_moves_the_path_the_start_and_scales_the_speed() {
    use vguide_core::path::{Curve, Point};
    let s = parse(
        "[path]\nkind = \"line\"\nstart = [0, 0, 0]\nend = [0.1, 0, 0]\n\
         [speed]\nkind = \"constant\"\nvalue = 0.04\n\
         [registration]\ntranslation = [0.01, 0.02, 0.03]\nrotation = [0, 0, 90]\nscale = 0.5\n",
    )
    .unwrap();
    let path = s.controller.field().path();
    // x in the path frame is y in the device frame, at half the size.
    assert!((path.point(0.0) - Point::new(0.01, 0.02, 0.03)).norm() < 1e-12);
    assert!((path.point(path.length()) - Point::new(0.01, 0.07, 0.03)).norm() < 1e-12);
    assert!((s.device.position() - Point::new(0.01, 0.02, 0.03)).norm() < 1e-12);
    let v_d = s.controller.field().speed_profile().at(0.02);
    assert!(
        (v_d - 0.02).abs() < 1e-12,
        "speed scales with the path: {v_d}"
    );
}

#[test]
fn a_bad_registration_is_refused_by_key() {
    let e = parse("[registration]\nscale = 0\n").unwrap_err();
    assert!(
        e.contains("registration.scale") && e.contains("0.001"),
        "{e}"
    );
    let e = parse("[registration]\nrotation = [0, 0, 1e9]\n").unwrap_err();
    assert!(e.contains("registration.rotation"), "{e}");
}
