//! Laps of a closed path: an arclength's place in its lap, and the whole number of laps
//! between two arclengths, bit for bit what `f64::rem_euclid` and `f64::round` give but
//! without their library calls in the usual cases of a servo tick.
//!
//! On a target without SSE4.1 (Rust's default x86-64), `round` is a software routine and
//! `rem_euclid` calls `fmod`: together about 100 instructions a tick on a closed path.
//!
//! ```
//! use vguide_core::lap;
//! assert_eq!(lap::rem_euclid(2.5, 1.0), 0.5);
//! assert_eq!(lap::rem_euclid(-0.25, 1.0), 0.75);
//! assert_eq!(lap::round(-0.5), -1.0);
//! ```

/// Laps handled without `fmod`: `|s| < 2^FAST_LAPS_LOG2 · length`.
const FAST_LAPS_LOG2: i32 = 6;

/// Exactly `s.rem_euclid(length)`, for `length > 0`.
///
/// In `[length, 2·length)` that is `s − length`, exact (Sterbenz). For `|s| < 64·length`
/// it subtracts `2^j·length` for `j = 5, …, 0` wherever it fits.
/// Each subtraction is exact (Sterbenz: `2^j·L ≤ x < 2^(j+1)·L`), so the result is the
/// exact remainder, which is what `fmod` returns. Anything else (NaN, infinities, far
/// laps) goes to `rem_euclid` itself.
#[inline]
pub fn rem_euclid(s: f64, length: f64) -> f64 {
    if (0.0..length).contains(&s) {
        return s;
    }
    // The second lap (where a closed trial's progress spends one lap in each): the one
    // subtraction `reduce` would make there, `2^0·L`, without its five comparisons first.
    if (length..2.0 * length).contains(&s) {
        return s - length;
    }
    rem_euclid_beyond(s, length)
}

/// [`rem_euclid`] outside the first two laps, out of line: the two checks above stay small
/// enough to inline wherever a tick wraps an arclength.
#[inline(never)]
fn rem_euclid_beyond(s: f64, length: f64) -> f64 {
    // The third and fourth laps (a circle trial's third): `reduce`'s two subtractions
    // there, `2^1·L` and then `2^0·L` where it fits, without its four comparisons first.
    if (2.0 * length..4.0 * length).contains(&s) {
        let r = s - 2.0 * length;
        return if r >= length { r - length } else { r };
    }
    let far = length * f64::from(1u32 << FAST_LAPS_LOG2);
    let magnitude = s.abs();
    // NaN and infinities fail this too.
    if magnitude.partial_cmp(&far) != Some(std::cmp::Ordering::Less) {
        return s.rem_euclid(length);
    }
    let r = reduce(magnitude, length).copysign(s);
    // `rem_euclid`'s own step for a negative remainder, with its rounding.
    if r < 0.0 { r + length } else { r }
}

/// `x mod length` for `0 ≤ x < 64·length`, exactly.
#[inline]
fn reduce(mut x: f64, length: f64) -> f64 {
    for j in (0..FAST_LAPS_LOG2).rev() {
        let lap = length * f64::from(1u32 << j);
        if x >= lap {
            x -= lap;
        }
    }
    x
}

/// Exactly `q.round()` (half away from zero), without a library call for `|q| < 1.5`.
#[inline]
pub fn round(q: f64) -> f64 {
    let magnitude = q.abs();
    if magnitude < 0.5 {
        0.0f64.copysign(q)
    } else if magnitude < 1.5 {
        1.0f64.copysign(q)
    } else {
        q.round()
    }
}

/// A step `ds` along a closed path of `length > 0`, less the whole laps nearest it (the
/// same as `ds − length · round(ds / length)`, bit for bit): the step across the seam
/// between two wrapped arclengths.
///
/// A step under a quarter lap has no lap in it (`ds / length` rounds to zero), so it is
/// returned without the division: a servo tick's step, except at the seam.
///
/// ```
/// use vguide_core::lap;
/// assert_eq!(lap::unwrap_step(0.01, 1.0), 0.01);
/// assert_eq!(lap::unwrap_step(-0.98, 1.0), 1.0 - 0.98);
/// assert_eq!(lap::unwrap_step(0.4, 1.0), 0.4);
/// ```
#[inline]
pub fn unwrap_step(ds: f64, length: f64) -> f64 {
    if ds.abs() < 0.25 * length {
        ds
    } else {
        ds - length * round(ds / length)
    }
}
