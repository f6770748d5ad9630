//! The windowed search that remembers what it proved (`WindowMemo`) against the same
//! search without it, along random trajectories on open guides: the same projection bit
//! for bit on every call, answered from the memo on most ticks of a smooth guide; and a
//! memo made by one polyline is never read by another.

use std::sync::LazyLock;

use proptest::prelude::*;
use vguide_core::path::{Locator, WindowMemo};
use vguide_core::prelude::*;

/// Test 3's kind of guide: two periods of a 30 mm sine over 0.2 m in 0.6 mm segments.
static SLALOM: LazyLock<Polyline> = LazyLock::new(|| {
    let n = 400;
    let vertices = (0..=n)
        .map(|i| {
            let x = 0.2 * i as f64 / n as f64;
            Point::new(x, 0.03 * (x * std::f64::consts::TAU / 0.1).sin(), 0.0)
        })
        .collect();
    Polyline::new(vertices, false).unwrap()
});

/// An open zigzag of 2e4 vertices ([`vguide_testkit::guides::zigzag`]).
static ZIGZAG: LazyLock<Polyline> = LazyLock::new(vguide_testkit::guides::zigzag);

/// An open hairpin in 5 µm segments ([`vguide_testkit::guides::hairpin`]).
static HAIRPIN: LazyLock<Polyline> = LazyLock::new(vguide_testkit::guides::hairpin);

/// Follows `path` from `start` at `speed` m/s, `offset` off it with a tremor of
/// `tremor` m, calling the search with and without the memo at each tick's window (and
/// at each window it slides to); returns the share of calls answered from the memo.
fn follow(path: &Polyline, start: f64, offset: [f64; 3], speed: f64, tremor: f64) -> f64 {
    let curve: Path = path.clone().into();
    let window = TrackingConfig::default().window_m;
    let mut memo = WindowMemo::default();
    let (mut s, mut centre, mut near) = (start, start, Locator::None);
    let (mut calls, mut remembered) = (0, 0);
    for k in 0..1500 {
        s += speed * 1e-3;
        let wobble = tremor * Vector::new((k as f64 * 0.7).sin(), (k as f64 * 1.3).cos(), 0.0);
        let x = path.point(s) + Vector::new(offset[0], offset[1], offset[2]) + wobble;
        for _ in 0..5 {
            let before = memo.made_at();
            let fresh = curve.nearest_in_window(&x, centre, window, near);
            let p = curve.nearest_in_window_remembering(&x, centre, window, near, &mut memo);
            assert_eq!(p, fresh, "tick {k}: from the memo made at {before:?}");
            calls += 1;
            if before.is_some() && memo.made_at() == before && before != Some(x) {
                remembered += 1;
            }
            (centre, near) = (p.s, p.locator);
            if !p.at_window_edge {
                break;
            }
        }
    }
    remembered as f64 / calls as f64
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn the_memo_gives_the_searchs_own_answer_on_a_slalom(
        start in 0.0..0.1f64,
        offset in prop::array::uniform3(-0.008..0.008f64),
        speed in 0.01..0.3f64,
        tremor in 0.0..0.0005f64,
    ) {
        follow(&SLALOM, start, offset, speed, tremor);
    }

    #[test]
    fn the_memo_gives_the_searchs_own_answer_going_back_along_a_slalom(
        start in 0.1..0.2f64,
        offset in prop::array::uniform3(-0.008..0.008f64),
        speed in -0.3..-0.01f64,
        tremor in 0.0..0.0005f64,
    ) {
        follow(&SLALOM, start, offset, speed, tremor);
    }

    #[test]
    fn the_memo_gives_the_searchs_own_answer_round_a_hairpin(
        start in 0.0..0.0015f64,
        offset in prop::array::uniform3(-0.0002..0.0002f64),
        speed in -0.05..0.05f64,
        tremor in 0.0..0.00005f64,
    ) {
        follow(&HAIRPIN, start, offset, speed, tremor);
    }

    #[test]
    fn the_memo_gives_the_searchs_own_answer_on_a_tight_zigzag(
        start in 0.0..0.05f64,
        offset in prop::array::uniform3(-0.004..0.004f64),
        speed in 0.01..0.2f64,
        tremor in 0.0..0.0003f64,
    ) {
        follow(&ZIGZAG, start, offset, speed, tremor);
    }
}

#[test]
fn on_a_smooth_guide_most_ticks_are_answered_from_the_memo() {
    for (offset, speed) in [([0.0, 0.003, 0.002], 0.1), ([0.001, -0.002, 0.0], 0.06)] {
        let share = follow(&SLALOM, 0.02, offset, speed, 0.0002);
        assert!(share > 0.5, "{share} of calls from the memo at {offset:?}");
    }
}

/// A straight guide of 0.1 mm segments, and the same with a 1 mm plateau 5 mm above the
/// line just before its middle.
fn line_and_bumped() -> (Polyline, Polyline) {
    let vertex = |i: usize, bump: bool| {
        let lift = if bump && (475..=485).contains(&i) {
            0.005
        } else {
            0.0
        };
        Point::new(i as f64 * 1e-4, lift, 0.0)
    };
    let line = Polyline::new((0..=1000).map(|i| vertex(i, false)).collect(), false).unwrap();
    let bumped = Polyline::new((0..=1000).map(|i| vertex(i, true)).collect(), false).unwrap();
    (line, bumped)
}

#[test]
fn a_memo_is_read_only_by_the_polyline_that_made_it() {
    let (line, bumped) = line_and_bumped();
    let (line, bumped): (Path, Path) = (line.into(), bumped.into());
    let x = Point::new(0.05, 0.005, 0.0);
    let mut memo = WindowMemo::default();
    let on_line = line.nearest_in_window_remembering(&x, 0.05, 0.02, Locator::None, &mut memo);
    assert!((on_line.distance - 0.005).abs() < 1e-12);
    assert_eq!(memo.made_at(), Some(x));
    // The bump is in what the line's memo covers: read by the bumped guide, the memo would
    // answer the line's 5 mm.
    let s = bumped.nearest(&Point::new(0.05, 0.0, 0.0)).s;
    let fresh = bumped.nearest_in_window(&x, s, 0.02, Locator::None);
    assert!(fresh.distance < 0.0015 + 1e-12, "{}", fresh.distance);
    let p = bumped.nearest_in_window_remembering(&x, s, 0.02, Locator::None, &mut memo);
    assert_eq!(p, fresh);
    // A clone is the same geometry, and reads its original's memo.
    let twin = line.clone();
    let mut kept = WindowMemo::default();
    line.nearest_in_window_remembering(&x, 0.05, 0.02, Locator::None, &mut kept);
    let near_x = x + Vector::new(1e-5, 0.0, 0.0);
    let before = kept.made_at();
    let q = twin.nearest_in_window_remembering(&near_x, 0.05, 0.02, Locator::None, &mut kept);
    assert_eq!(kept.made_at(), before, "the clone searched afresh");
    assert_eq!(
        q,
        twin.nearest_in_window(&near_x, 0.05, 0.02, Locator::None)
    );
}

#[test]
fn a_memo_answers_only_for_the_window_searched() {
    // 5 mm segments, so that a ±20 mm window holds eight of them.
    let vertices = (0..=100).map(|i| Point::new(i as f64 * 0.005, 0.0, 0.0));
    let line: Path = Polyline::new(vertices.collect(), false).unwrap().into();
    let x = Point::new(0.3, 0.002, 0.0);
    let mut memo = WindowMemo::default();
    // x lies beyond this window's end: the distance falls along most of it.
    let ahead = line.nearest_in_window_remembering(&x, 0.28, 0.02, Locator::None, &mut memo);
    assert_eq!(memo.made_at(), Some(x));
    assert!(ahead.at_window_edge && (ahead.s - 0.3).abs() < 1e-12);
    // A window behind the one searched: none of what the memo covers is in it.
    let behind = line.nearest_in_window_remembering(&x, 0.24, 0.02, Locator::None, &mut memo);
    assert_eq!(
        behind,
        line.nearest_in_window(&x, 0.24, 0.02, Locator::None)
    );
    assert!((behind.s - 0.26).abs() < 1e-12, "{}", behind.s);
}
