//! Path geometry: arclength parametrisation, tangent continuity, nearest points against
//! brute force, windowed against global, rejection of degenerate input.

use nalgebra::Unit;
use proptest::prelude::*;
use vguide_core::path::Locator;
use vguide_core::prelude::*;

/// Nearest point by dense sampling: an independent, slow reference.
fn brute_nearest(path: &Path, x: &Point, samples: usize) -> f64 {
    let l = path.length();
    (0..=samples)
        .map(|i| (path.point(l * i as f64 / samples as f64) - x).norm())
        .fold(f64::INFINITY, f64::min)
}

fn shapes() -> Vec<Path> {
    let zig: Vec<Point> = (0..40)
        .map(|i| {
            let t = i as f64 * 0.1;
            Point::new(t * 0.03, 0.02 * t.sin(), 0.01 * (2.0 * t).cos())
        })
        .collect();
    vec![
        LineSegment::new(Point::new(0.01, 0.0, 0.0), Point::new(0.1, 0.05, -0.02))
            .unwrap()
            .into(),
        Circle::new(Point::new(0.0, 0.01, 0.0), 0.05, Vector::new(0.3, 0.2, 1.0))
            .unwrap()
            .into(),
        Helix::new(Point::origin(), Vector::z(), 0.03, 0.02, 2.5)
            .unwrap()
            .into(),
        Polyline::new(zig.clone(), false).unwrap().into(),
        Polyline::new(zig[..20].to_vec(), true).unwrap().into(),
    ]
}

/// `window` with its `s` (and its locator's) replaced by `range`'s where `path` is a
/// circle and they differ by rounding only: by at most 1e-15 m (18 ulps of its length).
fn forget_rounding(path: &Path, window: Projection, range: &Projection) -> Projection {
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-15;
    match (path, window.locator, range.locator) {
        (Path::Circle(_), Locator::Angle { s, cos, sin }, Locator::Angle { s: s_range, .. })
            if close(window.s, range.s) && close(s, s_range) =>
        {
            Projection {
                s: range.s,
                locator: Locator::Angle {
                    s: s_range,
                    cos,
                    sin,
                },
                ..window
            }
        }
        _ => window,
    }
}

#[test]
fn parametrisation_is_by_arclength_and_tangent_is_its_derivative() {
    for path in shapes() {
        let l = path.length();
        let n = 4000;
        let h = l / n as f64;
        let mut total = 0.0;
        for i in 0..n {
            let (a, b) = (path.point(h * i as f64), path.point(h * (i + 1) as f64));
            total += (b - a).norm();
            // Central difference of P(s) against the tangent (skipping polyline vertices,
            // where P is only C0: the tangent there is interpolated by design).
            if !matches!(path, Path::Polyline(_)) {
                let s = h * (i as f64 + 0.5);
                let d = (path.point(s + 1e-7) - path.point(s - 1e-7)) / 2e-7;
                assert!(
                    (d - path.tangent(s).into_inner()).norm() < 1e-5,
                    "{path:?} at s = {s}"
                );
            }
        }
        if let Path::Polyline(poly) = &path {
            // Chords cut a polyline's corners; sum the edges instead.
            let v = poly.vertices();
            let closing = if path.is_closed() {
                (v[0] - v[v.len() - 1]).norm()
            } else {
                0.0
            };
            total = v.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<f64>() + closing;
        }
        assert!(
            (total - l).abs() < 1e-6 * l.max(1.0),
            "{path:?}: chord sum {total} vs length {l}"
        );
    }
}

#[test]
fn tangent_is_unit_and_continuous() {
    for path in shapes() {
        let l = path.length();
        let n = 20_000;
        let mut prev = path.tangent(0.0);
        for i in 1..=n {
            let t = path.tangent(l * i as f64 / n as f64);
            assert!((t.norm() - 1.0).abs() < 1e-12);
            // Step 5e-5 of the length: a jump would be a vertex discontinuity.
            assert!(
                (t.into_inner() - prev.into_inner()).norm() < 0.05,
                "{path:?} jumps at i = {i}"
            );
            prev = t;
        }
    }
}

#[test]
fn closed_paths_wrap() {
    let c = Circle::new(Point::origin(), 0.05, Vector::z()).unwrap();
    let l = c.length();
    assert!((c.point(0.3 * l) - c.point(1.3 * l)).norm() < 1e-12);
    assert!((c.point(-0.2 * l) - c.point(0.8 * l)).norm() < 1e-12);
    assert!((c.wrap(-1e-18) - 0.0).abs() < l);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn nearest_is_no_farther_than_any_sample(
        which in 0usize..5,
        x in -0.1f64..0.15, y in -0.1f64..0.1, z in -0.05f64..0.08,
    ) {
        let path = &shapes()[which];
        let q = Point::new(x, y, z);
        let p = path.nearest(&q);
        let brute = brute_nearest(path, &q, 20_000);
        prop_assert!(p.distance <= brute + 1e-9, "{:?}: {} > brute {}", path, p.distance, brute);
        // And it is a real point of the path at the reported arclength.
        prop_assert!((path.point(p.s) - p.point).norm() < 1e-9);
        prop_assert!(((q - p.point).norm() - p.distance).abs() < 1e-12);
    }

    /// The shortcuts a tick takes are exact: the tangent at a tracked projection (found
    /// from the segment its search learnt) and the point and tangent found with one lookup
    /// are bit for bit what `tangent(s)` and `point(s)` give. On a circle the projection's
    /// tangent is taken from the direction of its own point, and agrees with `tangent(s)`
    /// to the rounding of the angle.
    #[test]
    fn tangent_at_a_projection_and_point_and_tangent_are_exactly_the_lookups(
        which in 0usize..5,
        start in 0.0f64..1.0,
        step in prop::array::uniform3(-0.004f64..0.004),
        offset in prop::array::uniform3(-0.01f64..0.01),
    ) {
        let path = &shapes()[which];
        let mut tracker = Tracker::new(TrackingConfig::default()).unwrap();
        let s0 = start * path.length();
        let mut x = path.point(s0) + Vector::from(offset);
        let same = |a: Unit<Vector>, b: Unit<Vector>| match path {
            // `tangent(s)` takes the angle back from `s / r`, itself rounded: a few ulps
            // of 2π (8.9e-16 each) apart.
            Path::Circle(_) => (a.into_inner() - b.into_inner()).norm() <= 1e-14,
            _ => a == b,
        };
        for _ in 0..60 {
            let p = tracker.update(path, &x);
            let (at, looked_up) = (path.tangent_at(&p), path.tangent(p.s));
            prop_assert!(same(at, looked_up), "{:?} at s = {}: {:?} against {:?}", path, p.s, at, looked_up);
            let global = path.nearest(&x);
            prop_assert!(same(path.tangent_at(&global), path.tangent(global.s)));
            let (point, tangent) = path.point_and_tangent(p.s + step[0]);
            prop_assert_eq!(point, path.point(p.s + step[0]));
            prop_assert_eq!(tangent, path.tangent(p.s + step[0]));
            x += Vector::from(step);
        }
    }

    /// A lookup from an anchor is the plain lookup: bit for bit, with no anchor, off a
    /// circle; on a circle the same point and tangent to 8 ulps of the angle `s / r` (which
    /// the plain lookup rounds too, so the bound grows with `s`), turning from an anchor
    /// it keeps while the turn is small and renews past it. The
    /// walk's steps (up to 4 mm, and now and then a jump of up to a lap) take the turn
    /// across the whole range the series serves.
    #[test]
    fn point_and_tangent_from_an_anchor_is_the_lookup(
        which in 0usize..5,
        start in 0.0f64..1.0,
        steps in prop::collection::vec(-0.004f64..0.004, 200),
        jumps in prop::collection::vec(0.0f64..1.0, 200),
    ) {
        let path = &shapes()[which];
        let mut s = start * path.length();
        let mut anchor = Locator::None;
        let mut renewed = 0;
        for (step, jump) in steps.iter().zip(&jumps) {
            s += if *jump > 0.97 { jump * path.length() } else { *step };
            let (point, tangent) = path.point_and_tangent(s);
            let (from, tangent_from, next) = path.point_and_tangent_from(s, anchor);
            match path {
                Path::Circle(c) => {
                    let angle_ulps = 8.0 * f64::EPSILON * (1.0 + (s / c.radius()).abs());
                    prop_assert!((from - point).norm() <= c.radius() * angle_ulps, "s = {s}: {from:?} against {point:?}");
                    prop_assert!((tangent_from.into_inner() - tangent.into_inner()).norm() <= angle_ulps);
                    if next != anchor {
                        renewed += 1;
                        // A new anchor is taken where asked, at the exact angle.
                        let anchored_here = matches!(next, Locator::Angle { s: at, .. } if at == s);
                        prop_assert!(anchored_here, "{:?} for s = {}", next, s);
                    }
                }
                _ => {
                    prop_assert_eq!(from, point);
                    prop_assert_eq!(tangent_from, tangent);
                    prop_assert_eq!(next, Locator::None);
                }
            }
            anchor = next;
        }
        if let Path::Circle(_) = path {
            // 200 steps of at most 4 mm on a 5 cm circle: most answers turn from an
            // anchor (a turn of 1/16 rad is 3.1 mm there).
            prop_assert!(renewed < 120, "{renewed} anchors renewed in 200 lookups");
        }
    }

    /// The tracker's window search starts its lookups at the last projection's locator;
    /// whatever that locator says (right, stale or none), the answer is bit for bit the
    /// search of `tracking_window` by `nearest_in_range`, but on a circle, which turns
    /// from the locator's angle: there `s` may differ by rounding (1e-15 m).
    #[test]
    fn window_search_from_any_locator_is_the_range_search(
        which in 0usize..5,
        start in 0.0f64..1.0,
        step in prop::array::uniform3(-0.004f64..0.004),
        offset in prop::array::uniform3(-0.01f64..0.01),
        stale in 0usize..1_000_000,
    ) {
        let path = &shapes()[which];
        let w = TrackingConfig::default().window_m;
        let mut s = start * path.length();
        let mut x = path.point(s) + Vector::from(offset);
        let mut last = path.nearest(&x);
        for k in 0..60 {
            let (lo, hi) = path.tracking_window(s, w);
            let range = path.nearest_in_range(&x, lo, hi);
            let stale = Locator::Segment(stale.wrapping_mul(k + 1) % 2048);
            for near in [last.locator, Locator::None, stale] {
                let window = path.nearest_in_window(&x, s, w, near);
                prop_assert_eq!(forget_rounding(path, window, &range), range, "{:?}", near);
            }
            last = range;
            s = path.wrap(range.s);
            x += Vector::from(step);
        }
    }

    /// The field's desired speed on a circle with a sinusoid of one cycle round it, taken
    /// from the projection's angle, is the profile's speed at the projection's `s` to
    /// rounding (1e-14 of the largest speed); with any other number of cycles, or on any
    /// other path, it is that speed bit for bit.
    #[test]
    fn a_fields_speed_from_a_circles_angle_is_the_profiles(
        which in 0usize..5,
        mean in 0.02f64..0.1,
        depth in 0.0f64..1.0,
        phase in -4.0f64..4.0,
        cycles in prop::sample::select(vec![1.0, 2.0, 0.5]),
        start in 0.0f64..1.0,
        step in prop::array::uniform3(-0.004f64..0.004),
        offset in prop::array::uniform3(-0.01f64..0.01),
    ) {
        let path = shapes()[which].clone();
        let amplitude = depth * mean;
        let profile = SpeedProfile::sinusoid(mean, amplitude, cycles, phase, path.length()).unwrap();
        let field = GuidanceField::new(path.clone(), profile.clone(), 10.0, 0.0).unwrap();
        let mut tracker = Tracker::new(TrackingConfig::default()).unwrap();
        let mut x = path.point(start * path.length()) + Vector::from(offset);
        for _ in 0..60 {
            let p = tracker.update(&path, &x);
            let sample = field.evaluate(&x, &p);
            let (speed, expected) = (sample.desired_speed, profile.at(p.s) * sample.push_factor);
            if matches!(path, Path::Circle(_)) && cycles == 1.0 {
                prop_assert!((speed - expected).abs() <= 1e-14 * (mean + amplitude), "s = {}: {} against {}", p.s, speed, expected);
            } else {
                prop_assert_eq!(speed.to_bits(), expected.to_bits());
            }
            x += Vector::from(step);
        }
    }

    /// On a closed path a tracking window around `s` plus whole laps is the window around
    /// `s`, moved by those laps (to rounding): on a polyline, where the segment bound
    /// `MAX_WINDOW_SEGMENTS` sets an end, the lap `s` lies in must be found first.
    #[test]
    fn a_closed_paths_tracking_window_moves_with_whole_laps(
        which in 0usize..3,
        at in 0.0f64..1.0,
        laps in -2i32..4,
        half_width in 1e-4f64..0.05,
    ) {
        // A circle, the small closed polygon, and a loop of 2000 vertices whose ±32
        // segments (5 mm) are narrower than most half widths.
        let dense: Path = Polyline::new(
            (0..2000)
                .map(|i| {
                    let th = std::f64::consts::TAU * i as f64 / 2000.0;
                    Point::new(0.05 * th.cos(), 0.05 * th.sin(), 0.005 * (3.0 * th).sin())
                })
                .collect(),
            true,
        )
        .unwrap()
        .into();
        let path = &[shapes()[1].clone(), shapes()[4].clone(), dense][which];
        let l = path.length();
        let s = at * l;
        let (lo, hi) = path.tracking_window(s, half_width);
        let shift = f64::from(laps) * l;
        let (lo_lapped, hi_lapped) = path.tracking_window(s + shift, half_width);
        prop_assert!((lo_lapped - shift - lo).abs() <= 1e-12, "{} against {}", lo_lapped - shift, lo);
        prop_assert!((hi_lapped - shift - hi).abs() <= 1e-12, "{} against {}", hi_lapped - shift, hi);
    }

    /// `Polyline::segment_at` is the segment whose half-open arclength interval holds `s`
    /// wrapped (closed) or clamped (open) into the path's range, the first holding all
    /// below it and the last all past it, whatever earlier queries left in its hint:
    /// checked against a table summed here from the vertices.
    #[test]
    fn polyline_segment_at_holds_the_wrapped_or_clamped_arclength(
        steps in prop::collection::vec(1e-4f64..0.01, 3..60),
        closed in any::<bool>(),
        queries in prop::collection::vec(-1.5f64..2.5, 1..40),
    ) {
        let vertices: Vec<Point> = steps
            .iter()
            .scan(0.0, |t, d| {
                *t += d;
                Some(Point::new(0.03 * t.cos(), 0.03 * t.sin(), 0.1 * *t))
            })
            .collect();
        let poly = Polyline::new(vertices.clone(), closed).unwrap();
        let n = vertices.len();
        let segments = if closed { n } else { n - 1 };
        let mut c = vec![0.0];
        for i in 0..segments {
            c.push(c[i] + (vertices[(i + 1) % n] - vertices[i]).norm());
        }
        let l = c[segments];
        for q in queries {
            let s = q * l;
            let inside = if closed {
                let w = s.rem_euclid(l);
                if w >= l { 0.0 } else { w }
            } else {
                s.clamp(0.0, l)
            };
            let expected = c.partition_point(|&ci| ci <= inside).saturating_sub(1).min(segments - 1);
            prop_assert_eq!(poly.segment_at(s), expected, "s = {}", s);
        }
    }

    #[test]
    fn window_covering_the_whole_path_agrees_with_global(
        which in 0usize..5,
        x in -0.1f64..0.15, y in -0.1f64..0.1, z in -0.05f64..0.08,
    ) {
        let path = &shapes()[which];
        let q = Point::new(x, y, z);
        let l = path.length();
        let w = path.nearest_in_range(&q, 0.0, l);
        let g = path.nearest(&q);
        prop_assert!((w.distance - g.distance).abs() < 1e-9);
    }

    #[test]
    fn polyline_index_agrees_with_linear_scan(
        seed in 0u64..1000,
        x in -1.0f64..1.0, y in -1.0f64..1.0, z in -1.0f64..1.0,
    ) {
        let n = 500;
        let pts: Vec<Point> = (0..n).map(|i| {
            let t = i as f64 * 0.37 + seed as f64;
            Point::new(t.sin() * 0.8, (1.3 * t).cos() * 0.7, (0.7 * t).sin() * 0.5)
        }).collect();
        // Random-ish curves can repeat points; skip those seeds.
        if let Ok(poly) = Polyline::new(pts.clone(), false) {
            let q = Point::new(x, y, z);
            let scan = pts.windows(2).map(|w| {
                let d = w[1] - w[0];
                let t = ((q - w[0]).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
                (q - (w[0] + d * t)).norm()
            }).fold(f64::INFINITY, f64::min);
            prop_assert!((poly.nearest(&q).distance - scan).abs() < 1e-12);
        }
    }
}

#[test]
fn polyline_rejects_degenerate_input() {
    let a = Point::origin();
    let b = Point::new(0.1, 0.0, 0.0);
    assert!(Polyline::new(vec![a], false).is_err());
    assert!(Polyline::new(vec![a, a], false).is_err());
    let err = Polyline::new(vec![a, b, b, Point::new(0.2, 0.0, 0.0)], false).unwrap_err();
    assert!(err.to_string().contains("vertices 1 and 2"), "{err}");
    assert!(Polyline::new(vec![a, Point::new(f64::NAN, 0.0, 0.0)], false).is_err());
    assert!(
        Polyline::new(vec![a, b], true).is_err(),
        "a closed polyline needs three points"
    );
    assert!(LineSegment::new(a, a).is_err());
    assert!(Circle::new(a, -1.0, Vector::z()).is_err());
    assert!(Circle::new(a, 1.0, Vector::zeros()).is_err());
    assert!(Helix::new(a, Vector::z(), 0.01, 0.01, 0.0).is_err());
}

#[test]
fn end_ramp_brings_desired_speed_to_zero_at_the_end_of_an_open_path() {
    let line = LineSegment::new(Point::origin(), Point::new(1.0, 0.0, 0.0)).unwrap();
    let field =
        GuidanceField::new(line.into(), SpeedProfile::constant(0.2).unwrap(), 0.0, 0.1).unwrap();
    let at = |x: f64| {
        let q = Point::new(x, 0.0, 0.0);
        field.evaluate(&q, &field.path().nearest(&q)).desired_speed
    };
    assert!((at(0.5) - 0.2).abs() < 1e-12);
    assert!((at(0.95) - 0.1).abs() < 1e-12);
    assert_eq!(at(1.0), 0.0);
    assert_eq!(at(1.5), 0.0);
}

#[test]
fn past_the_end_of_an_open_path_the_preferred_direction_points_back_to_the_end() {
    // Moving on past the end must not be the preferred direction (it was, when δ_d kept
    // the end tangent): δ_d points back at the end point, steadily, however far out.
    let line = LineSegment::new(Point::origin(), Point::new(1.0, 0.0, 0.0)).unwrap();
    let k_c = 50.0;
    let field =
        GuidanceField::new(line.into(), SpeedProfile::constant(0.2).unwrap(), k_c, 0.1).unwrap();
    for i in 1..200 {
        // From the end to 10 cm past it, 1 mm off the line.
        let q = Point::new(1.0 + i as f64 * 5e-4, 0.001, 0.0);
        let f = field.evaluate(&q, &field.path().nearest(&q));
        let to_end = (Point::new(1.0, 0.0, 0.0) - q).normalize();
        assert!(
            (f.direction.as_ref() - to_end).norm() < 1e-12,
            "δ_d at {} m past the end: {:?}",
            q.x - 1.0,
            f.direction
        );
        assert_eq!(f.desired_speed, 0.0);
    }
    // Inside the path, at the end ramp, it is still the tangent, steered toward the line.
    let q = Point::new(0.99, 0.001, 0.0);
    let f = field.evaluate(&q, &field.path().nearest(&q));
    assert!(
        f.direction.x > 0.99 && f.direction.y < 0.0,
        "{:?}",
        f.direction
    );
}
