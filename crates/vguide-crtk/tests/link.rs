//! The CRTK backend against a minimal CRTK device on its own DDS domain, written here
//! with the crate's node and messages: what the backend publishes on `servo_cf`, tick by
//! tick, when the loop goes silent, and when it is dropped.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use vguide_core::path::Vector;
use vguide_crtk::msg::{Header, OperatingState, Pose, PoseStamped, WrenchStamped};
use vguide_crtk::node::RosNode;
use vguide_crtk::{CrtkConfig, CrtkDevice, ReliabilityKind};
use vguide_device::device::HapticDevice;

fn config(domain: u32) -> CrtkConfig {
    CrtkConfig::new(
        domain,
        "/link_test",
        ReliabilityKind::Reliable,
        10,
        true,
        5.0,
    )
    .unwrap()
}

/// A device that is ENABLED and homed, at rest, and records every servo_cf force.
fn fake_device(domain: u32, stop: Arc<AtomicBool>) -> std::thread::JoinHandle<Vec<Vector>> {
    std::thread::spawn(move || {
        let mut node = RosNode::open(&config(domain), "fake_device").unwrap();
        let cp = node.writer::<PoseStamped>("measured_cp").unwrap();
        let st = node.writer::<OperatingState>("operating_state").unwrap();
        let cf = node.reader::<WrenchStamped>("servo_cf").unwrap();
        let mut got = Vec::new();
        while !stop.load(Ordering::SeqCst) {
            let _ = cp.publish(PoseStamped {
                header: Header::now("base"),
                pose: Pose::default(),
            });
            let _ = st.publish(OperatingState {
                header: Header::now("base"),
                state: "ENABLED".into(),
                is_homed: true,
                is_busy: false,
            });
            while let Ok(Some((m, _))) = cf.take() {
                got.push(m.wrench.force.to_vector());
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        // Drain what is still on its way.
        let end = Instant::now() + Duration::from_millis(300);
        while Instant::now() < end {
            while let Ok(Some((m, _))) = cf.take() {
                got.push(m.wrench.force.to_vector());
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        got
    })
}

#[test]
fn commands_go_out_in_order_silence_and_drop_both_end_in_zero() {
    let domain = 71;
    let stop = Arc::new(AtomicBool::new(false));
    let device_thread = fake_device(domain, stop.clone());
    let mut device = CrtkDevice::connect(&config(domain)).unwrap();
    device.enable().unwrap();
    let sample = device.read().unwrap();
    assert_eq!(sample.position.coords, Vector::zeros());
    let forces: Vec<Vector> = (1..=5)
        .map(|i| Vector::new(0.01 * f64::from(i), 0.0, 0.0))
        .collect();
    for f in &forces {
        device.command_force(*f).unwrap();
        std::thread::sleep(Duration::from_millis(1));
    }
    // The loop goes silent holding 0.05 N: the link thread zeroes it.
    std::thread::sleep(Duration::from_millis(100));
    assert_eq!(device.stats().silences, 1);
    device.command_force(Vector::new(0.0, 0.02, 0.0)).unwrap();
    std::thread::sleep(Duration::from_millis(5));
    drop(device);
    stop.store(true, Ordering::SeqCst);
    let got = device_thread.join().unwrap();
    let nonzero: Vec<Vector> = got
        .iter()
        .copied()
        .filter(|f| *f != Vector::zeros())
        .collect();
    let mut want = forces.clone();
    want.push(Vector::new(0.0, 0.02, 0.0));
    assert_eq!(nonzero, want, "every command, in order");
    let after_fifth = got.iter().position(|f| *f == forces[4]).unwrap();
    assert_eq!(
        got[after_fifth + 1],
        Vector::zeros(),
        "silence: a zero of the link's own"
    );
    assert_eq!(*got.last().unwrap(), Vector::zeros(), "drop: zero");
}

#[test]
fn a_device_that_never_enables_is_refused_with_its_state() {
    let domain = 72;
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let t = std::thread::spawn(move || {
        let mut node = RosNode::open(&config(domain), "disabled_device").unwrap();
        let cp = node.writer::<PoseStamped>("measured_cp").unwrap();
        let st = node.writer::<OperatingState>("operating_state").unwrap();
        while !flag.load(Ordering::SeqCst) {
            let _ = cp.publish(PoseStamped::default());
            let _ = st.publish(OperatingState {
                header: Header::now("base"),
                state: "DISABLED".into(),
                is_homed: true,
                is_busy: false,
            });
            std::thread::sleep(Duration::from_millis(5));
        }
    });
    let short = CrtkConfig::new(
        domain,
        "/link_test",
        ReliabilityKind::Reliable,
        10,
        true,
        0.5,
    )
    .unwrap();
    let e = CrtkDevice::connect(&short)
        .err()
        .expect("refused")
        .to_string();
    stop.store(true, Ordering::SeqCst);
    t.join().unwrap();
    assert!(
        e.contains("/link_test did not become ENABLED and homed after state_command enable (it reports DISABLED (homed: true))"),
        "{e}"
    );
}
