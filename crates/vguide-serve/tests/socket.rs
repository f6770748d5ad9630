//! Safety at the socket: foreign origins, tokens, oversized frames, bad commands, one tab
//! in control, and a controlling socket dropped mid-trial (force to zero at the next tick).

mod common;

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::Duration;

use common::{Client, server, session_log};
use serde_json::json;
use tungstenite::Message;

/// A raw handshake; returns the response's status line.
fn handshake(addr: &str, path: &str, origin: Option<&str>) -> String {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_millis(500)))
        .unwrap();
    let origin = origin.map_or(String::new(), |o| format!("Origin: {o}\r\n"));
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: Upgrade\r\nUpgrade: websocket\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n{origin}\r\n"
    )
    .unwrap();
    // Everything until the server closes (a refusal) or goes quiet (an upgrade).
    let mut out = Vec::new();
    let mut buf = [0u8; 512];
    while let Ok(n) = s.read(&mut buf) {
        if n == 0 {
            break;
        }
        out.extend_from_slice(&buf[..n]);
        if out.starts_with(b"HTTP/1.1 101") && out.windows(4).any(|w| w == b"\r\n\r\n") {
            break;
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

#[test]
fn a_foreign_origin_is_refused_and_the_own_origin_accepted() {
    let dir = tempfile::tempdir().unwrap();
    let server = server(dir.path());
    let addr = server.addr().to_string();
    let refused = handshake(&addr, "/ws", Some("http://evil.example"));
    assert!(refused.starts_with("HTTP/1.1 403"), "{refused}");
    assert!(refused.contains("not this server's"), "{refused}");
    let own = handshake(&addr, "/ws", Some(&format!("http://{addr}")));
    assert!(own.starts_with("HTTP/1.1 101"), "{own}");
    server.shutdown().unwrap();
}

#[test]
fn a_non_loopback_bind_takes_only_sockets_with_its_token() {
    let dir = tempfile::tempdir().unwrap();
    let mut options = common::options(dir.path());
    options.bind = "0.0.0.0".parse().unwrap();
    options.token = Some("correct-horse-battery".into());
    let server = vguide_serve::start(options.validate().unwrap()).unwrap();
    let addr = format!("127.0.0.1:{}", server.addr().port());
    let missing = handshake(&addr, "/ws", None);
    assert!(
        missing.starts_with("HTTP/1.1 403") && missing.contains("token"),
        "{missing}"
    );
    let wrong = handshake(&addr, "/ws?token=correct-horse-batterz", None);
    assert!(wrong.starts_with("HTTP/1.1 403"), "{wrong}");
    let mut c = Client::connect_url(&format!("ws://{addr}/ws?token=correct-horse-battery"));
    assert!(c.state()["t"].is_number());
    assert!(
        server.url().ends_with("?token=correct-horse-battery"),
        "{}",
        server.url()
    );
    server.shutdown().unwrap();
}

#[test]
fn an_oversized_frame_closes_that_socket_and_nothing_else() {
    let dir = tempfile::tempdir().unwrap();
    let server = server(dir.path());
    let mut watcher = Client::connect(&server);
    let mut big = Client::connect(&server);
    let frame = format!(
        "{{\"cmd\":\"hello\",\"pad\":\"{}\"}}",
        "x".repeat(vguide_serve::server::MAX_FRAME_BYTES + 10)
    );
    let _ = big.ws.send(Message::text(frame));
    let closed = big
        .next_of("closed", Duration::from_secs(10))
        .expect("closed");
    assert_eq!(closed["code"], json!(1009), "{closed}");
    // The other socket still streams, and the session did not fault.
    let a = watcher.state()["tick"].as_u64().unwrap();
    std::thread::sleep(Duration::from_millis(100));
    let s = watcher.state();
    assert!(
        s["tick"].as_u64().unwrap() > a && s["fault"] == json!(0.0),
        "{s}"
    );
    server.shutdown().unwrap();
}

#[test]
fn malformed_and_unknown_commands_get_errors_and_the_session_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let server = server(dir.path());
    let mut c = Client::connect(&server);
    let before = c.state()["tick"].as_u64().unwrap();
    c.ws.send(Message::text("{not json")).unwrap();
    let e = c.next_of("error", Duration::from_secs(5)).unwrap();
    assert!(e["message"].as_str().unwrap().contains("not JSON"), "{e}");
    for (command, expected) in [
        (json!({"cmd": "teleport"}), "unknown variant"),
        (
            json!({"cmd": "pointer", "x": 1e9, "y": 0, "z": 0}),
            "x = 1000000000",
        ),
        (
            json!({"cmd": "set_fixture", "kind": "magnetic"}),
            "must be one of",
        ),
        (json!({"cmd": "set_gains", "k_tau": 7.0}), "k_tau"),
    ] {
        let r = c.call(command.clone());
        assert_eq!(r["type"], "error", "{command} -> {r}");
        assert!(
            r["message"].as_str().unwrap().contains(expected),
            "{command} -> {r}"
        );
    }
    let after = c.state();
    assert!(after["tick"].as_u64().unwrap() > before && after["fault"] == json!(0.0));
    // The scene is what it was.
    let hello = c.call(json!({"cmd": "hello"}));
    assert_eq!(hello["scene"]["fixture"]["kind"], "passive");
    server.shutdown().unwrap();
}

#[test]
fn one_tab_controls_and_the_others_watch() {
    let dir = tempfile::tempdir().unwrap();
    let server = server(dir.path());
    let mut first = Client::connect(&server);
    let mut second = Client::connect(&server);
    assert_eq!(first.call(json!({"cmd": "take_control"}))["type"], "reply");
    let refused = second.call(json!({"cmd": "set_speed_guidance", "on": false}));
    assert!(
        refused["message"]
            .as_str()
            .unwrap()
            .contains("another tab controls"),
        "{refused}"
    );
    assert_eq!(
        second.call(json!({"cmd": "hello"}))["type"],
        "reply",
        "watching is allowed"
    );
    assert_eq!(
        first.call(json!({"cmd": "release_control"}))["type"],
        "reply"
    );
    assert_eq!(
        second.call(json!({"cmd": "set_speed_guidance", "on": false}))["type"],
        "reply"
    );
    assert_eq!(second.state()["controller"], json!(second.you));
    server.shutdown().unwrap();
}

#[test]
fn a_socket_dropped_mid_trial_zeroes_force_at_the_next_tick() {
    let dir = tempfile::tempdir().unwrap();
    let server = server(dir.path());
    let log = session_log(&server);
    let mut c = Client::connect(&server);
    let start = c.welcome["scene"]["points"][0].clone();
    assert_eq!(c.call(json!({"cmd": "trial_start"}))["type"], "reply");
    // Pull the hand 2 cm off the path's start: the fixture asks for force to bring it back.
    let (x, y) = (start[0].as_f64().unwrap(), start[1].as_f64().unwrap());
    assert_eq!(
        c.call(json!({"cmd": "pointer", "x": x, "y": y + 0.02, "z": 0.0}))["type"],
        "reply"
    );
    let mut pulled = false;
    for _ in 0..200 {
        let s = c.state();
        let f =
            (s["fcm_x"].as_f64().unwrap().powi(2) + s["fcm_y"].as_f64().unwrap().powi(2)).sqrt();
        if f > 0.05 {
            pulled = true;
            break;
        }
    }
    assert!(pulled, "the device was asked for force before the drop");
    // Drop the TCP connection without a close frame.
    common::stream(&mut c.ws)
        .shutdown(std::net::Shutdown::Both)
        .unwrap();
    drop(c);
    std::thread::sleep(Duration::from_millis(400));
    server.shutdown().unwrap();

    let records = vguide_log::records(&log).unwrap();
    let t_release = release_time(&log);
    let i = records
        .iter()
        .position(|r| r.t == t_release)
        .expect("the release tick");
    assert!(
        records[i - 1].fcm.norm() > 0.0,
        "force on the tick before: {:?}",
        records[i - 1].fcm
    );
    assert!(
        records[i..].iter().all(|r| r.fcm.norm() == 0.0),
        "zero force from the release tick on"
    );
    // The abandoned trial is not scored: no results.
    assert!(!dir.path().join("trials").join("results.csv").exists());
}

/// The exact time of the release command in the session log's events.
fn release_time(log: &std::path::Path) -> f64 {
    let bytes = std::fs::read(log).unwrap();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        if message.channel.topic == vguide_log::EVENTS_TOPIC {
            let v: serde_json::Value = serde_json::from_slice(&message.data).unwrap();
            if v["message"].as_str().is_some_and(|m| m.contains("Release")) {
                return v["t"].as_f64().unwrap();
            }
        }
    }
    panic!("no release event in {}", log.display());
}

#[test]
fn a_recorded_motion_becomes_a_guide_to_preview_save_and_train_on() {
    let dir = tempfile::tempdir().unwrap();
    let server = server(dir.path());
    let mut c = Client::connect(&server);
    let points = c.welcome["scene"]["points"].as_array().unwrap().clone();
    let r = c.call(json!({"cmd": "record_start"}));
    assert_eq!(r["type"], "reply", "{r}");
    // Lead the hand along the path at about 5 cm/s.
    for p in points.iter().step_by(5) {
        c.send(json!({"cmd": "pointer", "x": p[0], "y": p[1], "z": p[2]}));
        std::thread::sleep(Duration::from_millis(20));
    }
    let r = c.call(json!({"cmd": "record_stop"}));
    assert_eq!(r["type"], "reply", "{r}");
    let length = r["preview"]["length"].as_f64().unwrap();
    assert!(length > 0.1, "the preview follows the motion: {length} m");
    let csv = std::fs::read_to_string(r["csv"].as_str().unwrap()).unwrap();
    let rows = csv.lines().count();
    assert!(
        csv.starts_with("t,x,y,z\n") && rows > 1500,
        "every tick kept: {rows} rows"
    );
    let r = c.call(json!({"cmd": "record_save", "name": "demo-1"}));
    assert_eq!(r["type"], "reply", "{r}");
    // The restart's scene (the fixture's restore sent one before it).
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    let mut profile = serde_json::Value::Null;
    while profile != "guide:demo-1" && std::time::Instant::now() < deadline {
        if let Some(scene) = c.next_of("scene", Duration::from_secs(1)) {
            profile = scene["profile"].clone();
        }
    }
    assert_eq!(profile, "guide:demo-1");
    // Saving again under the same name would overwrite: refused.
    let again = c.call(json!({"cmd": "record_save", "name": "demo-1"}));
    assert_eq!(again["type"], "error");
    server.shutdown().unwrap();
}

#[test]
fn place_here_puts_the_path_start_at_the_hand_and_refuses_a_path_outside_the_workspace() {
    let dir = tempfile::tempdir().unwrap();
    let server = server(dir.path());
    let mut c = Client::connect(&server);
    // Lead the hand 3 cm up in y from the path's start and let it settle there.
    let start = c.welcome["scene"]["points"][0].clone();
    let (x, y) = (
        start[0].as_f64().unwrap(),
        start[1].as_f64().unwrap() + 0.03,
    );
    c.call(json!({"cmd": "set_fixture", "kind": "none"}));
    c.call(json!({"cmd": "pointer", "x": x, "y": y, "z": 0.0}));
    std::thread::sleep(Duration::from_millis(1500));
    let s = c.fresh_state();
    let hand = [
        s["xm_x"].as_f64().unwrap(),
        s["xm_y"].as_f64().unwrap(),
        s["xm_z"].as_f64().unwrap(),
    ];
    let r = c.call(json!({"cmd": "place_here"}));
    assert_eq!(r["type"], "reply", "{r}");
    let scene = c.next_of("scene", Duration::from_secs(5)).unwrap();
    let first = &scene["points"][0];
    for k in 0..3 {
        assert!(
            (first[k].as_f64().unwrap() - hand[k]).abs() < 1e-5,
            "{first} vs {hand:?}"
        );
    }
    // Now lead the hand near the workspace's edge (0.2 m): the 10 cm wide arc would leave it.
    c.call(json!({"cmd": "pointer", "x": 0.19, "y": 0.19, "z": 0.0}));
    std::thread::sleep(Duration::from_millis(1500));
    let r = c.call(json!({"cmd": "place_here"}));
    assert_eq!(r["type"], "error", "{r}");
    assert!(
        r["message"]
            .as_str()
            .unwrap()
            .contains("leaves the device's workspace"),
        "{r}"
    );
    server.shutdown().unwrap();
}

#[test]
fn a_fault_latches_at_zero_force_says_why_and_clears_with_reset() {
    let dir = tempfile::tempdir().unwrap();
    let server = server(dir.path());
    let mut c = Client::connect(&server);
    // Fling the hand 20 cm: at the spring's 5 N it passes 1 m/s (the default max_velocity)
    // within milliseconds, and settles inside the workspace.
    c.call(json!({"cmd": "pointer", "x": -0.15, "y": -0.05, "z": 0.0}));
    let deadline = std::time::Instant::now() + Duration::from_secs(5);
    let mut faulted = json!(null);
    while std::time::Instant::now() < deadline {
        let s = c.state();
        if s["fault"] == json!(1.0) && s["fault_reason"].is_string() {
            faulted = s;
            break;
        }
    }
    assert!(
        faulted["fault_reason"]
            .as_str()
            .unwrap_or("")
            .contains("velocity"),
        "{faulted}"
    );
    assert_eq!(faulted["fcm_x"], json!(0.0));
    // The session went on at zero force (the trainer does not stop on a fault).
    std::thread::sleep(Duration::from_millis(1000));
    c.call(json!({"cmd": "pointer_release"}));
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(c.call(json!({"cmd": "reset_fault"}))["type"], "reply");
    let cleared = (0..200)
        .map(|_| c.state())
        .find(|s| s["fault"] == json!(0.0));
    let cleared = cleared.expect("the fault clears after the reset");
    assert!(cleared["fault_reason"].is_null(), "{cleared}");
    server.shutdown().unwrap();
}
