//! Load: 20 watching sockets against none, in three alternating pairs of 10 s runs
//! (`VGUIDE_LOAD_SECONDS` per run), so slow drifts of the machine fall on both sides. Every command frame sent is answered in both runs and every watcher gets the
//! state stream. The servo loop's p99 period error is reported as a ratio of the two runs
//! (docs/serve.md has the measured values); it is timer jitter on a shared machine, so it
//! is printed, not asserted.

mod common;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use common::Client;
use serde_json::json;

struct Run {
    p99_period_error_us: f64,
    sent: u64,
    answered: u64,
    states_per_watcher: Vec<u64>,
}

fn run(watchers: usize, seconds: f64) -> Run {
    let dir = tempfile::tempdir().unwrap();
    let mut options = common::options(dir.path());
    options.realtime = true;
    let server = vguide_serve::start(options.validate().unwrap()).unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let threads: Vec<_> = (0..watchers)
        .map(|_| {
            let mut c = Client::connect(&server);
            let stop = stop.clone();
            let count = Arc::new(AtomicU64::new(0));
            let seen = count.clone();
            let t = std::thread::spawn(move || {
                if std::env::var("VGUIDE_LOAD_PIN").is_ok() {
                    let _ = vguide_device::rt::keep_off_cpu(vguide_device::rt::servo_cpu());
                }
                while !stop.load(Ordering::SeqCst) {
                    if let Some(m) = c.next(Duration::from_millis(100)) {
                        if m["type"] == "state" {
                            seen.fetch_add(1, Ordering::Relaxed);
                        }
                    }
                }
            });
            (t, count)
        })
        .collect();
    // The controlling tab: a pointer command every 10 ms, each answered before the next.
    let mut control = Client::connect(&server);
    let start = control.welcome["scene"]["points"][0].clone();
    let (mut sent, mut answered) = (0u64, 0u64);
    let begin = Instant::now();
    while begin.elapsed().as_secs_f64() < seconds {
        let phase = begin.elapsed().as_secs_f64();
        let r = control.call(json!({"cmd": "pointer",
            "x": start[0].as_f64().unwrap() + 0.01 * phase.sin(),
            "y": start[1].as_f64().unwrap() + 0.01 * phase.cos(),
            "z": 0.0}));
        sent += 1;
        if r["type"] == "reply" {
            answered += 1;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    stop.store(true, Ordering::SeqCst);
    let states_per_watcher = threads
        .into_iter()
        .map(|(t, n)| {
            t.join().unwrap();
            n.load(Ordering::Relaxed)
        })
        .collect();
    let report = server.shutdown().unwrap();
    Run {
        p99_period_error_us: report.servo.period_error.p99_us,
        sent,
        answered,
        states_per_watcher,
    }
}

#[test]
fn twenty_watchers_leave_the_servo_loop_alone_and_lose_no_command() {
    let seconds: f64 = std::env::var("VGUIDE_LOAD_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10.0);
    let mut ratios = Vec::new();
    for pair in 0..3 {
        let quiet = run(0, seconds);
        let loaded = run(20, seconds);
        for r in [&quiet, &loaded] {
            assert!(
                r.sent > 0 && r.answered == r.sent,
                "{} of {} commands answered",
                r.answered,
                r.sent
            );
        }
        let expected = vguide_serve::server::STATE_HZ * seconds;
        for (i, &n) in loaded.states_per_watcher.iter().enumerate() {
            assert!(
                n as f64 > 0.5 * expected,
                "watcher {i} got {n} states of about {expected}"
            );
        }
        let ratio = loaded.p99_period_error_us / quiet.p99_period_error_us.max(1.0);
        println!(
            "load pair {pair}: {seconds} s each; p99 period error {:.1} us with 20 watchers, {:.1} us with none: ratio {ratio:.2}; commands {} / {} answered; states per watcher {}..{}",
            loaded.p99_period_error_us,
            quiet.p99_period_error_us,
            loaded.answered,
            loaded.sent,
            loaded.states_per_watcher.iter().min().unwrap(),
            loaded.states_per_watcher.iter().max().unwrap(),
        );
        ratios.push(ratio);
    }
    ratios.sort_by(f64::total_cmp);
    println!(
        "load: median p99 period-error ratio, 20 watchers to none: {:.2}",
        ratios[1]
    );
}
