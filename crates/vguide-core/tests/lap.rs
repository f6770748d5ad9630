//! `lap::rem_euclid` and `lap::round` agree bit for bit with the standard library's, on
//! random values, on values a few ulps either side of whole laps and halves, and on the
//! special values.

use proptest::prelude::*;
use vguide_core::lap;

fn same_bits(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// The next float above finite `x` (`f64::next_up` is newer than the MSRV).
fn next_up(x: f64) -> f64 {
    if x == 0.0 {
        f64::from_bits(1)
    } else if x > 0.0 {
        f64::from_bits(x.to_bits() + 1)
    } else {
        f64::from_bits(x.to_bits() - 1)
    }
}

/// `x` moved by `ulps` units in the last place.
fn nudge(x: f64, ulps: i64) -> f64 {
    let mut y = x;
    for _ in 0..ulps.unsigned_abs() {
        y = if ulps > 0 { next_up(y) } else { -next_up(-y) };
    }
    y
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(20_000))]

    #[test]
    fn rem_euclid_matches_std_anywhere(length in 1e-6f64..1e3, laps in -80.0f64..80.0) {
        let s = laps * length;
        prop_assert!(same_bits(lap::rem_euclid(s, length), s.rem_euclid(length)),
            "s = {s:e}, length = {length:e}");
    }

    #[test]
    fn rem_euclid_matches_std_in_the_second_lap(length in 1e-6f64..1e3, laps in 1.0f64..2.0) {
        let s = laps * length;
        prop_assert!(same_bits(lap::rem_euclid(s, length), s.rem_euclid(length)),
            "s = {s:e}, length = {length:e}");
    }

    #[test]
    fn rem_euclid_matches_std_in_the_third_and_fourth_laps(
        length in 1e-6f64..1e3,
        laps in 2.0f64..4.0,
        edge in 2i32..=4,
        ulps in -3i64..=3,
    ) {
        // Random, and a few ulps either side of `2L`, `3L` and `4L` (where the fast path
        // starts, subtracts once more, and ends).
        for s in [laps * length, nudge(f64::from(edge) * length, ulps)] {
            prop_assert!(same_bits(lap::rem_euclid(s, length), s.rem_euclid(length)),
                "s = {s:e}, length = {length:e}");
        }
    }

    #[test]
    fn rem_euclid_matches_std_at_whole_laps(
        length in 1e-6f64..1e3,
        k in -70i32..70,
        ulps in -4i64..=4,
    ) {
        let s = nudge(f64::from(k) * length, ulps);
        prop_assert!(same_bits(lap::rem_euclid(s, length), s.rem_euclid(length)),
            "s = {s:e}, length = {length:e}");
    }

    #[test]
    fn round_matches_std(q in -4.0f64..4.0) {
        prop_assert!(same_bits(lap::round(q), q.round()), "q = {q:e}");
    }

    #[test]
    fn round_matches_std_at_halves(k in -6i32..6, ulps in -4i64..=4) {
        let q = nudge(f64::from(k) + 0.5, ulps);
        prop_assert!(same_bits(lap::round(q), q.round()), "q = {q:e}");
    }
}

#[test]
fn special_values_match_std() {
    let length = 0.314_159;
    for s in [
        0.0,
        -0.0,
        f64::MIN_POSITIVE,
        -f64::MIN_POSITIVE,
        -1e-300,
        length,
        -length,
        64.0 * length,
        -64.0 * length,
        1e300,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
    ] {
        assert!(
            same_bits(lap::rem_euclid(s, length), s.rem_euclid(length)),
            "s = {s:e}"
        );
        assert!(same_bits(lap::round(s), s.round()), "q = {s:e}");
    }
}
