//! The one range checker of every vguide crate: a [`Range`] says what a value may be, and
//! [`check`] returns the value or a [`RangeError`] naming the parameter, option or key, the
//! value and the range in words. Each crate turns a `RangeError` into its own error type;
//! none writes its own comparison.

use std::fmt;

/// What a value may be. Every range excludes NaN and infinities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// Any finite number.
    Finite,
    /// Finite and `> 0`.
    Positive,
    /// Finite and `>= 0`.
    NonNegative,
    /// In `(0, 1]`.
    UnitInterval,
    /// In `[lo, hi]`.
    Closed(f64, f64),
    /// Finite and `> x`.
    Above(f64),
    /// Finite and `>= x`.
    AtLeast(f64),
}

impl Range {
    /// True when `value` is in the range.
    pub fn contains(&self, value: f64) -> bool {
        value.is_finite()
            && match *self {
                Range::Finite => true,
                Range::Positive => value > 0.0,
                Range::NonNegative => value >= 0.0,
                Range::UnitInterval => value > 0.0 && value <= 1.0,
                Range::Closed(lo, hi) => (lo..=hi).contains(&value),
                Range::Above(x) => value > x,
                Range::AtLeast(x) => value >= x,
            }
    }

    /// The range in words, as error messages give it.
    pub fn words(&self) -> String {
        match *self {
            Range::Closed(lo, hi) => format!("in [{}, {}]", number(lo), number(hi)),
            Range::Above(x) => format!("> {}", number(x)),
            Range::AtLeast(x) => format!(">= {}", number(x)),
            fixed => fixed.fixed_words().unwrap_or_default().to_string(),
        }
    }

    /// The words of a range without bounds of its own.
    pub(crate) fn fixed_words(&self) -> Option<&'static str> {
        match self {
            Range::Finite => Some("finite"),
            Range::Positive => Some("finite and > 0"),
            Range::NonNegative => Some("finite and >= 0"),
            Range::UnitInterval => Some("in (0, 1]"),
            Range::Closed(..) | Range::Above(_) | Range::AtLeast(_) => None,
        }
    }
}

/// A number as error messages print it: plainly between 1e-4 and 1e7, in exponent form
/// outside (so 1e308 is `1e308`, not 309 digits).
///
/// ```
/// use vguide_core::range::number;
/// assert_eq!(number(0.25), "0.25");
/// assert_eq!(number(1e308), "1e308");
/// assert_eq!(number(1e-9), "1e-9");
/// ```
pub fn number(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || !a.is_finite() || (1e-4..1e7).contains(&a) {
        v.to_string()
    } else {
        format!("{v:e}")
    }
}

/// A value outside its range.
#[derive(Debug, Clone, PartialEq)]
pub struct RangeError {
    /// The parameter, option or key (`k_tau`, `--rate`, `fixture.k_tau`).
    pub name: String,
    /// The value given.
    pub value: f64,
    /// The valid range in words.
    pub range: String,
}

impl fmt::Display for RangeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} = {}: must be {}",
            self.name,
            number(self.value),
            self.range
        )
    }
}

impl std::error::Error for RangeError {}

/// `value` if it lies in `range`; otherwise an error naming `name`. Allocates only on error.
///
/// ```
/// use vguide_core::range::{Range, check};
/// assert_eq!(check("k_tau", 0.25, Range::UnitInterval), Ok(0.25));
/// let e = check("fixture.k_tau", 1.5, Range::UnitInterval).unwrap_err();
/// assert_eq!(e.to_string(), "fixture.k_tau = 1.5: must be in (0, 1]");
/// ```
pub fn check(name: &str, value: f64, range: Range) -> Result<f64, RangeError> {
    if range.contains(value) {
        Ok(value)
    } else {
        Err(RangeError {
            name: name.to_string(),
            value,
            range: range.words(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_hold_their_bounds_and_refuse_non_finite_values() {
        for r in [
            Range::Finite,
            Range::Positive,
            Range::NonNegative,
            Range::UnitInterval,
            Range::Closed(-1.0, 1.0),
        ] {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                assert!(!r.contains(bad), "{r:?} {bad}");
            }
        }
        assert!(Range::Positive.contains(1e-300) && !Range::Positive.contains(0.0));
        assert!(Range::NonNegative.contains(0.0) && !Range::NonNegative.contains(-1e-300));
        assert!(Range::UnitInterval.contains(1.0) && !Range::UnitInterval.contains(0.0));
        assert!(
            Range::Closed(100.0, 1e4).contains(100.0)
                && !Range::Closed(100.0, 1e4).contains(1e4 + 1.0)
        );
        let e = check("--rate", 5e4, Range::Closed(100.0, 1e4)).unwrap_err();
        assert_eq!(e.to_string(), "--rate = 50000: must be in [100, 10000]");
    }
}
