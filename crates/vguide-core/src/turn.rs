//! Small turns of a phasor `(cos θ, sin θ)`: the cosine and sine of a small angle by their
//! series, and a phasor turned by one. A tick's lookups near the last one (the simulated
//! operator's intended point on a circle, a sinusoidal speed along a trial's progress)
//! turn from an anchor so, instead of taking a cosine and sine again (about 90–130
//! instructions each time, against about 30).

/// The largest turn, rad, that [`cos_sin_of_small`] takes.
pub const MAX_SERIES_TURN_RAD: f64 = 1.0 / 16.0;

/// `(cos t, sin t)` for `|t| <= MAX_SERIES_TURN_RAD` by their series to `t⁸` and `t⁹`: the
/// first terms left out, `t¹⁰/10!` and `t¹¹/11!`, are below `3e-19` and `3e-20 |t|`
/// there, far under an ulp.
///
/// ```
/// let (c, s) = vguide_core::turn::cos_sin_of_small(0.05);
/// assert!((c - 0.05f64.cos()).abs() <= f64::EPSILON);
/// assert!((s - 0.05f64.sin()).abs() <= 0.05 * f64::EPSILON);
/// ```
#[inline]
pub fn cos_sin_of_small(t: f64) -> (f64, f64) {
    let t2 = t * t;
    let cos =
        1.0 + t2 * (-1.0 / 2.0 + t2 * (1.0 / 24.0 + t2 * (-1.0 / 720.0 + t2 * (1.0 / 40_320.0))));
    let sin = t
        * (1.0
            + t2 * (-1.0 / 6.0
                + t2 * (1.0 / 120.0 + t2 * (-1.0 / 5_040.0 + t2 * (1.0 / 362_880.0)))));
    (cos, sin)
}

/// The phasor `(cos a, sin a)` turned by the angle whose cosine and sine are
/// `(turn_cos, turn_sin)`: `(cos(a + b), sin(a + b))`, to rounding.
#[inline]
pub fn turned((cos, sin): (f64, f64), (turn_cos, turn_sin): (f64, f64)) -> (f64, f64) {
    (
        cos * turn_cos - sin * turn_sin,
        sin * turn_cos + cos * turn_sin,
    )
}

/// The phasor `(cos, sin)` turned by `turn` rad when the series serves
/// (`|turn| <= MAX_SERIES_TURN_RAD`), `None` otherwise (a NaN turn included): the one test
/// every anchored lookup makes before it turns or takes its angle afresh.
#[inline]
pub fn turned_by_small(phasor: (f64, f64), turn: f64) -> Option<(f64, f64)> {
    (turn.abs() <= MAX_SERIES_TURN_RAD).then(|| turned(phasor, cos_sin_of_small(turn)))
}

#[cfg(test)]
mod tests {
    use super::{MAX_SERIES_TURN_RAD, cos_sin_of_small, turned, turned_by_small};

    #[test]
    fn the_series_is_cos_and_sin_to_an_ulp_across_its_range() {
        for k in -1000..=1000 {
            let t = MAX_SERIES_TURN_RAD * f64::from(k) / 1000.0;
            let (c, s) = cos_sin_of_small(t);
            assert!(
                (c - t.cos()).abs() <= f64::EPSILON,
                "cos {t}: {c} against {}",
                t.cos()
            );
            assert!(
                (s - t.sin()).abs() <= f64::EPSILON * t.abs(),
                "sin {t}: {s} against {}",
                t.sin()
            );
        }
    }

    #[test]
    fn a_small_turn_is_turned_and_a_large_or_nan_one_is_not() {
        let phasor = (0.3f64.cos(), 0.3f64.sin());
        let small = cos_sin_of_small(MAX_SERIES_TURN_RAD);
        assert_eq!(
            turned_by_small(phasor, MAX_SERIES_TURN_RAD),
            Some(turned(phasor, small))
        );
        assert_eq!(turned_by_small(phasor, 1.01 * MAX_SERIES_TURN_RAD), None);
        assert_eq!(turned_by_small(phasor, f64::NAN), None);
    }

    #[test]
    fn a_turn_adds_the_angles() {
        let (a, b): (f64, f64) = (2.1, -0.04);
        let (c, s) = turned((a.cos(), a.sin()), (b.cos(), b.sin()));
        assert!((c - (a + b).cos()).abs() < 4.0 * f64::EPSILON);
        assert!((s - (a + b).sin()).abs() < 4.0 * f64::EPSILON);
    }
}
