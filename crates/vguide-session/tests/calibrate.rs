//! Gravity calibration on the simulated device: a stylus configured to weigh 0.3 N is held
//! at five poses by real-time sessions, and the fitted model gives back its weight.

use std::path::Path;

use vguide_session::BackendKind;
use vguide_session::calibrate::GravityCalibration;
use vguide_sim::ScenarioConfig;

#[test]
fn the_calibration_recovers_a_0_3_n_weight_within_5_percent() {
    let scenario = ScenarioConfig::from_toml_str(
        "[device]\nweight = 0.3\n[path]\nkind = \"line\"\n",
        Path::new("test"),
        Path::new("."),
    )
    .unwrap();
    let dir = std::env::temp_dir().join(format!("vguide-calibrate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let calibration = GravityCalibration {
        backend: BackendKind::Sim,
        lib: None,
        scenario,
        poses: 5,
        hold_s: 1.5,
        log_dir: dir.clone(),
    };
    let mut asked = Vec::new();
    let fit = calibration
        .run(&mut |k, n| {
            asked.push((k, n));
            Ok(())
        })
        .unwrap();
    assert_eq!(asked, (1..=5).map(|k| (k, 5)).collect::<Vec<_>>());
    for (pose, force) in &fit.samples {
        assert!((force.z - 0.3).abs() < 0.015, "held {force:?} at {pose:?}");
        assert!(force.x.abs() < 0.01 && force.y.abs() < 0.01, "{force:?}");
    }
    // The poses span 20 mm; the model at any of them gives the weight back.
    for (pose, _) in &fit.samples {
        let f = fit.model.force(pose);
        assert!((f.z - 0.3).abs() < 0.015, "model {f:?} at {pose:?}");
    }
    // Every hold was a session with its own log.
    for k in 1..=5 {
        assert!(dir.join(format!("pose-{k}.mcap")).is_file());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_options_are_refused_before_anything_runs() {
    let calibration = GravityCalibration {
        backend: BackendKind::Sim,
        lib: None,
        scenario: ScenarioConfig::default(),
        poses: 9,
        hold_s: 1.5,
        log_dir: std::env::temp_dir(),
    };
    let err = calibration
        .run(&mut |_, _| panic!("a pose was asked for"))
        .unwrap_err();
    assert!(err.to_string().contains("--poses"), "{err}");
}
