//! The global search a tracker runs every tick while the tool is far from the guide, and
//! what it remembers between ticks (`GlobalMemo`): the same answer as a fresh search on
//! every call, searches skipped on most ticks of a slow drift, a bound that is never
//! trusted past rounding (the tool moving straight at the path), another polyline's memo
//! ignored; and the tracker's re-acquisition, which rests on it, taken on exactly the
//! `reacquire_ticks`-th tick in a row that the global answer is the better.

use proptest::prelude::*;
use vguide_core::path::GlobalMemo;
use vguide_core::prelude::*;

/// A U of 1 mm segments: 0.1 m along +x, 0.08 m up, 0.1 m back along −x (s = 0.28 m).
fn hairpin_u() -> Polyline {
    let leg = |from: Point, to: Point, n: usize| {
        (0..n).map(move |i| from + (to - from) * (i as f64 / n as f64))
    };
    let (a, b, c, d) = (
        Point::new(0.0, 0.0, 0.0),
        Point::new(0.1, 0.0, 0.0),
        Point::new(0.1, 0.08, 0.0),
        Point::new(0.0, 0.08, 0.0),
    );
    let vertices = leg(a, b, 100)
        .chain(leg(b, c, 80))
        .chain(leg(c, d, 100))
        .chain(std::iter::once(d))
        .collect();
    Polyline::new(vertices, false).unwrap()
}

/// A closed wavy loop of 2000 vertices, 10 cm across ([`vguide_testkit::guides::wavy_loop`]).
fn wavy_loop() -> Polyline {
    vguide_testkit::guides::wavy_loop(2000)
}

/// The answer without any memo.
fn fresh(path: &Path, x: &Point, than: f64) -> Option<Projection> {
    let p = path.nearest(x);
    (p.distance < than).then_some(p)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Along a random walk that starts up to 10 cm off the guide, with thresholds around
    /// half the distance (the tracker's), the remembering search gives the fresh answer
    /// bit for bit on every call.
    #[test]
    fn the_remembered_answer_is_the_fresh_search(
        closed in any::<bool>(),
        start in prop::array::uniform3(-0.1f64..0.1),
        steps in prop::collection::vec(prop::array::uniform3(-0.002f64..0.002), 50..200),
        share in 0.3f64..1.2,
    ) {
        let path: Path = if closed { wavy_loop() } else { hairpin_u() }.into();
        let mut memo = GlobalMemo::default();
        let mut x = Point::from(start);
        for step in steps {
            x += Vector::from(step);
            let than = share * path.nearest(&x).distance;
            prop_assert_eq!(path.nearest_if_nearer(&x, than, &mut memo), fresh(&path, &x, than));
        }
    }
}

/// A tool drifting at about 0.1 m/s, 1 to 7 cm off the guide, asked each tick whether
/// the guide is nearer than half its distance (as the tracker asks): at least 90% of the
/// ticks answer from the memo, and every answer is the fresh search's.
#[test]
fn a_slow_drift_far_off_skips_most_searches() {
    for guide in [hairpin_u(), wavy_loop()] {
        let path: Path = guide.into();
        let mut memo = GlobalMemo::default();
        let (mut skipped, ticks) = (0, 1000);
        for k in 0..ticks {
            let x = Point::new(
                1e-4 * k as f64,
                -0.06 - 0.01 * (k as f64 / 300.0).sin(),
                0.001,
            );
            let than = 0.5 * path.nearest(&x).distance;
            let before = memo.searched_at();
            assert_eq!(
                path.nearest_if_nearer(&x, than, &mut memo),
                fresh(&path, &x, than)
            );
            if before.is_some() && memo.searched_at() == before {
                skipped += 1;
            }
        }
        assert!(skipped >= ticks * 9 / 10, "{skipped} of {ticks} skipped");
    }
}

/// Moving straight at the guide, the distance falls exactly as fast as the bound allows:
/// a threshold one ulp above the new distance must still find the guide, one a
/// micrometre below it is answered from the memo.
#[test]
fn the_bound_is_tight_moving_straight_at_the_path_and_never_trusted_past_rounding() {
    let path: Path = hairpin_u().into();
    let far = Point::new(0.05, -0.04, 0.0);
    let mut made = GlobalMemo::default();
    assert_eq!(path.nearest_if_nearer(&far, 0.01, &mut made), None);
    assert_eq!(made.searched_at(), Some(far));
    let nearer = Point::new(0.05, -0.03, 0.0);
    let d = path.nearest(&nearer).distance;
    assert!((d - 0.03).abs() < 1e-15, "{d}");

    let mut memo = made;
    let above = f64::from_bits(d.to_bits() + 1);
    let found = path.nearest_if_nearer(&nearer, above, &mut memo);
    assert_eq!(found, fresh(&path, &nearer, above));
    assert!(found.is_some());
    assert_eq!(memo.searched_at(), Some(nearer), "searched again");

    let mut memo = made;
    assert_eq!(path.nearest_if_nearer(&nearer, d - 1e-6, &mut memo), None);
    assert_eq!(memo.searched_at(), Some(far), "answered from the memo");
}

/// A memo proving one guide 4 cm away says nothing about another 5 mm from the same
/// point.
#[test]
fn another_polylines_memo_is_searched_past() {
    let near_guide: Path = hairpin_u().into();
    let far_guide: Path = wavy_loop().into();
    let x = Point::new(0.05, 0.075, 0.0);
    let mut memo = GlobalMemo::default();
    assert_eq!(far_guide.nearest_if_nearer(&x, 0.01, &mut memo), None);
    assert!(far_guide.nearest(&x).distance > 0.03);
    let found = near_guide.nearest_if_nearer(&x, 0.02, &mut memo);
    assert_eq!(found, fresh(&near_guide, &x, 0.02));
    assert!(found.is_some());
}

/// A tool on the U's lower leg jumps 7.5 cm up, to 5 mm below the upper leg (and creeps
/// off the plane): the window's nearest point is beyond the re-acquisition distance
/// (3 cm), but not at the window's edge. The tracker
/// holds its `s` for 19 ticks and takes the upper leg (s = 0.23 m) on the 20th; a tick
/// far from both legs on the way resets the count.
#[test]
fn reacquisition_comes_on_the_reacquire_ticks_th_tick_in_a_row() {
    let path: Path = hairpin_u().into();
    let config = TrackingConfig::default();
    assert_eq!(config.reacquire_ticks, 20);
    let mut tracker = Tracker::new(config).unwrap();
    let on_lower = Point::new(0.05, 0.001, 0.0);
    let s_lower = tracker.update(&path, &on_lower).s;
    assert!((s_lower - 0.05).abs() < 1e-12, "{s_lower}");
    let below_upper = |k: usize| Point::new(0.05, 0.075, 1e-5 * k as f64);
    let far_off = Point::new(0.05, -0.05, 0.0);
    // 10 ticks near the upper leg, then one far from both: no jump, and the count restarts.
    let held = |s: f64| (s - 0.05).abs() < 1e-12;
    for k in 0..10 {
        assert!(held(tracker.update(&path, &below_upper(k)).s), "tick {k}");
    }
    assert!(held(tracker.update(&path, &far_off).s));
    for k in 0..19 {
        assert!(held(tracker.update(&path, &below_upper(k)).s), "tick {k}");
        assert_eq!(tracker.reacquisitions(), 0);
    }
    let taken = tracker.update(&path, &below_upper(19));
    assert!((taken.s - 0.23).abs() < 1e-12, "{}", taken.s);
    assert_eq!(tracker.reacquisitions(), 1);
}
