//! What the supervisor tests share: a supervisor already engaged on a fake 1 kHz time
//! base, its input for a tick, and the checks that a fault cut force on its tick and
//! stays latched until a reset.
// Each test binary uses some of these.
#![allow(dead_code)]

use std::time::Duration;

use vguide_core::path::Vector;
use vguide_device::supervisor::{Engage, SafetyConfig, SafetyFault, Supervisor, SupervisorInput};

pub const RATE: f64 = 1000.0;
pub const T: Duration = Duration::from_millis(1);

/// A supervisor already engaged (full force), with its time base at `now`.
pub fn engaged(config: SafetyConfig) -> (Supervisor, Duration) {
    let mut s = Supervisor::new(config, RATE, 3.3).unwrap();
    let mut now = Duration::ZERO;
    for _ in 0..2000 {
        now += T;
        s.step(&input(now, Vector::zeros()));
        if s.engage_state() == Engage::Engaged {
            return (s, now);
        }
    }
    panic!("never engaged");
}

pub fn input(now: Duration, requested: Vector) -> SupervisorInput {
    SupervisorInput {
        now,
        sample_time: now,
        period: T,
        position: vguide_core::path::Point::origin(),
        velocity: Vector::zeros(),
        stretch_m: 0.0,
        requested,
        held: Vector::zeros(),
    }
}

pub fn pushes_again(s: &mut Supervisor, now: &mut Duration) -> bool {
    *now += T;
    s.step(&input(*now, Vector::new(1.0, 0.0, 0.0)))
        .force
        .norm()
        > 0.0
}

/// Common tail: the fault latched on this very tick, later ticks stay at zero, and a reset
/// goes back through safe engage.
pub fn check_latched(mut s: Supervisor, mut now: Duration, expect: fn(&SafetyFault) -> bool) {
    let fault = s.fault().expect("a fault latched");
    assert!(expect(&fault), "wrong fault: {fault}");
    for _ in 0..50 {
        assert!(
            !pushes_again(&mut s, &mut now),
            "force came back while latched"
        );
    }
    assert_eq!(s.fault(), Some(fault), "the first fault stays latched");
    s.reset();
    assert_eq!(s.engage_state(), Engage::WaitingForLowForce(0));
    // A large request right after reset is held at zero: engage needs small requests first.
    assert!(!pushes_again(&mut s, &mut now));
}

pub fn cut_within_one_tick(s: &mut Supervisor, input: SupervisorInput) {
    let out = s.step(&input);
    assert_eq!(
        out.force,
        Vector::zeros(),
        "force not zero on the faulting tick"
    );
    assert!(out.new_fault.is_some(), "the fault is reported on its tick");
}
