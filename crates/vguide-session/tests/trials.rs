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
    let trial_log = dir.join("trial-2.mcap");
    for (trial, (from, to)) in [(0.5, 1.2), (1.4, 2.2)].into_iter().enumerate() {
        wait_until(&handle, from);
        if trial == 0 {
            handle
                .send(LoopCommand::TrialStart(trial as u32 + 1))
                .unwrap();
        } else {
            let metadata = [("subject", "S07"), ("condition", "passive")]
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .into();
            handle.start_trial(2, &trial_log, metadata).unwrap();
        }
        wait_until(&handle, to);
        handle
            .send(LoopCommand::TrialEnd(trial as u32 + 1))
            .unwrap();
    }
    // The trial log closes at its end mark, while the session goes on.
    let mut closed = Vec::new();
    while closed.is_empty() && !handle.is_finished() {
        std::thread::sleep(Duration::from_millis(5));
        closed = handle.closed_trial_logs();
    }
    assert_eq!(closed.len(), 1, "{closed:?}");
    assert!(closed[0].ended && closed[0].trial == 2 && closed[0].outcome.is_ok());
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
    // The trial's own log: its metadata, and exactly the session's ticks between the marks.
    let own = vguide_log::summarise(&trial_log).unwrap();
    assert_eq!(own.metadata["subject"], "S07");
    assert_eq!(own.metadata["condition"], "passive");
    assert_eq!(own.metadata["device"], "sim");
    assert_eq!(own.trials.len(), 1);
    assert_eq!(own.trials[0], summary.trials[1]);
    let own_records = vguide_log::records(&trial_log).unwrap();
    let (t0, t1) = (summary.trials[1].t_start, summary.trials[1].t_end);
    let between: Vec<_> = records.iter().filter(|r| r.t >= t0 && r.t <= t1).collect();
    assert_eq!(own_records.len(), between.len());
    // Bit for bit (NaN columns, such as the round trip of a device that has none, too).
    let bits = |r: &vguide_device::record::TickRecord| r.values().map(f64::to_bits);
    assert!(
        own_records
            .iter()
            .zip(&between)
            .all(|(a, b)| bits(a) == bits(b))
    );
    let _ = std::fs::remove_dir_all(&dir);
}
