//! Fault injection for every supervisor layer, on a fake time base: each fault gives zero
//! (or limited) force within one tick and latches until an explicit reset, after which
//! force returns only through safe engage.

use std::time::Duration;

use vguide_core::path::Vector;
use vguide_device::device::ErrorKind;
use vguide_device::supervisor::{Engage, SafetyConfig, SafetyFault, Supervisor};

mod support;
use support::*;

#[test]
fn watchdog_cuts_force_when_the_sample_is_older_than_30_ms() {
    let (mut s, now) = engaged(SafetyConfig::default());
    let mut i = input(now + T, Vector::new(1.0, 0.0, 0.0));
    i.sample_time = now + T - Duration::from_millis(29);
    assert!(s.step(&i).force.norm() > 0.0, "29 ms old is still fresh");
    i.now += T;
    i.sample_time = i.now - Duration::from_micros(30_100);
    cut_within_one_tick(&mut s, i);
    check_latched(s, i.now, |f| matches!(f, SafetyFault::Watchdog { .. }));
    let too_short = SafetyConfig {
        watchdog_ms: 1.5,
        ..SafetyConfig::default()
    };
    assert!(
        too_short
            .validate(RATE)
            .unwrap_err()
            .to_string()
            .contains("two ticks")
    );
}

#[test]
fn velocity_limit_cuts_force() {
    let (mut s, now) = engaged(SafetyConfig::default());
    let mut i = input(now + T, Vector::new(1.0, 0.0, 0.0));
    i.velocity = Vector::new(0.0, 1.01, 0.0);
    cut_within_one_tick(&mut s, i);
    check_latched(s, i.now, |f| matches!(f, SafetyFault::Velocity { .. }));
}

#[test]
fn proxy_stretch_limit_cuts_force() {
    let (mut s, now) = engaged(SafetyConfig::default());
    let mut i = input(now + T, Vector::new(1.0, 0.0, 0.0));
    i.stretch_m = 0.031;
    cut_within_one_tick(&mut s, i);
    check_latched(s, i.now, |f| matches!(f, SafetyFault::Stretch { .. }));
}

/// Steps `s` with periods of `period` from `now`; the tick index and the time at which a
/// fault latched, if one did within `max_ticks`.
fn run_at_period(
    s: &mut Supervisor,
    now: &mut Duration,
    period: Duration,
    max_ticks: usize,
) -> Option<(usize, Duration)> {
    let start = *now;
    for k in 0..max_ticks {
        *now += period;
        let mut i = input(*now, Vector::new(1.0, 0.0, 0.0));
        i.period = period;
        let out = s.step(&i);
        if out.new_fault.is_some() {
            assert_eq!(out.force, Vector::zeros());
            return Some((k, *now - start));
        }
    }
    None
}

#[test]
fn timing_fault_when_the_mean_period_exceeds_twice_nominal() {
    let (mut s, mut now) = engaged(SafetyConfig::default());
    // Stalls of 20 ms and 67 ms among good ticks (as this VM has) do not trip it.
    for stall_ms in [20, 67] {
        now += Duration::from_millis(stall_ms);
        let mut i = input(now, Vector::new(1.0, 0.0, 0.0));
        i.period = Duration::from_millis(stall_ms);
        assert!(
            s.step(&i).force.norm() > 0.0,
            "a {stall_ms} ms stall tripped it"
        );
        assert_eq!(run_at_period(&mut s, &mut now, T, 1000), None);
    }
    // A loop running at 2.5 ms periods does, within two 0.25 s windows.
    let tripped = run_at_period(&mut s, &mut now, Duration::from_micros(2500), 1000);
    assert!(
        tripped.is_some_and(|(_, t)| t <= Duration::from_millis(500)),
        "{tripped:?}"
    );
    check_latched(s, now, |f| matches!(f, SafetyFault::Timing { .. }));
}

#[test]
fn a_loop_stalled_to_17_hz_faults_on_time_not_on_a_tick_count() {
    // Counting 100 ticks, a 17 Hz loop ran 5.8 s before the fault; judged on wall time it
    // faults within two windows (0.5 s), after a handful of ticks.
    let (mut s, mut now) = engaged(SafetyConfig::default());
    let tripped = run_at_period(&mut s, &mut now, Duration::from_micros(58_800), 1000);
    let (ticks, t) = tripped.expect("the timing fault latches");
    assert!(t <= Duration::from_millis(560), "after {t:?}");
    assert!(ticks < 10, "after {ticks} ticks");
    check_latched(s, now, |f| matches!(f, SafetyFault::Timing { .. }));
}

#[test]
fn safety_limits_can_be_tightened_but_not_switched_off() {
    let d = SafetyConfig::default();
    let cases: [(&str, SafetyConfig); 7] = [
        (
            "max_force",
            SafetyConfig {
                max_force_n: 1e308,
                ..d
            },
        ),
        (
            "watchdog_ms",
            SafetyConfig {
                watchdog_ms: 1e308,
                ..d
            },
        ),
        (
            "max_velocity",
            SafetyConfig {
                max_velocity_m_per_s: 1e308,
                ..d
            },
        ),
        (
            "max_stretch",
            SafetyConfig {
                max_stretch_m: 1e308,
                ..d
            },
        ),
        (
            "timing_factor",
            SafetyConfig {
                timing_factor: 1e308,
                ..d
            },
        ),
        (
            "engage_ticks",
            SafetyConfig {
                engage_ticks: 0,
                engage_ramp_s: 0.0,
                ..d
            },
        ),
        (
            "max_force_rate",
            SafetyConfig {
                max_force_rate_n_per_s: f64::INFINITY,
                ..d
            },
        ),
    ];
    for (key, config) in cases {
        let e = Supervisor::new(config, 1000.0, 3.3).unwrap_err();
        assert_eq!(e.key, key, "{e}");
        assert!(e.to_string().contains("must be"), "{e}");
    }
    let tighter = SafetyConfig {
        max_force_n: 1.0,
        max_velocity_m_per_s: 0.3,
        ..d
    };
    assert_eq!(
        Supervisor::new(tighter, 1000.0, 3.3).unwrap().force_limit(),
        1.0
    );
}

#[test]
fn non_finite_values_cut_force_and_latch() {
    for (which, what) in [
        "requested force",
        "device velocity",
        "proxy stretch",
        "device position",
    ]
    .into_iter()
    .enumerate()
    {
        let (mut s, now) = engaged(SafetyConfig::default());
        let mut i = input(now + T, Vector::new(1.0, 0.0, 0.0));
        match which {
            0 => i.requested = Vector::new(f64::NAN, 0.0, 0.0),
            1 => i.velocity = Vector::new(0.0, f64::INFINITY, 0.0),
            2 => i.stretch_m = f64::NAN,
            _ => i.position = vguide_core::path::Point::new(0.0, f64::NAN, 0.0),
        }
        cut_within_one_tick(&mut s, i);
        assert_eq!(s.fault(), Some(SafetyFault::NonFinite { what }), "{what}");
        check_latched(s, i.now, |f| matches!(f, SafetyFault::NonFinite { .. }));
    }
}

#[test]
fn recoverable_errors_warn_and_continue_fatal_ones_latch() {
    let (mut s, mut now) = engaged(SafetyConfig::default());
    assert_eq!(
        s.device_error(ErrorKind::Recoverable, "TEST_RECOVERABLE"),
        None
    );
    assert_eq!(s.device_error(ErrorKind::Timeout, "TEST_TIMEOUT"), None);
    assert_eq!(s.recoverable_errors(), 1);
    assert!(
        pushes_again(&mut s, &mut now),
        "force continues after a recoverable error"
    );
    let fault = s
        .device_error(ErrorKind::Fatal, "TEST_FATAL")
        .expect("fatal latches");
    assert!(matches!(
        fault,
        SafetyFault::Device {
            kind: ErrorKind::Fatal,
            code: "TEST_FATAL"
        }
    ));
    let out = s.step(&input(now + T, Vector::new(1.0, 0.0, 0.0)));
    assert_eq!(out.force, Vector::zeros());
    check_latched(s, now + T, |f| matches!(f, SafetyFault::Device { .. }));
    let (mut other, _) = engaged(SafetyConfig::default());
    assert!(
        other.device_error(ErrorKind::Other, "TEST_OTHER").is_some(),
        "unknown kinds are treated as fatal"
    );
}

#[test]
fn force_derates_to_the_continuous_rating_while_the_mean_force_is_above_it() {
    // A device rated 3.3 N peak, 1 N continuous; the controller asks for 2 N throughout.
    let config = SafetyConfig {
        continuous_window_s: 0.5,
        ..SafetyConfig::default()
    };
    let workspace = vguide_device::device::Workspace {
        min: vguide_core::path::Point::new(-1.0, -1.0, -1.0),
        max: vguide_core::path::Point::new(1.0, 1.0, 1.0),
    };
    let s = Supervisor::new(config, 1000.0, 3.3)
        .unwrap()
        .with_device_limits(1.0, workspace);
    assert_eq!(s.continuous_limit(), 1.0);
    let (mut s, mut now) = {
        let mut s = s;
        let mut now = Duration::ZERO;
        for _ in 0..2000 {
            now += T;
            s.step(&input(now, Vector::zeros()));
        }
        assert_eq!(s.engage_state(), Engage::Engaged);
        (s, now)
    };
    let mut forces = Vec::new();
    for _ in 0..5000 {
        now += T;
        forces.push(s.step(&input(now, Vector::new(2.0, 0.0, 0.0))).force.norm());
    }
    // First the full 2 N, until the mean (time constant 0.5 s) passes 1 N: about
    // 0.5 ln 2 = 0.35 s; then held near the rating.
    assert!((forces[10] - 2.0).abs() < 1e-9);
    // (The first ticks ramp up at the impulse limit of 1 N/ms.)
    let first_derated = 10 + forces[10..].iter().position(|f| *f < 1.999).unwrap();
    assert!(
        (300..=400).contains(&first_derated),
        "derated after {first_derated} ticks"
    );
    let tail = &forces[4000..];
    let mean = tail.iter().sum::<f64>() / tail.len() as f64;
    assert!(
        (mean - 1.0).abs() < 0.05,
        "mean force {mean} N at the 1 N rating"
    );
    assert!(tail.iter().all(|f| *f <= 2.0 + 1e-12));
}

#[test]
fn leaving_the_workspace_by_more_than_the_margin_latches() {
    let workspace = vguide_device::device::Workspace {
        min: vguide_core::path::Point::new(-0.08, -0.06, -0.035),
        max: vguide_core::path::Point::new(0.08, 0.06, 0.035),
    };
    let (s, mut now) = engaged(SafetyConfig::default());
    let mut s = s.with_device_limits(f64::NAN, workspace);
    assert_eq!(
        s.continuous_limit(),
        f64::INFINITY,
        "a NaN rating is ignored"
    );
    // 5 mm outside: inside the 10 mm margin.
    now += T;
    let mut i = input(now, Vector::new(1.0, 0.0, 0.0));
    i.position = vguide_core::path::Point::new(0.0, 0.0, 0.04);
    assert!(s.step(&i).new_fault.is_none());
    now += T;
    let mut i = input(now, Vector::new(1.0, 0.0, 0.0));
    i.position = vguide_core::path::Point::new(0.0, 0.0, 0.046);
    let out = s.step(&i);
    assert_eq!(out.force, Vector::zeros());
    match out.new_fault {
        Some(SafetyFault::Workspace {
            axis: 2,
            position_mm,
            ..
        }) => {
            assert!((position_mm - 46.0).abs() < 1e-9)
        }
        other => panic!("expected a workspace fault, got {other:?}"),
    }
    check_latched(s, now + T, |f| matches!(f, SafetyFault::Workspace { .. }));
}
