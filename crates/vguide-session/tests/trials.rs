//! Trials marked through the command channel reach the log, and `vguide_log::summarise`
//! reports the paper's Err (eq. 23) and the speed error per trial, as an independent
//! computation from the logged ticks gives them.

use std::time::Duration;

use vguide_session::{LoopCommand, SessionOptions, start};

fn wait_until(handle: &vguide_session::SessionHandle, t: f64) {
    while handle.snapshot().is_none_or(|(r, _)| r.t < t) {
        std::thread::sleep(Duration::from_millis(1));
    }
}

#[test]
fn marked_trials_are_summarised_with_eq_23_and_the_speed_error() {
    let dir = std::env::temp_dir().join(format!("vguide-trials-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("trials.mcap");
    let config = SessionOptions {
        duration_s: Some(2.5),
        log: log.clone(),
        signals: false,
        realtime: false,
        ..SessionOptions::default()
    }
    .validate()
    .unwrap();
    let handle = start(config).unwrap();
    for (trial, (from, to)) in [(0.5, 1.2), (1.4, 2.2)].into_iter().enumerate() {
        wait_until(&handle, from);
        handle
            .send(LoopCommand::TrialStart(trial as u32 + 1))
            .unwrap();
        wait_until(&handle, to);
        handle
            .send(LoopCommand::TrialEnd(trial as u32 + 1))
            .unwrap();
    }
    let report = handle.wait().unwrap();
    assert_eq!(report.failure(), None);

    let summary = vguide_log::summarise(&log).unwrap();
    assert_eq!(summary.metadata["device"], "sim");
    let length: f64 = summary.metadata["path_length_m"].parse().unwrap();
    assert!(
        (length - std::f64::consts::TAU * 0.05).abs() < 1e-9,
        "{length}"
    );
    assert_eq!(summary.trials.len(), 2, "{:?}", summary.trials);
    let records = vguide_log::records(&log).unwrap();
    for (k, trial) in summary.trials.iter().enumerate() {
        assert_eq!(trial.trial, Some(k as u32 + 1));
        // Independently: the ticks inside the trial, eq. 23 over forward progress on the
        // circle (the default session moves forward and never wraps in 2.5 s).
        let inside: Vec<_> = records
            .iter()
            .filter(|r| r.t >= trial.t_start && r.t <= trial.t_end)
            .collect();
        assert_eq!(inside.len() as u64, trial.ticks);
        assert!(
            inside.windows(2).all(|w| w[1].s >= w[0].s),
            "forward, no wrap"
        );
        let err: f64 = inside
            .windows(2)
            .map(|w| (w[1].v_d - w[1].speed()).abs() * (w[1].s - w[0].s))
            .sum();
        let covered = inside.last().unwrap().s - inside[0].s;
        let n = inside.len() as f64;
        let mean = inside.iter().map(|r| r.speed() - r.v_d).sum::<f64>() / n;
        let rms = (inside
            .iter()
            .map(|r| (r.speed() - r.v_d).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        assert!(
            (trial.err - err).abs() <= 1e-12 + 1e-9 * err,
            "{} vs {err}",
            trial.err
        );
        assert!((trial.covered_m - covered).abs() < 1e-12);
        assert!((trial.speed_err_mean - mean).abs() < 1e-12);
        assert!((trial.speed_err_rms - rms).abs() < 1e-12);
        assert!(
            trial.err > 0.0 && covered > 0.01,
            "the trainee moved: {covered} m"
        );
        // A mark lands at a tick boundary after it was sent, never before.
        let (from, to) = [(0.5, 1.2), (1.4, 2.2)][k];
        assert!(trial.t_start >= from && trial.t_end >= to, "{trial:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
