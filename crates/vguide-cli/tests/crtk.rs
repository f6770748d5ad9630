//! The CRTK backend over real DDS on loopback: `vguide crtk-sim` and `vguide run --device
//! crtk` as two processes, and a CRTK device written against Eclipse Cyclone DDS
//! (`tests/crtk/peer.py`, the `cyclonedds` package that `.ci/run` installs), which shares
//! no code with vguide's RustDDS stack: its own IDL definitions of the ROS 2 types.
//!
//! Each test has its own DDS domain, so nothing crosses between them; they run one at a
//! time (a lock), so that four 1 kHz processes do not share two cores. Timing is printed,
//! never asserted: the assertions are about what was sent, in what order, and on which
//! tick the supervisor latched.

#[path = "crtk/common.rs"]
mod common;

use std::process::Stdio;
use std::time::Duration;

use common::*;
use vguide_device::record::TickRecord;

/// The RMS distance between the two runs' master positions with `b` shifted by `shift`
/// ticks, over the ticks both have.
fn rms_at_shift(a: &[TickRecord], b: &[TickRecord], shift: i64) -> f64 {
    let pairs: Vec<f64> = (0..a.len() as i64)
        .filter_map(|i| {
            let j = i + shift;
            (j >= 0 && (j as usize) < b.len())
                .then(|| (a[i as usize].xm - b[j as usize].xm).norm_squared())
        })
        .collect();
    (pairs.iter().sum::<f64>() / pairs.len() as f64).sqrt()
}

/// How late crtk-sim's latest tick started, µs, from its closing line.
fn lateness_us(stdout: &[u8]) -> f64 {
    let text = String::from_utf8_lossy(stdout);
    let ms = text
        .split("ticks started up to ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|ms| ms.parse::<f64>().ok());
    1e3 * ms.unwrap_or_else(|| panic!("no lateness in crtk-sim's report: {text}"))
}

#[test]
fn crtk_sim_and_run_close_the_loop_over_dds_like_the_built_in_device() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let dir = scratch("loop");
    let config = scenario(&dir, 10.0, 250.0, 3.3);
    // This VM stalls a process now and then for 20 to 67 ms. Over DDS the device goes on
    // holding the last force meanwhile (the link thread zeroes it after 10 ms of
    // silence, if the link thread itself was not stalled too), and a stalled crtk-sim
    // runs the ticks it missed back to back. Either way a stalled run is not the guided
    // motion this test compares: it is run again, at most three times in all. A stall is
    // a tick period of vguide's, or a tick start of crtk-sim's, 10 ms or more late, the
    // link's own silence limit. A failure without a stall fails at once.
    let mut attempt = 0;
    let (over_dds, sim_out) = loop {
        attempt += 1;
        let domain = 60 + attempt;
        let sim = vguide()
            .args([
                "crtk-sim",
                "--domain",
                &domain.to_string(),
                "--duration",
                "16",
            ])
            .arg("--config")
            .arg(&config)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let (out, log) = run_crtk(&dir, &config, domain, &[]);
        let sim_out = finish(sim, "vguide crtk-sim");
        let ticks = if log.exists() {
            records(&log)
        } else {
            Vec::new()
        };
        let period = ticks.iter().map(|r| r.period_us).fold(0.0, f64::max);
        let stalls = [period - 1_000.0, lateness_us(&sim_out.stdout)];
        println!(
            "attempt {attempt}: vguide's longest period {:.1} ms, crtk-sim's latest tick {:.1} ms",
            period / 1e3,
            stalls[1] / 1e3
        );
        let stalled = stalls.iter().any(|&late| late >= 10_000.0);
        if out.status.success() && !stalled {
            break (ticks, sim_out);
        }
        assert!(stalled && attempt < 3, "attempt {attempt}: {}", text(&out));
    };
    let local_log = dir.join("sim.mcap");
    let local = vguide()
        .args(["run", "--device", "sim", "--quiet", "--realtime", "off"])
        .arg("--config")
        .arg(&config)
        .arg("--log")
        .arg(&local_log)
        .output()
        .unwrap();
    assert!(local.status.success(), "{}", text(&local));
    let local = records(&local_log);
    assert_eq!(over_dds.len(), 10_000, "every tick of 10 s at 1 kHz");
    assert_eq!(local.len(), 10_000);
    assert!(over_dds.iter().all(|r| !r.fault));

    // Latency: each round trip is measured on vguide's clock from the servo_cf stamp that
    // crtk-sim echoes on setpoint_cf.
    let mut rtt: Vec<f64> = over_dds
        .iter()
        .map(|r| r.rtt_us)
        .filter(|v| v.is_finite())
        .collect();
    assert!(
        rtt.len() > 9_900,
        "almost every tick has a round trip: {}",
        rtt.len()
    );
    let (p50, p99) = (percentile(&mut rtt, 0.5), percentile(&mut rtt, 0.99));
    let mut age: Vec<f64> = over_dds.iter().map(|r| r.sample_age_us).collect();
    let age_p99 = percentile(&mut age, 0.99);
    println!("round trip p50 {p50:.0} us, p99 {p99:.0} us; sample age p99 {age_p99:.0} us");

    // The guided motion is the same motion, a little later. The added delay is the link's
    // round trip (about 1 ms: crtk-sim applies a command at its next 1 kHz tick) plus the
    // age of the sample the tick used (measured_cp comes at 500 Hz, so nominally up to
    // 2 ms old, more when the VM holds a process back for a few ms); a start skew comes
    // on top (crtk-sim makes its device at `enable`, a few ticks before the servo loop's
    // first). The best time shift between the runs takes out the skew; what is left must
    // be within the distance the master covers at its top speed in the added delay, both
    // parts as measured in this run (p99), not as nominal: a run whose samples were
    // 3.7 ms old at p99 once failed a tolerance that assumed 2 ms.
    let (shift, rms) = (-30..=30)
        .map(|s| (s, rms_at_shift(&local, &over_dds, s)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    let unshifted = rms_at_shift(&local, &over_dds, 0);
    println!(
        "best shift {shift} ticks: rms {:.3} mm (unshifted {:.3} mm)",
        rms * 1e3,
        unshifted * 1e3
    );
    assert!(
        (0..=20).contains(&-shift) || (0..=20).contains(&shift),
        "the runs line up within 20 ms: shift {shift} ticks"
    );
    let top_speed = local.iter().map(TickRecord::speed).fold(0.0, f64::max);
    let tolerance = top_speed * (p99 + age_p99) * 1e-6;
    println!(
        "tolerance {:.3} mm = top speed {top_speed:.3} m/s x (p99 round trip + p99 sample age)",
        tolerance * 1e3
    );
    assert!(
        rms < tolerance,
        "rms {:.3} mm after the shift, tolerance {:.3} mm",
        rms * 1e3,
        tolerance * 1e3
    );
    let mean_speed =
        |r: &[TickRecord]| r.iter().map(TickRecord::speed).sum::<f64>() / r.len() as f64;
    let (a, b) = (mean_speed(&over_dds), mean_speed(&local));
    assert!((a - b).abs() < 0.02 * b, "mean speeds {a} and {b} m/s");

    // A CRTK device holds its last command: vguide's last one is zero.
    let sim_text = String::from_utf8_lossy(&sim_out.stdout).to_string();
    assert!(
        sim_text.contains("command held at the end [0.0000, 0.0000, 0.0000] N"),
        "{sim_text}"
    );
    assert!(sim_text.contains("1 enables"), "{sim_text}");
}

#[test]
fn vguide_devices_lists_the_crtk_devices_on_the_domain() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let sim = vguide()
        .args([
            "crtk-sim",
            "--domain",
            "68",
            "--namespace",
            "/test_arm",
            "--duration",
            "6",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let out = vguide()
        .args(["devices", "--domain", "68"])
        .output()
        .unwrap();
    let all = text(&out);
    assert!(out.status.success(), "{all}");
    assert!(all.contains("crtk: on DDS domain 68:"), "{all}");
    assert!(
        all.contains(
            "/test_arm: DISABLED (homed: true) (vguide run --device crtk --namespace /test_arm)"
        ),
        "{all}"
    );
    finish(sim, "vguide crtk-sim");
    let empty = vguide()
        .args(["devices", "--domain", "69"])
        .output()
        .unwrap();
    assert!(
        text(&empty).contains("crtk: no CRTK device seen on DDS domain 69"),
        "{}",
        text(&empty)
    );
}

#[test]
fn a_crtk_device_that_is_not_there_is_a_clear_error_and_no_log() {
    let dir = scratch("absent");
    let config = dir.join("absent.toml");
    std::fs::write(
        &config,
        "[crtk]\nconnect_timeout = 0.5\nnamespace = \"/nobody\"\n",
    )
    .unwrap();
    let (out, log) = run_crtk(&dir, &config, 70, &[]);
    let all = text(&out);
    assert!(!out.status.success());
    assert!(
        all.contains(
            "crtk: no measured_cp and operating_state from /nobody within 0.5 s on domain 70"
        ),
        "{all}"
    );
    assert!(!log.exists(), "nothing written before the device is there");
    for (args, needle) in [
        (
            vec!["--namespace", "arm"],
            "crtk namespace \"arm\" is not a ROS 2 namespace",
        ),
        (
            vec!["--domain", "300"],
            "crtk domain_id 300 is out of range: ROS 2 domains are 0 to 232",
        ),
    ] {
        let out = vguide()
            .args(["run", "--device", "crtk"])
            .args(&args)
            .output()
            .unwrap();
        assert!(!out.status.success());
        assert!(text(&out).contains(needle), "{}", text(&out));
    }
    let out = vguide()
        .args(["run", "--namespace", "/arm"])
        .output()
        .unwrap();
    assert!(
        text(&out).contains("--namespace is for --device crtk"),
        "{}",
        text(&out)
    );
}

#[test]
fn the_trainer_runs_on_a_crtk_device_and_ends_through_zero_force() {
    use std::io::{BufRead, BufReader};
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let dir = scratch("serve");
    let sim = vguide()
        .args(["crtk-sim", "--domain", "73", "--duration", "6"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let out_dir = dir.join("serve");
    let mut serve = vguide()
        .args(["serve", "--device", "crtk", "--domain", "73", "--port", "0"])
        .args(["--realtime", "off", "--out"])
        .arg(&out_dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    // Kept open to the end: serve prints its closing lines to it.
    let mut stdout = BufReader::new(serve.stdout.take().unwrap());
    stdout.read_line(&mut first).unwrap();
    assert!(
        first.starts_with("vguide trainer: open http://127.0.0.1:"),
        "{first}"
    );
    std::thread::sleep(Duration::from_millis(1500));
    // SAFETY: signalling our own child process.
    unsafe { libc::kill(serve.id() as i32, libc::SIGINT) };
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut stdout, &mut rest).unwrap();
    let status = serve.wait().unwrap();
    assert!(status.success(), "serve ended with {status}: {rest}");
    let log = out_dir.join("session-001.mcap");
    let ticks = records(&log);
    assert!(
        ticks.len() > 500,
        "{} ticks on the CRTK device",
        ticks.len()
    );
    let meta = vguide_log::reader::read_metadata(&log).unwrap();
    assert_eq!(meta.get("device").map(String::as_str), Some("crtk"));
    let sim_out = finish(sim, "vguide crtk-sim");
    let sim_text = String::from_utf8_lossy(&sim_out.stdout).to_string();
    assert!(sim_text.contains("1 enables"), "{sim_text}");
    assert!(
        sim_text.contains("command held at the end [0.0000, 0.0000, 0.0000] N"),
        "{sim_text}"
    );
}
