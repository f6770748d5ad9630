//! A CRTK device written against Eclipse Cyclone DDS (`tests/crtk/peer.py`, the
//! `cyclonedds` package that `.ci/run` installs), which shares no code with vguide's
//! RustDDS stack: its own IDL definitions of the ROS 2 types. vguide guides it, a second
//! node reads vguide's state, and it misbehaves on purpose: it stops, faults, disables,
//! and sends bad samples.
//!
//! Each test has its own DDS domain and they run one at a time (a lock). Timing is
//! printed, never asserted.

#[path = "crtk/common.rs"]
mod common;

use std::process::Output;
use std::time::Duration;

use common::*;
use vguide_device::record::TickRecord;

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
    // enable's, the loop's stop, disable's and the one at exit; plus one from the link
    // thread's silence guard for each gap of more than 10 ms after a tick that held a
    // force: between ticks (a VM stall, in the tick log) or between the last tick and the
    // loop's stop (not in it).
    let stalls = ticks.iter().filter(|r| r.period_us > 10_000.0).count();
    assert!(
        got.len() >= ticks.len() && got.len() <= ticks.len() + 6 + stalls,
        "{} servo_cf received for {} ticks ({stalls} gaps over 10 ms)",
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
