//! The CRTK backend over real DDS on loopback: `vguide crtk-sim` and `vguide run --device
//! crtk` as two processes, and a CRTK device written against Eclipse Cyclone DDS
//! (`tests/crtk/peer.py`, the `cyclonedds` package that `.ci/run` installs), which shares
//! no code with vguide's RustDDS stack: its own IDL definitions of the ROS 2 types.
//!
//! Each test has its own DDS domain, so nothing crosses between them; they run one at a
//! time (a lock), so that four 1 kHz processes do not share two cores. Timing is printed,
//! never asserted: the assertions are about what was sent, in what order, and on which
//! tick the supervisor latched.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::Mutex;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use vguide_device::record::TickRecord;

static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

fn vguide() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vguide"))
}

fn scratch(name: &str) -> PathBuf {
    let nanos = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_nanos();
    let dir = std::env::temp_dir().join(format!("vguide-crtk-{name}-{nanos}"));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The default session's scenario as a file, with a 250 ms watchdog where the test is not
/// about the watchdog: this VM stalls for 20 to 67 ms now and then, and a stall must not
/// end a run whose subject is something else.
fn scenario(dir: &Path, duration_s: f64, watchdog_ms: f64, max_force_n: f64) -> PathBuf {
    let file = dir.join("scenario.toml");
    std::fs::write(
        &file,
        format!(
            r#"
[sim]
duration = {duration_s}
[path]
kind = "circle"
radius = 0.05
[speed]
kind = "constant"
value = 0.05
[fixture]
kind = "passive"
k_sv = 20.0
speed_filter_hz = 20.0
[input]
kind = "tangent"
magnitude = 0.2
[initial]
position = [0.05, 0.0, 0.0]
[safety]
watchdog_ms = {watchdog_ms}
max_force = {max_force_n}
"#
        ),
    )
    .unwrap();
    file
}

fn python_peer(args: &[&str]) -> Child {
    let ok = Command::new("python3")
        .args(["-c", "import cyclonedds"])
        .status()
        .is_ok_and(|s| s.success());
    assert!(
        ok,
        "python3 with the cyclonedds package is needed for the DDS interoperability tests: `.ci/run` installs it (pip install cyclonedds)"
    );
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/crtk/peer.py");
    Command::new("python3")
        .arg(script)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn finish(child: Child, what: &str) -> Output {
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{what} failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn run_crtk(dir: &Path, config: &Path, domain: u32, extra: &[&str]) -> (Output, PathBuf) {
    let log = dir.join("crtk.mcap");
    let out = vguide()
        .args(["run", "--device", "crtk", "--quiet", "--realtime", "off"])
        .args(["--domain", &domain.to_string()])
        .arg("--config")
        .arg(config)
        .arg("--log")
        .arg(&log)
        .args(extra)
        .output()
        .unwrap();
    (out, log)
}

fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

fn records(log: &Path) -> Vec<TickRecord> {
    vguide_log::reader::records(log).unwrap()
}

fn percentile(values: &mut [f64], p: f64) -> f64 {
    values.sort_by(f64::total_cmp);
    values[((values.len() - 1) as f64 * p).round() as usize]
}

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

#[test]
fn crtk_sim_and_run_close_the_loop_over_dds_like_the_built_in_device() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let dir = scratch("loop");
    let config = scenario(&dir, 10.0, 250.0, 3.3);
    // This VM stalls a process now and then for 20 to 67 ms. Over DDS the device goes on
    // holding the last force meanwhile (the link thread zeroes it after 10 ms of
    // silence, if the link thread itself was not stalled too), so a stalled run is not
    // the guided motion this test compares: it is run again, at most three times in all,
    // and a failure without a stall fails at once.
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
        let stall = ticks.iter().map(|r| r.period_us).fold(0.0, f64::max);
        if out.status.success() && stall < 20_000.0 {
            break (ticks, sim_out);
        }
        assert!(
            stall >= 20_000.0 && attempt < 3,
            "attempt {attempt}: {}",
            text(&out)
        );
        println!(
            "attempt {attempt}: a {:.0} ms stall, run again",
            stall / 1e3
        );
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
    // sample hold (measured_cp comes at 500 Hz, so up to 2 ms old); a start skew comes on
    // top (crtk-sim makes its device at `enable`, a few ticks before the servo loop's
    // first). The best time shift between the runs takes out the skew; what is left must
    // be within the distance the master covers at its top speed in the added delay.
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
    let tolerance = top_speed * (p99 + 2000.0) * 1e-6;
    println!(
        "tolerance {:.3} mm = top speed {top_speed:.3} m/s x (p99 round trip + 2 ms)",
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

/// Runs the Cyclone DDS peer in `mode` beside `vguide run --device crtk`; returns vguide's
/// output, its log's ticks and the peer's result.
fn with_peer(
    name: &str,
    mode: &str,
    domain: u32,
    event_s: Option<f64>,
    config: (f64, f64),
) -> (Output, Vec<TickRecord>, serde_json::Value) {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let dir = scratch(name);
    let config = scenario(&dir, 2.5, config.0, config.1);
    let result = dir.join("peer.json");
    let domain_arg = domain.to_string();
    let event = event_s.map(|e| e.to_string());
    let mut args = vec![
        mode,
        "--domain",
        &domain_arg,
        "--seconds",
        "4",
        "--linger",
        "2",
    ];
    if let Some(e) = &event {
        args.extend(["--event", e]);
    }
    let out_arg = result.display().to_string();
    args.extend(["--out", &out_arg]);
    let peer = python_peer(&args);
    let (out, log) = run_crtk(&dir, &config, domain, &[]);
    finish(peer, "the Cyclone DDS peer");
    let peer: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&result).unwrap()).unwrap();
    (out, records(&log), peer)
}

/// The forces the peer received, N, in arrival order, with their stamps and arrival times.
fn received(peer: &serde_json::Value) -> Vec<(f64, f64, [f64; 3])> {
    peer["received"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| {
            let f = m["f"].as_array().unwrap();
            let c = |i: usize| f[i].as_f64().unwrap_or(f64::NAN);
            (
                m["t"].as_f64().unwrap(),
                m["stamp"].as_f64().unwrap(),
                [c(0), c(1), c(2)],
            )
        })
        .collect()
}

fn norm(f: &[f64; 3]) -> f64 {
    (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt()
}

#[test]
fn a_cyclone_dds_device_is_guided_with_finite_saturated_forces_every_tick_in_order() {
    // A low force limit, so that saturation is really exercised: the passive fixture
    // asks for more than 0.04 N while the hand pushes the mass up to speed.
    let limit = 0.04;
    let (out, ticks, peer) = with_peer("guide", "guide", 62, None, (250.0, limit));
    assert!(out.status.success(), "{}", text(&out));
    assert_eq!(ticks.len(), 2500);
    let got = received(&peer);
    // One servo_cf per tick, and around them at most five zero wrenches: connect's,
    // enable's, the loop's stop, disable's and the one at exit.
    assert!(
        got.len() >= ticks.len() && got.len() <= ticks.len() + 5,
        "{} servo_cf received for {} ticks",
        got.len(),
        ticks.len()
    );
    assert!(
        got.windows(2).all(|w| w[0].1 < w[1].1),
        "stamps strictly increase: in order, none lost or repeated"
    );
    assert!(got.iter().all(|(_, _, f)| f.iter().all(|c| c.is_finite())));
    let top = got.iter().map(|(_, _, f)| norm(f)).fold(0.0, f64::max);
    assert!(top <= limit + 1e-12, "saturated at {limit} N: top {top} N");
    assert!(
        top > 0.9 * limit,
        "the limit was reached (the test exercises saturation): {top} N"
    );
    assert!(
        ticks.iter().any(|r| r.f_requested.norm() > limit),
        "the controller asked for more than the limit"
    );
    assert_eq!(got.last().unwrap().2, [0.0; 3], "the last command is zero");
    // The device moved under guidance: the log's master went round the circle.
    let s_end = ticks.last().unwrap().s;
    assert!(s_end > 0.02, "tracked arclength {s_end} m");
}

#[test]
fn a_cyclone_dds_node_reads_the_state_vguide_publishes() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let dir = scratch("watch");
    let config = scenario(&dir, 3.0, 250.0, 3.3);
    let result = dir.join("watch.json");
    let out_arg = result.display().to_string();
    let peer = python_peer(&[
        "watch",
        "--domain",
        "63",
        "--namespace",
        "/vguide_t",
        "--seconds",
        "5",
        "--out",
        &out_arg,
    ]);
    std::thread::sleep(Duration::from_millis(500));
    let log = dir.join("sim.mcap");
    let out = vguide()
        .args(["run", "--device", "sim", "--quiet", "--realtime", "off"])
        .args(["--domain", "63", "--ros-state", "/vguide_t"])
        .arg("--config")
        .arg(&config)
        .arg("--log")
        .arg(&log)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    finish(peer, "the Cyclone DDS watcher");
    let seen: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&result).unwrap()).unwrap();
    let points = |key: &str| -> Vec<[f64; 3]> {
        seen[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| {
                let p = p.as_array().unwrap();
                [0, 1, 2].map(|i| p[i].as_f64().unwrap())
            })
            .collect()
    };
    let proxy = points("proxy");
    // 100 Hz for 3 s.
    assert!(proxy.len() > 200, "{} proxy poses", proxy.len());
    for p in &proxy {
        let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
        assert!(
            (r - 0.05).abs() < 5e-3 && p[2].abs() < 1e-3,
            "proxy {p:?} near the 5 cm circle"
        );
    }
    // Published together at each step; the watcher may stop between two of them.
    assert!(points("master").len().abs_diff(proxy.len()) <= 2);
    let forces = points("fixture_cf");
    assert!(forces.iter().all(|f| norm(f) <= 3.3 + 1e-12));
    let v_d: Vec<f64> = seen["v_d"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(
        !v_d.is_empty() && v_d.iter().all(|v| (v - 0.05).abs() < 1e-12),
        "v_d is the constant 0.05 m/s"
    );
    let s: Vec<f64> = seen["s"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let length = 2.0 * std::f64::consts::PI * 0.05;
    assert!(s.iter().all(|v| (0.0..=length).contains(v)));
    let path = seen["path"].as_array().unwrap();
    assert!(!path.is_empty(), "the path was published");
    for p in path[0].as_array().unwrap() {
        let p = p.as_array().unwrap();
        let r = p[0].as_f64().unwrap().hypot(p[1].as_f64().unwrap());
        assert!(
            (r - 0.05).abs() < 1e-9,
            "path vertex on the circle: r = {r}"
        );
    }
    let states: Vec<&str> = seen["operating_state"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert!(states.contains(&"ENABLED"), "{states:?}");
    assert_eq!(states.last(), Some(&"DISABLED"), "the end is announced");
}

/// Checks a faulted run: the reason, zero force in vguide's log from the fault tick on,
/// and zero force at the peer from the first zero after its event on.
fn check_fault(out: &Output, ticks: &[TickRecord], peer: &serde_json::Value, reason: &str) -> f64 {
    let all = text(out);
    assert!(
        !out.status.success(),
        "a fault ends `vguide run` with an error"
    );
    assert!(all.contains(reason), "{all}");
    let first = ticks.iter().position(|r| r.fault).expect("a fault latched");
    assert!(
        ticks[first..]
            .iter()
            .all(|r| r.fcm == vguide_core::path::Vector::zeros())
    );
    let event = peer["event_at"]
        .as_f64()
        .expect("the peer's event happened");
    let got = received(peer);
    let after = got
        .iter()
        .position(|(t, _, f)| *t >= event && norm(f) == 0.0)
        .expect("a zero after the event");
    assert!(
        got[after..].iter().all(|(_, _, f)| norm(f) == 0.0),
        "zero from then on"
    );
    assert!(
        got.iter().any(|(t, _, f)| *t < event && norm(f) > 0.0),
        "force was being sent before"
    );
    got[after].0 - event
}

#[test]
fn a_device_that_stops_publishing_gets_zero_force_on_the_first_tick_past_the_watchdog() {
    let (out, ticks, peer) = with_peer("stop", "stop", 64, Some(1.5), (30.0, 3.3));
    let delay = check_fault(&out, &ticks, &peer, "watchdog: newest device sample is");
    let first = ticks.iter().position(|r| r.fault).unwrap();
    // The watchdog latched on the first tick whose sample was older than 30 ms.
    assert!(
        ticks[first].sample_age_us > 30_000.0,
        "{}",
        ticks[first].sample_age_us
    );
    assert!(ticks[..first].iter().all(|r| r.sample_age_us <= 30_000.0));
    println!(
        "zero force reached the device {:.1} ms after it stopped publishing",
        delay * 1e3
    );
}

#[test]
fn a_device_reporting_fault_or_disabled_gets_zero_force_at_once() {
    for (mode, domain) in [("fault", 65), ("disabled", 66)] {
        let (out, ticks, peer) = with_peer(mode, mode, domain, Some(1.5), (250.0, 3.3));
        let state = mode.to_uppercase();
        let delay = check_fault(
            &out,
            &ticks,
            &peer,
            &format!("crtk: operating_state {state}"),
        );
        println!(
            "{state}: zero force reached the device {:.1} ms after it reported {state}",
            delay * 1e3
        );
    }
}

#[test]
fn malformed_oversized_and_non_finite_samples_are_rejected_counted_and_the_session_goes_on() {
    let (out, ticks, peer) = with_peer("malformed", "malformed", 67, Some(1.0), (250.0, 3.3));
    let all = text(&out);
    assert!(out.status.success(), "{all}");
    assert_eq!(ticks.len(), 2500);
    assert!(
        ticks
            .iter()
            .all(|r| !r.fault && r.xm.iter().all(|c| c.is_finite()))
    );
    let bad = peer["bad_sent"].as_u64().unwrap();
    assert_eq!(bad, 3);
    assert!(
        all.contains(&format!(
            ", {bad} rejected (1 malformed, 1 oversized, 1 non-finite),"
        )),
        "{all}"
    );
    assert!(all.contains("first rejection: /arm/measured_cp: "), "{all}");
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
