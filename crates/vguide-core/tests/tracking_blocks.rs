//! The windowed nearest point by blocks and by slopes against the scan of every segment
//! they replace, on a 1e5-vertex closed guide and a tight open zigzag along random
//! trajectories that the tracker follows, and at any point near a hairpin: the same point
//! to 1e-12 m, and the brute-force nearest point of the window wherever that is unique.
//! And how the slopes go: deciding almost every window on a smooth guide from a few
//! projections, handing every one over to the blocks where rounding swamps a segment.

use std::sync::LazyLock;

use proptest::prelude::*;
use vguide_core::prelude::*;

/// The bench's guide: a wavy closed loop of 1e5 vertices (3.3 µm segments,
/// [`vguide_testkit::guides::wavy_loop`]).
static WAVY: LazyLock<Polyline> = LazyLock::new(|| vguide_testkit::guides::wavy_loop(100_000));

/// An open zigzag of 2e4 vertices ([`vguide_testkit::guides::zigzag`]).
static ZIGZAG: LazyLock<Polyline> = LazyLock::new(vguide_testkit::guides::zigzag);

/// Brute force over the window: samples every quarter segment; `Some((s, d))` when the
/// nearest sample is unique (every sample within 1e-7 m of it lies within three samples).
fn brute(path: &Polyline, x: &Point, lo: f64, hi: f64) -> Option<(f64, f64)> {
    let step = path.length() / path.segment_count() as f64 / 4.0;
    let n = ((hi - lo) / step).ceil() as usize;
    let samples: Vec<(f64, f64)> = (0..=n)
        .map(|k| {
            let s = (lo + k as f64 * step).min(hi);
            (s, (x - path.point(s)).norm())
        })
        .collect();
    let (s_best, d_best) = samples.iter().copied().min_by(|a, b| a.1.total_cmp(&b.1))?;
    let unique = samples
        .iter()
        .filter(|(_, d)| *d <= d_best + 1e-7)
        .all(|(s, _)| (s - s_best).abs() <= 3.0 * step);
    unique.then_some((s_best, d_best))
}

/// An open hairpin in 5 µm segments ([`vguide_testkit::guides::hairpin`]).
static HAIRPIN: LazyLock<Polyline> = LazyLock::new(vguide_testkit::guides::hairpin);

/// The windowed searches at `x` over `[lo, hi]` against the scan.
fn agree(path: &Polyline, x: &Point, lo: f64, hi: f64) -> Result<(), TestCaseError> {
    let scan = path.nearest_in_range_by_scan(x, lo, hi);
    for (name, p) in [
        ("blocks", path.nearest_in_range_by_blocks(x, lo, hi)),
        ("slopes", path.nearest_in_range_by_slopes(x, lo, hi)),
    ] {
        prop_assert!(
            (p.s - scan.s).abs() <= 1e-12,
            "{name}: s {} against {}",
            p.s,
            scan.s
        );
        prop_assert!((p.distance - scan.distance).abs() <= 1e-15, "{name}");
        prop_assert_eq!(p.at_window_edge, scan.at_window_edge, "{}", name);
    }
    Ok(())
}

fn follow(path: &Polyline, start: f64, offset: [f64; 3], speed: f64, wobble: f64, ticks: usize) {
    let curve: Path = path.clone().into();
    let mut tracker = Tracker::new(TrackingConfig::default()).unwrap();
    let step = path.length() / path.segment_count() as f64;
    let mut s = start;
    for k in 0..ticks {
        s += speed * 1e-3 * (1.0 + wobble * (k as f64 * 0.37).sin());
        let x = path.point(s) + Vector::new(offset[0], offset[1], offset[2]);
        if let Some(prev) = tracker.s() {
            let (lo, hi) = curve.tracking_window(prev, tracker.config().window_m);
            let scan = path.nearest_in_range_by_scan(&x, lo, hi);
            let blocks = path.nearest_in_range_by_blocks(&x, lo, hi);
            let fast = path.nearest_in_range_by_slopes(&x, lo, hi);
            for (name, p) in [("blocks", blocks), ("slopes", fast)] {
                assert!(
                    (p.s - scan.s).abs() <= 1e-12,
                    "tick {k}: {name} s {} against the scan's {}",
                    p.s,
                    scan.s
                );
                assert!(
                    (p.distance - scan.distance).abs() <= 1e-15,
                    "tick {k}: {name}"
                );
                assert!((p.point - scan.point).norm() <= 1e-12, "tick {k}: {name}");
                assert_eq!(p.at_window_edge, scan.at_window_edge, "tick {k}: {name}");
            }
            if k % 7 == 0 {
                if let Some((s_b, d_b)) = brute(path, &x, lo, hi) {
                    assert!(
                        fast.distance <= d_b + 1e-12,
                        "tick {k}: farther than brute force"
                    );
                    assert!(
                        (fast.s - s_b).abs() <= 2.0 * step,
                        "tick {k}: s {} vs brute {s_b}",
                        fast.s
                    );
                }
            }
        }
        tracker.update(&curve, &x);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn blocks_and_slopes_find_the_scans_point_on_a_1e5_vertex_guide(
        start in 0.0f64..0.33,
        dx in -0.002f64..0.002, dy in -0.002f64..0.002, dz in -0.002f64..0.002,
        speed in -0.3f64..0.3,
        wobble in 0.0f64..0.9,
    ) {
        follow(&WAVY, start, [dx, dy, dz], speed, wobble, 150);
    }

    #[test]
    fn blocks_and_slopes_find_the_scans_point_anywhere_near_a_hairpin(
        centre in 0.0f64..0.0022,
        x in 0.0008f64..0.0012, y in -0.0001f64..0.0002, z in -0.00005f64..0.00005,
    ) {
        let step = HAIRPIN.length() / HAIRPIN.segment_count() as f64;
        let (lo, hi) = (centre - 32.0 * step, centre + 32.0 * step);
        agree(&HAIRPIN, &Point::new(x, y, z), lo, hi)?;
    }

    #[test]
    fn blocks_and_slopes_find_the_scans_point_over_windows_up_to_three_laps(
        sides in 3usize..12,
        centre in -0.05f64..0.05, half_width in 0.0f64..0.05,
        x in -0.02f64..0.02, y in -0.02f64..0.02, z in -0.005f64..0.005,
    ) {
        // A closed polygon of 1 cm radius (perimeter 5–6 cm), so a window can lap it.
        let vertices = (0..sides)
            .map(|k| {
                let th = std::f64::consts::TAU * k as f64 / sides as f64;
                Point::new(0.01 * th.cos(), 0.01 * th.sin(), 0.0)
            })
            .collect();
        let polygon = Polyline::new(vertices, true).unwrap();
        agree(&polygon, &Point::new(x, y, z), centre - half_width, centre + half_width)?;
    }

    #[test]
    fn blocks_and_slopes_find_the_scans_point_on_a_tight_zigzag(
        start in 0.0f64..0.09,
        dy in -0.004f64..0.004, dz in -0.003f64..0.003,
        speed in -0.2f64..0.2,
        wobble in 0.0f64..0.9,
    ) {
        follow(&ZIGZAG, start, [0.0, dy, dz], speed, wobble, 150);
    }
}

/// Points up to 3 mm off the 1e5-vertex guide in every direction: the slopes decide at
/// least 99% of windows themselves (no answer by blocks), from at most four projections
/// and with at most three blocks tested segment by segment, and agree with the scan.
#[test]
fn on_a_smooth_guide_the_slopes_decide_from_a_few_projections() {
    let path = &*WAVY;
    let step = path.length() / path.segment_count() as f64;
    let (mut decided, mut projected_most, mut tested_most, trials) = (0, 0, 0, 2000);
    for k in 0..trials {
        let s = path.length() * k as f64 / trials as f64;
        let a = k as f64 * 0.7;
        let x = path.point(s) + Vector::new(a.cos(), a.sin(), (1.3 * a).sin()) * 0.003;
        let (lo, hi) = (s - 32.0 * step, s + 32.0 * step);
        if let Some((n, tested)) = path.slopes_projections(&x, lo, hi) {
            decided += 1;
            projected_most = projected_most.max(n);
            tested_most = tested_most.max(tested);
        }
        let scan = path.nearest_in_range_by_scan(&x, lo, hi);
        let fast = path.nearest_in_range_by_slopes(&x, lo, hi);
        assert!((fast.s - scan.s).abs() <= 1e-12, "query {k}");
    }
    assert!(
        decided >= trials * 99 / 100,
        "{decided} of {trials} decided"
    );
    assert!(projected_most <= 4, "{projected_most} segments projected");
    // The rest of the ±32-segment window (8 or 9 blocks) is passed over a block at a time.
    assert!(
        tested_most <= 24,
        "{tested_most} segments tested one by one"
    );
}

/// Windows across the closed guide's seam (their segments run on from the last to the
/// first): the slopes decide them as they do elsewhere, from a few projections with a few
/// segments tested one by one, and find the scan's point.
#[test]
fn across_the_seam_the_slopes_decide_from_a_few_projections() {
    let path = &*WAVY;
    let step = path.length() / path.segment_count() as f64;
    let trials = 400;
    for k in 0..trials {
        // Window centres from 40 segments before the seam to 40 after it, some windows
        // starting before `s = 0` and some ending past `s = L`.
        let centre = (k as f64 / trials as f64 - 0.5) * 80.0 * step;
        let lap = path.length() * (k % 3) as f64;
        let a = k as f64 * 0.7;
        let ahead = (k % 61) as f64 - 30.0;
        let x = path.point(centre + ahead * step)
            + Vector::new(a.cos(), a.sin(), (1.3 * a).sin()) * 0.001;
        let (lo, hi) = (lap + centre - 32.0 * step, lap + centre + 32.0 * step);
        let (n, tested) = path
            .slopes_projections(&x, lo, hi)
            .unwrap_or_else(|| panic!("query {k}: the slopes did not decide"));
        assert!(
            n <= 4 && tested <= 24,
            "query {k}: {n} projected, {tested} tested"
        );
        let scan = path.nearest_in_range_by_scan(&x, lo, hi);
        let fast = path.nearest_in_range_by_slopes(&x, lo, hi);
        assert!(
            (fast.s - scan.s).abs() <= 1e-12,
            "query {k}: {} against {}",
            fast.s,
            scan.s
        );
        assert!((fast.point - scan.point).norm() <= 1e-12, "query {k}");
    }
}

/// The same guide a kilometre from the origin: a segment's length squared is below the
/// rounding of a squared distance there, so the slopes hand every window over to the
/// blocks, and the answer is still the scan's.
#[test]
fn far_from_the_origin_the_slopes_hand_over_to_the_blocks() {
    let shift = Vector::new(1e3, 0.0, 0.0);
    let far = Polyline::new(WAVY.vertices().iter().map(|v| v + shift).collect(), true).unwrap();
    let step = far.length() / far.segment_count() as f64;
    for k in 0..200 {
        let s = far.length() * k as f64 / 200.0;
        // 2 mm off, square to the tangent: the nearest point is in mid-window.
        let normal = far.tangent(s).cross(&Vector::z()).normalize();
        let x = far.point(s) + normal * 0.002;
        let (lo, hi) = (s - 32.0 * step, s + 32.0 * step);
        assert_eq!(far.slopes_projections(&x, lo, hi), None, "query {k}");
        let scan = far.nearest_in_range_by_scan(&x, lo, hi);
        let fast = far.nearest_in_range_by_slopes(&x, lo, hi);
        assert!((fast.s - scan.s).abs() <= 1e-9, "query {k}");
    }
}

/// A sharp U-turn filling one block (leg 1 along `(1, ε)`, leg 2 back along `(−1, ε)`,
/// four 2.5 mm segments each), a straight run of 15 segments along −x from its end, and a
/// short stub along +y; in `reversed` order the stub and the run come first (the distance
/// from a point above the turn rises along the stub, so the falling segments at the
/// window's start stop there) and the turn fills the last block.
fn u_turn_in_one_block(reversed: bool) -> Polyline {
    let (leg, eps, h) = (0.01, 0.1, 0.0025);
    let mut vertices: Vec<Point> = (0..=4)
        .map(|k| Point::new(k as f64 * h, eps * k as f64 * h, 0.0))
        .collect();
    vertices
        .extend((1..=4).map(|k| Point::new(leg - k as f64 * h, eps * (leg + k as f64 * h), 0.0)));
    vertices.extend((1..=15).map(|k| Point::new(-(k as f64) * h, 2.0 * eps * leg, 0.0)));
    vertices.push(Point::new(-15.0 * h, 2.0 * eps * leg + 0.5 * h, 0.0));
    if reversed {
        vertices.reverse();
    }
    Polyline::new(vertices, false).unwrap()
}

/// The nearest point of the whole polyline, by projecting onto every segment in closed
/// form: `(s, distance)`.
fn nearest_by_every_segment(path: &Polyline, x: &Point) -> (f64, f64) {
    let v = path.vertices();
    let mut s0 = 0.0;
    let mut best = (0.0, f64::INFINITY);
    for w in v.windows(2) {
        let d = w[1] - w[0];
        let t = ((x - w[0]).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
        let distance = (x - (w[0] + d * t)).norm();
        if distance < best.1 {
            best = (s0 + t * d.norm(), distance);
        }
        s0 += d.norm();
    }
    best
}

/// Seen from high above the turn, its block lies wholly beyond `x` along the block's mean
/// direction, yet the nearest point is inside it, on the second leg: only the spread of the
/// block's directions stops the one test per block from passing the block over. The slopes
/// must still decide, and find the point a projection onto every segment finds.
#[test]
fn a_sharp_turn_inside_one_block_is_not_passed_over() {
    for reversed in [false, true] {
        let path = u_turn_in_one_block(reversed);
        assert_eq!(path.segment_count(), 24);
        for (k, (dx, height)) in [(-0.001, 0.03), (0.0, 0.05), (0.001, 0.08), (0.0005, 0.04)]
            .into_iter()
            .enumerate()
        {
            let x = Point::new(0.01 + dx, height, 0.0);
            let (s, distance) = nearest_by_every_segment(&path, &x);
            // Inside the turn's block, on its second leg (or first, reversed).
            let turn = if reversed {
                path.length() - 0.02..path.length() - 0.01
            } else {
                0.01..0.02
            };
            assert!(turn.contains(&s), "case {k}: nearest at s = {s}");
            let (lo, hi) = (0.0, path.length());
            assert!(
                path.slopes_projections(&x, lo, hi).is_some(),
                "case {k} (reversed: {reversed}): the slopes did not decide"
            );
            let p = path.nearest_in_range_by_slopes(&x, lo, hi);
            assert!((p.s - s).abs() <= 1e-12, "case {k}: s {} against {s}", p.s);
            assert!((p.distance - distance).abs() <= 1e-15, "case {k}");
        }
    }
}
