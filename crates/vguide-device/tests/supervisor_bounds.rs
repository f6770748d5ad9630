//! The supervisor at the exact edge of each limit, and the numbers its faults report. The
//! mutation run (docs/testing.md) showed which boundaries and unit conversions no test
//! pinned down; each is pinned here with values exact in binary floating point.

use std::time::Duration;

use vguide_core::path::{Point, Vector};
use vguide_device::device::Workspace;
use vguide_device::supervisor::{Engage, SafetyConfig, SafetyFault, Supervisor, SupervisorInput};

const T: Duration = Duration::from_millis(1);

fn input(now: Duration, requested: Vector) -> SupervisorInput {
    SupervisorInput {
        now,
        sample_time: now,
        period: T,
        position: Point::origin(),
        velocity: Vector::zeros(),
        stretch_m: 0.0,
        requested,
        held: Vector::zeros(),
    }
}

/// Engaged on zero requests (no force history), with its time base at `now`.
fn engaged(config: SafetyConfig, workspace: Option<Workspace>) -> (Supervisor, Duration) {
    let mut s = Supervisor::new(config, 1000.0, 3.3).unwrap();
    if let Some(w) = workspace {
        s = s.with_device_limits(f64::INFINITY, w);
    }
    let mut now = Duration::ZERO;
    for _ in 0..10_000 {
        if s.engage_state() == Engage::Engaged {
            return (s, now);
        }
        now += T;
        s.step(&input(now, Vector::zeros()));
    }
    panic!("never engaged");
}

fn cube(half: f64) -> Workspace {
    Workspace {
        min: Point::new(-half, -half, -half),
        max: Point::new(half, half, half),
    }
}

#[test]
fn device_ratings_that_say_nothing_are_ignored() {
    let s = || Supervisor::new(SafetyConfig::default(), 1000.0, 3.3).unwrap();
    for bad in [f64::NAN, f64::INFINITY, 0.0, -1.0] {
        assert_eq!(
            s().with_device_limits(bad, cube(0.1)).continuous_limit(),
            f64::INFINITY
        );
    }
    assert_eq!(
        s().with_device_limits(2.0, cube(0.1)).continuous_limit(),
        2.0
    );
    // An empty or non-finite workspace is ignored: no workspace fault however far out.
    let far = Point::new(5.0, 5.0, 5.0);
    let flat = Workspace {
        min: Point::new(-0.1, 0.2, -0.1),
        max: Point::new(0.1, 0.2, 0.1),
    };
    let nan = Workspace {
        min: Point::new(-0.1, f64::NAN, -0.1),
        max: Point::new(0.1, 0.1, 0.1),
    };
    let inverted = Workspace {
        min: Point::new(-0.1, -0.1, 0.3),
        max: Point::new(0.1, 0.1, 0.1),
    };
    for w in [flat, nan, inverted] {
        let mut sup = s().with_device_limits(1.0, w);
        let mut i = input(T, Vector::zeros());
        i.position = far;
        assert_eq!(sup.step(&i).new_fault, None, "{w:?} must be ignored");
    }
    let config = SafetyConfig {
        max_velocity_m_per_s: 0.5,
        ..SafetyConfig::default()
    };
    assert_eq!(
        *Supervisor::new(config, 1000.0, 3.3).unwrap().config(),
        config
    );
}

#[test]
fn watchdog_at_its_limit_holds_and_just_past_it_cuts() {
    let (mut s, now) = engaged(SafetyConfig::default(), None);
    let mut i = input(now + T, Vector::new(0.5, 0.0, 0.0));
    i.sample_time = i.now - Duration::from_millis(30);
    assert_eq!(
        s.step(&i).new_fault,
        None,
        "30 ms old is within the 30 ms limit"
    );
    i.now += T;
    i.sample_time = i.now - Duration::from_millis(32);
    assert_eq!(
        s.step(&i).new_fault,
        Some(SafetyFault::Watchdog {
            age_ms: 32.0,
            limit_ms: 30.0
        })
    );
}

#[test]
fn workspace_margin_holds_on_both_sides_and_the_fault_reports_mm() {
    // Workspace ±0.125 m, margin 0.0625 m: the tool may go to ±0.1875 m.
    let config = SafetyConfig {
        workspace_margin_m: 0.0625,
        ..SafetyConfig::default()
    };
    for (axis, sign) in [(0, -1.0), (1, 1.0), (2, -1.0)] {
        let (mut s, now) = engaged(config, Some(cube(0.125)));
        let mut i = input(now + T, Vector::zeros());
        i.position[axis] = sign * 0.1875;
        assert_eq!(s.step(&i).new_fault, None, "at the margin on axis {axis}");
        i.now += T;
        i.position[axis] = sign * 0.25;
        assert_eq!(
            s.step(&i).new_fault,
            Some(SafetyFault::Workspace {
                axis,
                position_mm: sign * 250.0,
                min_mm: -125.0,
                max_mm: 125.0
            })
        );
    }
}

#[test]
fn velocity_and_stretch_at_their_limits_hold_and_beyond_cut_with_their_values() {
    let config = SafetyConfig {
        max_velocity_m_per_s: 0.5,
        max_stretch_m: 0.03125,
        ..SafetyConfig::default()
    };
    let (mut s, now) = engaged(config, None);
    let mut i = input(now + T, Vector::zeros());
    i.velocity = Vector::new(0.5, 0.0, 0.0);
    i.stretch_m = 0.03125;
    assert_eq!(s.step(&i).new_fault, None, "both exactly at their limits");
    i.now += T;
    i.velocity = Vector::new(0.75, 0.0, 0.0);
    assert_eq!(
        s.step(&i).new_fault,
        Some(SafetyFault::Velocity {
            speed: 0.75,
            limit: 0.5
        })
    );
    let (mut s, now) = engaged(config, None);
    let mut i = input(now + T, Vector::zeros());
    i.stretch_m = 0.0625;
    assert_eq!(
        s.step(&i).new_fault,
        Some(SafetyFault::Stretch {
            stretch_mm: 62.5,
            limit_mm: 31.25
        })
    );
}

/// Steps `ticks` ticks of `period`; the first fault, if any.
fn periods(
    s: &mut Supervisor,
    now: &mut Duration,
    period: Duration,
    ticks: usize,
) -> Option<SafetyFault> {
    for _ in 0..ticks {
        *now += period;
        let mut i = input(*now, Vector::zeros());
        i.period = period;
        if let Some(f) = s.step(&i).new_fault {
            return Some(f);
        }
    }
    None
}

/// Periods that are powers of two in seconds, so every sum and mean below is exact.
const P_512: Duration = Duration::from_nanos(1_953_125); // 2^-9 s
const P_256: Duration = Duration::from_nanos(3_906_250); // 2^-8 s

/// Engaged at a 1024 Hz nominal rate (a 2^-10 s period), its timing window fresh.
fn engaged_1024() -> (Supervisor, Duration) {
    let mut s = Supervisor::new(SafetyConfig::default(), 1024.0, 3.3).unwrap();
    let mut now = Duration::ZERO;
    let mut ticks = 0usize;
    while s.engage_state() != Engage::Engaged {
        assert!(ticks < 10_000, "never engaged: {:?}", s.fault());
        now += P_512;
        let mut i = input(now, Vector::zeros());
        i.period = P_512;
        s.step(&i);
        ticks += 1;
    }
    // Finish the window the engage ticks opened: a window is exactly 128 such periods.
    let rest = (128 - ticks % 128) % 128;
    assert_eq!(periods(&mut s, &mut now, P_512, rest), None);
    (s, now)
}

#[test]
fn timing_windows_close_on_their_length_and_judge_the_mean_against_the_factor() {
    // A mean of exactly twice nominal is allowed by the factor 2.
    let (mut s, mut now) = engaged_1024();
    assert_eq!(periods(&mut s, &mut now, P_512, 1024), None);
    // Four times nominal faults when the window closes, and says so in ms.
    let (mut s, mut now) = engaged_1024();
    assert_eq!(
        periods(&mut s, &mut now, P_256, 200),
        Some(SafetyFault::Timing {
            mean_ms: 3.90625,
            nominal_ms: 0.9765625,
            factor: 2.0
        })
    );
    // A window closes as soon as it holds 0.25 s: 128 periods of 2^-9 s close one, so a
    // 0.25 s stall right after is judged alone.
    let (mut s, mut now) = engaged_1024();
    assert_eq!(periods(&mut s, &mut now, P_512, 128), None);
    assert_eq!(
        periods(&mut s, &mut now, Duration::from_millis(250), 1),
        Some(SafetyFault::Timing {
            mean_ms: 250.0,
            nominal_ms: 0.9765625,
            factor: 2.0
        })
    );
}

#[test]
fn the_engage_ramp_ends_on_the_tick_that_reaches_its_length() {
    // At 8 Hz (0.125 s periods, exact) a 0.25 s ramp is two ticks: the second engages.
    let config = SafetyConfig {
        engage_ramp_s: 0.25,
        watchdog_ms: 500.0,
        ..SafetyConfig::default()
    };
    let mut s = Supervisor::new(config, 8.0, 3.3).unwrap();
    let period = Duration::from_millis(125);
    let mut now = Duration::ZERO;
    let mut step = |s: &mut Supervisor| {
        now += period;
        let mut i = input(now, Vector::zeros());
        i.period = period;
        s.step(&i)
    };
    for _ in 0..3 {
        step(&mut s);
    }
    assert_eq!(s.engage_state(), Engage::Ramping(0.0));
    assert!(!step(&mut s).engaged_now);
    assert_eq!(s.engage_state(), Engage::Ramping(0.125));
    assert!(step(&mut s).engaged_now, "0.25 s reached: engaged");
}

#[test]
fn shaping_boundaries_pass_exact_values_through() {
    let config = SafetyConfig {
        max_force_rate_n_per_s: 500.0, // 0.5 N per 1 ms tick
        engage_threshold_n: 0.25,
        engage_ticks: 3,
        engage_ramp_s: 0.5,
        ..SafetyConfig::default()
    };
    // A request exactly at the engage threshold is not "small": engage waits.
    let mut s = Supervisor::new(config, 1000.0, 3.3).unwrap();
    let mut now = Duration::ZERO;
    for _ in 0..10 {
        now += T;
        s.step(&input(now, Vector::new(0.25, 0.0, 0.0)));
    }
    assert_eq!(s.engage_state(), Engage::WaitingForLowForce(0));
    while s.engage_state() != Engage::Engaged {
        now += T;
        s.step(&input(now, Vector::zeros()));
    }
    // A step exactly at the impulse limit passes whole; a larger one is cut to it.
    now += T;
    assert_eq!(
        s.step(&input(now, Vector::new(0.5, 0.0, 0.0))).force,
        Vector::new(0.5, 0.0, 0.0)
    );
    now += T;
    assert_eq!(
        s.step(&input(now, Vector::new(1.5, 0.0, 0.0))).force,
        Vector::new(1.0, 0.0, 0.0)
    );
    // A request exactly at the force limit passes whole.
    let (mut s, now) = engaged(
        SafetyConfig {
            max_force_rate_n_per_s: 1e5,
            ..SafetyConfig::default()
        },
        None,
    );
    let at = Vector::new(0.0, 3.3, 0.0);
    assert_eq!(s.step(&input(now + T, at)).force, at);
}

#[test]
fn derating_starts_only_once_the_mean_force_exceeds_the_continuous_rating() {
    // Rating 1 N, window 0.5 s. A steady 1 N request never derates (the mean approaches
    // 1 N from below); a steady 2 N request derates to exactly 1 N once the mean passes it.
    let config = SafetyConfig {
        max_force_rate_n_per_s: 1e5,
        continuous_window_s: 0.5,
        ..SafetyConfig::default()
    };
    let run = |request: f64| {
        let mut s = Supervisor::new(config, 1000.0, 3.3)
            .unwrap()
            .with_device_limits(1.0, cube(1.0));
        let mut now = Duration::ZERO;
        while s.engage_state() != Engage::Engaged {
            now += T;
            s.step(&input(now, Vector::zeros()));
        }
        (0..3000)
            .map(|_| {
                now += T;
                s.step(&input(now, Vector::new(request, 0.0, 0.0))).force.x
            })
            .collect::<Vec<f64>>()
    };
    assert!(
        run(1.0).iter().all(|f| *f == 1.0),
        "1 N at a 1 N rating is never derated"
    );
    let two = run(2.0);
    let first = two.iter().position(|f| *f < 2.0).expect("derates");
    assert!(
        first > 100,
        "not before the mean passes the rating (tick {first})"
    );
    assert!(two[..first].iter().all(|f| *f == 2.0));
    assert_eq!(two[first], 1.0, "derated to exactly the rating");
}

#[test]
fn the_impulse_limit_scales_with_the_measured_period() {
    // 500 N/s: 0.5 N in a 1 ms tick, 1 N in a 2 ms one; the first tick (no period yet)
    // uses the nominal period.
    let config = SafetyConfig {
        max_force_rate_n_per_s: 500.0,
        ..SafetyConfig::default()
    };
    let (mut s, mut now) = engaged(config, None);
    now += Duration::from_millis(2);
    let mut i = input(now, Vector::new(3.0, 0.0, 0.0));
    i.period = Duration::from_millis(2);
    assert_eq!(s.step(&i).force, Vector::new(1.0, 0.0, 0.0));
    let mut fresh = Supervisor::new(
        SafetyConfig {
            engage_ticks: 1,
            engage_ramp_s: 0.0,
            ..config
        },
        1000.0,
        3.3,
    )
    .unwrap();
    let mut first = input(Duration::from_millis(1), Vector::zeros());
    first.period = Duration::ZERO;
    fresh.step(&first);
    first.now += T;
    first.requested = Vector::new(3.0, 0.0, 0.0);
    first.period = T;
    assert_eq!(fresh.step(&first).force, Vector::new(0.5, 0.0, 0.0));
}

#[test]
fn above_device_ratings_applies_the_configured_limit_and_lifts_the_continuous_cap() {
    let config = SafetyConfig {
        max_force_n: 5.0,
        max_force_rate_n_per_s: 1e5,
        ..SafetyConfig::default()
    };
    let workspace = Workspace {
        min: Point::new(-1.0, -1.0, -1.0),
        max: Point::new(1.0, 1.0, 1.0),
    };
    let rated = Supervisor::new(config, 1000.0, 3.3)
        .unwrap()
        .with_device_limits(0.9, workspace);
    let raised = rated.clone().above_device_ratings();
    assert_eq!((rated.force_limit(), rated.continuous_limit()), (3.3, 0.9));
    assert_eq!(raised.force_limit(), 5.0);
    assert!(raised.continuous_limit().is_infinite());
    // Held at 4.5 N for 5 s: the rated supervisor falls to its continuous 0.9 N, the
    // raised one keeps 4.5 N; both stay under the configured 5 N.
    for (mut s, expect) in [(rated, 0.9), (raised, 4.5)] {
        let mut now = Duration::ZERO;
        let mut last = 0.0;
        for _ in 0..5000 {
            now += T;
            let requested = if s.engage_state() == Engage::Engaged {
                Vector::new(4.5, 0.0, 0.0)
            } else {
                Vector::zeros()
            };
            last = s.step(&input(now, requested)).force.norm();
        }
        assert!((last - expect).abs() < 1e-9, "{last} vs {expect}");
    }
}
