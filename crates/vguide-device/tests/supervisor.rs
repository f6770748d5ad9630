//! The supervisor's limits on a fake time base: saturation to the lower limit, the force
//! rate limit, and safe engage (force returns only after small requests, then ramps in).
//! The faults are in `supervisor_faults.rs`.

use std::time::Duration;

use vguide_core::path::Vector;
use vguide_device::supervisor::{Engage, SafetyConfig, Supervisor, SupervisorInput};

mod support;
use support::*;

#[test]
fn saturation_uses_the_lower_limit_and_keeps_direction() {
    let config = SafetyConfig {
        max_force_n: 5.0,
        max_force_rate_n_per_s: 1e5,
        ..SafetyConfig::default()
    };
    let (mut s, now) = engaged(config);
    assert_eq!(
        s.force_limit(),
        3.3,
        "the device's 3.3 N is lower than the configured 5 N"
    );
    let out = s.step(&input(now + T, Vector::new(3.0, 4.0, 0.0) * 2.0));
    assert!((out.force.norm() - 3.3).abs() < 1e-12);
    assert!((out.force.normalize() - Vector::new(0.6, 0.8, 0.0)).norm() < 1e-12);
    let lower = Supervisor::new(
        SafetyConfig {
            max_force_n: 1.0,
            ..SafetyConfig::default()
        },
        RATE,
        3.3,
    )
    .unwrap();
    assert_eq!(lower.force_limit(), 1.0);
}

#[test]
fn force_rate_is_limited_per_tick() {
    let config = SafetyConfig {
        max_force_rate_n_per_s: 200.0,
        ..SafetyConfig::default()
    };
    let (mut s, mut now) = engaged(config);
    let mut last = 0.0;
    for _ in 0..20 {
        now += T;
        let f = s.step(&input(now, Vector::new(0.0, 0.0, 3.0))).force.z;
        assert!(
            f - last <= 0.2 + 1e-12,
            "stepped {} N in one tick",
            f - last
        );
        last = f;
    }
    assert!(
        (last - 3.0).abs() < 1e-9,
        "reaches the request after 15 ticks of 0.2 N"
    );
}

#[test]
fn safe_engage_waits_for_three_small_ticks_then_ramps() {
    let config = SafetyConfig {
        engage_ramp_s: 0.1,
        max_force_rate_n_per_s: 1e5,
        ..SafetyConfig::default()
    };
    let mut s = Supervisor::new(config, RATE, 3.3).unwrap();
    let mut now = Duration::ZERO;
    let mut step = |s: &mut Supervisor, f: f64| {
        now += T;
        s.step(&input(now, Vector::new(f, 0.0, 0.0))).force.x
    };
    // A large request is held at zero indefinitely.
    for _ in 0..100 {
        assert_eq!(step(&mut s, 1.0), 0.0);
    }
    // Two small ticks then a large one restart the count.
    assert_eq!(
        (step(&mut s, 0.1), step(&mut s, 0.1), step(&mut s, 1.0)),
        (0.0, 0.0, 0.0)
    );
    assert_eq!(s.engage_state(), Engage::WaitingForLowForce(0));
    // Three small ticks in a row start the ramp.
    for _ in 0..3 {
        assert_eq!(step(&mut s, 0.1), 0.0);
    }
    assert!(matches!(s.engage_state(), Engage::Ramping(_)));
    // Over 0.1 s (100 ticks) a 1 N request ramps linearly to full force.
    let ramp: Vec<f64> = (0..100).map(|_| step(&mut s, 1.0)).collect();
    assert!((ramp[49] - 0.5).abs() < 0.011, "half way: {}", ramp[49]);
    assert!(ramp.windows(2).all(|w| w[1] >= w[0]));
    assert_eq!(s.engage_state(), Engage::Engaged);
    assert_eq!(step(&mut s, 1.0), 1.0);
}

#[test]
fn a_held_load_does_not_count_against_safe_engage_but_still_ramps_in() {
    let config = SafetyConfig {
        engage_ramp_s: 0.1,
        max_force_rate_n_per_s: 1e5,
        ..SafetyConfig::default()
    };
    let held = Vector::new(0.0, 0.0, 0.3);
    let with = |now, held_part| SupervisorInput {
        held: held_part,
        ..input(now, held + Vector::new(0.05, 0.0, 0.0))
    };
    // 0.3 N of gravity compensation plus 0.05 N of guidance: counted whole, it never
    // engages; with the compensation marked as held, it engages after three ticks.
    let mut counted = Supervisor::new(config, RATE, 3.3).unwrap();
    let mut marked = Supervisor::new(config, RATE, 3.3).unwrap();
    let mut now = Duration::ZERO;
    let mut last = Vector::zeros();
    for k in 0..200 {
        now += T;
        assert_eq!(
            counted.step(&with(now, Vector::zeros())).force,
            Vector::zeros()
        );
        last = marked.step(&with(now, held)).force;
        if k == 50 {
            // Half way through the ramp, the held part is ramped too: no jolt.
            assert!(last.z > 0.0 && last.z < 0.3, "{last:?}");
        }
    }
    assert_eq!(counted.engage_state(), Engage::WaitingForLowForce(0));
    assert_eq!(marked.engage_state(), Engage::Engaged);
    assert!((last - (held + Vector::new(0.05, 0.0, 0.0))).norm() < 1e-12);
}
