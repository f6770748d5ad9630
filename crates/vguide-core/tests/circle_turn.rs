//! A circle's window search turns from the last projection's angle instead of taking
//! `atan2` of the new point: checked against `atan2` itself, one turn and many laps.

use vguide_core::path::Locator;
use vguide_core::prelude::*;

const RADIUS: f64 = 0.05;

fn circle() -> Path {
    Circle::new(Point::origin(), RADIUS, Vector::z())
        .unwrap()
        .into()
}

/// A point at angle `theta` about the circle's centre, off it radially and along `z`.
fn at_angle(theta: f64, rho: f64, z: f64) -> Point {
    Point::new(rho * theta.cos(), rho * theta.sin(), z)
}

/// From the projection at angle 0 (`s = 0`, so the answer's `s` is the step alone), each
/// turn's `s` is `r·atan2(y, x)` of the query point to 4 ulps, up to the largest turn the
/// series takes (a sine of 1/128), either way, on and off the circle. The series' last
/// term, `5t⁷/112`, is 45 ulps of the step at the largest turn: without it this fails.
#[test]
fn a_turn_from_the_last_angle_is_the_radius_times_atan2() {
    let path = circle();
    let start = path.nearest(&Point::new(0.06, 0.0, 0.0));
    assert_eq!(start.s, 0.0);
    assert!(matches!(start.locator, Locator::Angle { .. }));
    let largest = (1.0f64 / 128.0).asin();
    for k in -64..=64 {
        let theta = largest * k as f64 / 64.0;
        for (rho, z) in [(RADIUS, 0.0), (0.04, 0.003), (0.07, -0.01)] {
            let x = at_angle(theta, rho, z);
            let p = path.nearest_in_window(&x, 0.0, 0.02, start.locator);
            let expected = RADIUS * x.y.atan2(x.x);
            let ulps = (p.s - expected).abs() / (f64::EPSILON * expected.abs().max(1e-300));
            assert!(
                ulps <= 4.0 || p.s == expected,
                "turn {theta}: s {} against r atan2 {expected} ({ulps:.1} ulps)",
                p.s
            );
            assert!((p.distance - (x - p.point).norm()).abs() == 0.0);
            assert!(!p.at_window_edge);
        }
    }
}

/// Turns the series does not take (a sine past 1/128, or a step past the window), no
/// angle to turn from, or one held at another `s`: the range search, bit for bit.
#[test]
fn turns_past_the_series_are_the_range_search() {
    let path = circle();
    let start = path.nearest(&Point::new(0.05, 0.0, 0.0));
    let stale = Locator::Angle {
        s: 0.001,
        cos: 1.0,
        sin: 0.0,
    };
    for theta in [0.0079, -0.0079, 0.1, -0.3, 0.39, 0.45, -0.5] {
        let x = at_angle(theta, 0.055, 0.002);
        let (lo, hi) = path.tracking_window(0.0, 0.02);
        let range = path.nearest_in_range(&x, lo, hi);
        for near in [start.locator, Locator::None, stale] {
            assert_eq!(
                path.nearest_in_window(&x, 0.0, 0.02, near),
                range,
                "{theta}"
            );
        }
    }
    // A window narrower than the step, for turns the series would take too: the turn is
    // refused, and the range search finds the window's edge.
    for theta in [0.005, -0.002, 0.0079, 0.1, -0.3] {
        let x = at_angle(theta, 0.055, 0.002);
        let narrow = path.nearest_in_window(&x, 0.0, 1e-5, start.locator);
        assert_eq!(narrow, path.nearest_in_range(&x, -1e-5, 1e-5), "{theta}");
        assert!(narrow.at_window_edge);
    }
}

/// A turn of nearly half a circle has as small a sine as a small turn, but its cosine is
/// negative: the series must not take it, and the range search answers, bit for bit.
/// From starting angles all round, and from those near the axes where a wrong cosine
/// (its product or sum changed) would still come out positive.
#[test]
fn a_turn_of_nearly_half_a_circle_is_the_range_search() {
    let path = circle();
    let quarter = std::f64::consts::FRAC_PI_2;
    let spread = [0.3, 1.0, 1.7, 2.5, 3.3, 4.1, 5.0, 5.9];
    let near_axes = [-0.001, 0.0027, quarter - 0.001, quarter + 0.0027];
    for a in spread.into_iter().chain(near_axes) {
        let start = path.nearest(&at_angle(a, RADIUS, 0.0));
        for eps in [0.003, -0.003] {
            let x = at_angle(a + std::f64::consts::PI - eps, 0.055, 0.002);
            let (lo, hi) = path.tracking_window(start.s, 0.02);
            let range = path.nearest_in_range(&x, lo, hi);
            let turned = path.nearest_in_window(&x, start.s, 0.02, start.locator);
            assert_eq!(turned, range, "from {a}, a turn of pi - {eps}");
            assert!(turned.at_window_edge, "from {a}, a turn of pi - {eps}");
        }
    }
}

/// A tracker following a tool round the circle for 30 laps at 0.1 m/s and 1 kHz, wobbling
/// off it radially and along the normal, keeps `s` within 1e-13 m of `r·atan2` of the
/// tool's direction at every tick: the turns' rounding does not build up.
#[test]
fn thirty_laps_of_turns_keep_s_on_atan2() {
    let path = circle();
    let mut tracker = Tracker::new(TrackingConfig::default()).unwrap();
    let length = path.length();
    let ticks = (30.0 * length / 1e-4) as usize;
    let mut worst: f64 = 0.0;
    for k in 0..ticks {
        let theta = k as f64 * 1e-4 / RADIUS;
        let wobble = (k as f64 * 0.013).sin();
        let x = at_angle(theta, RADIUS + 0.004 * wobble, 0.002 * wobble);
        let s = tracker.update(&path, &x).s;
        let truth = (RADIUS * x.y.atan2(x.x)).rem_euclid(length);
        let d = (s - truth).abs();
        worst = worst.max(d.min(length - d));
    }
    assert_eq!(tracker.reacquisitions(), 0);
    assert!(worst <= 1e-13, "s strayed {worst:e} m from r atan2");
    assert!(tracker.s().unwrap() > 0.0);
}
