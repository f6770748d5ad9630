//! Speed profiles `v(s) ≥ 0` over a path's arclength.

use std::f64::consts::TAU;

use crate::error::{CoreError, CoreResult, finite, non_negative, positive};
use crate::turn::turned_by_small;

/// A desired speed as a function of arclength, m/s. Never negative.
///
/// ```
/// use vguide_core::speed::SpeedProfile;
/// let v = SpeedProfile::sinusoid(0.05, 0.02, 1.0, 0.0, 0.3).unwrap();
/// assert!((v.at(0.0) - 0.07).abs() < 1e-12);
/// assert!((v.at(0.15) - 0.03).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub enum SpeedProfile {
    /// The same speed everywhere.
    Constant {
        /// Speed, m/s.
        speed: f64,
    },
    /// `v₀ + v₁·cos(2π·n·s/L + φ)`; on a circle with `n = 1` this is `v₀ + v₁ cos θ`.
    Sinusoid {
        /// Mean speed `v₀`, m/s.
        mean: f64,
        /// Amplitude `v₁`, m/s (`|v₁| ≤ v₀`).
        amplitude: f64,
        /// Cycles `n` over the path's length.
        cycles: f64,
        /// Phase `φ`, rad.
        phase: f64,
        /// The path length `L` the cycles are spread over, m.
        length: f64,
    },
    /// Linear interpolation in a table of `(s, v)`; held constant outside it.
    Table {
        /// Strictly increasing arclengths, m.
        s: Vec<f64>,
        /// Speeds at those arclengths, m/s.
        v: Vec<f64>,
    },
}

/// Where a run of nearby speed lookups stands ([`SpeedProfile::at_from`]): a table's entry
/// to search from, and a sinusoid's anchor, an argument with its cosine and sine, to turn
/// from. Any cursor gives the right speed; a cursor from nearby queries, quickly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedCursor {
    entry: usize,
    anchor: Anchor,
}

impl Default for SpeedCursor {
    /// No entry, no anchor.
    fn default() -> Self {
        Self {
            entry: usize::MAX,
            anchor: Anchor {
                arg: f64::NAN,
                cos: 1.0,
                sin: 0.0,
            },
        }
    }
}

/// An argument and its cosine and sine.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Anchor {
    arg: f64,
    cos: f64,
    sin: f64,
}

impl Anchor {
    /// `cos(arg)`: turned from the anchor while `arg` is within [`MAX_SERIES_TURN_RAD`](crate::turn::MAX_SERIES_TURN_RAD) of
    /// its own, else taken afresh and anchored there. The anchor holds the cosine and sine
    /// of its own argument, so a turn from it is right whoever made it; a NaN turn takes
    /// the cosine.
    fn cos_of(&mut self, arg: f64) -> f64 {
        match turned_by_small((self.cos, self.sin), arg - self.arg) {
            Some((cos, _)) => cos,
            None => {
                let (sin, cos) = arg.sin_cos();
                *self = Self { arg, cos, sin };
                cos
            }
        }
    }
}

/// A [`SpeedProfile::Sinusoid`] of one cycle over a circle, taken from the cosine and
/// sine of the angle `θ = s / r` that a circle's projection carries
/// ([`Locator::Angle`](crate::path::Locator::Angle)) instead of a cosine of its own:
/// `max(0, v₀ + v₁ (cos θ cos φ − sin θ sin φ))`, [`SpeedProfile::at`] to a few ulps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CircleSinusoid {
    mean: f64,
    amplitude: f64,
    cos_phase: f64,
    sin_phase: f64,
}

impl CircleSinusoid {
    /// `profile` on a circle of length `circle_length_m`, when it is a sinusoid of one
    /// cycle over exactly that length (its argument `2π s / L + φ` is then `θ + φ`).
    pub fn on_circle(profile: &SpeedProfile, circle_length_m: f64) -> Option<Self> {
        match *profile {
            SpeedProfile::Sinusoid {
                mean,
                amplitude,
                cycles,
                phase,
                length,
            } if cycles == 1.0 && length == circle_length_m => Some(Self {
                mean,
                amplitude,
                cos_phase: phase.cos(),
                sin_phase: phase.sin(),
            }),
            _ => None,
        }
    }

    /// The speed where the angle's cosine and sine are `(cos, sin)`, m/s.
    #[inline]
    pub fn at_angle(&self, cos: f64, sin: f64) -> f64 {
        (self.mean + self.amplitude * (cos * self.cos_phase - sin * self.sin_phase)).max(0.0)
    }
}

impl SpeedProfile {
    /// Length over duration on a path of `length_m` (the mean moving speed), m/s: the time
    /// to travel the path at this profile, by the midpoint rule on 1000 pieces, with speeds
    /// below 0.1 mm/s taken as 0.1 mm/s.
    pub fn mean_moving_speed(&self, length_m: f64) -> f64 {
        let n = 1000;
        let h = length_m / n as f64;
        let time: f64 = (0..n)
            .map(|i| h / self.at((i as f64 + 0.5) * h).max(1e-4))
            .sum();
        length_m / time
    }

    /// The largest desired speed anywhere, m/s.
    pub fn max_speed(&self) -> f64 {
        match self {
            Self::Constant { speed } => *speed,
            Self::Sinusoid {
                mean, amplitude, ..
            } => mean + amplitude.abs(),
            Self::Table { v, .. } => v.iter().copied().fold(0.0, f64::max),
        }
    }

    /// The profile of a path scaled by `k` (see [`Registration`](crate::registration)):
    /// arclengths and speeds both scale, so the motion keeps its timing.
    pub fn scaled(&self, k: f64) -> Self {
        match self {
            Self::Constant { speed } => Self::Constant { speed: speed * k },
            Self::Sinusoid {
                mean,
                amplitude,
                cycles,
                phase,
                length,
            } => Self::Sinusoid {
                mean: mean * k,
                amplitude: amplitude * k,
                cycles: *cycles,
                phase: *phase,
                length: length * k,
            },
            Self::Table { s, v } => Self::Table {
                s: s.iter().map(|x| x * k).collect(),
                v: v.iter().map(|x| x * k).collect(),
            },
        }
    }

    /// A constant speed (`>= 0`).
    pub fn constant(speed: f64) -> CoreResult<Self> {
        Ok(Self::Constant {
            speed: non_negative("speed", speed)?,
        })
    }

    /// A sinusoid over a path of length `length`; rejects profiles that would go negative.
    pub fn sinusoid(
        mean: f64,
        amplitude: f64,
        cycles: f64,
        phase: f64,
        length: f64,
    ) -> CoreResult<Self> {
        non_negative("mean", mean)?;
        finite("amplitude", amplitude)?;
        finite("cycles", cycles)?;
        finite("phase", phase)?;
        positive("length", length)?;
        if amplitude.abs() > mean {
            return Err(CoreError::OutOfRange {
                name: "amplitude",
                value: amplitude,
                range: "|amplitude| <= mean, so that the speed is never negative",
            });
        }
        Ok(Self::Sinusoid {
            mean,
            amplitude,
            cycles,
            phase,
            length,
        })
    }

    /// A piecewise-linear table; `s` strictly increasing, all values finite, `v >= 0`.
    pub fn table(s: Vec<f64>, v: Vec<f64>) -> CoreResult<Self> {
        if s.len() != v.len() || s.is_empty() {
            return Err(CoreError::InvalidSpeedProfile {
                reason: format!(
                    "table needs equal, non-zero numbers of s and v values (got {} and {})",
                    s.len(),
                    v.len()
                ),
            });
        }
        for (i, (&si, &vi)) in s.iter().zip(&v).enumerate() {
            if !si.is_finite() {
                return Err(CoreError::InvalidSpeedProfile {
                    reason: format!("s[{i}] = {si}: must be finite"),
                });
            }
            if !(vi.is_finite() && vi >= 0.0) {
                return Err(CoreError::InvalidSpeedProfile {
                    reason: format!("v[{i}] = {vi}: must be finite and >= 0"),
                });
            }
            if i > 0 && si <= s[i - 1] {
                return Err(CoreError::InvalidSpeedProfile {
                    reason: format!(
                        "s[{i}] = {si}: must be greater than s[{}] = {}",
                        i - 1,
                        s[i - 1]
                    ),
                });
            }
        }
        Ok(Self::Table { s, v })
    }

    /// The desired speed at arclength `s`, m/s.
    pub fn at(&self, s: f64) -> f64 {
        let mut hint = usize::MAX;
        self.at_hinted(s, &mut hint)
    }

    /// [`SpeedProfile::at`] for a run of nearby queries (a trial's progress, tick by
    /// tick): a table is searched from the cursor's entry, and a sinusoid's cosine turns
    /// from the cursor's anchor ([`crate::turn`]) while its argument `2π n s / L + φ` is
    /// within [`MAX_SERIES_TURN_RAD`](crate::turn::MAX_SERIES_TURN_RAD) of the anchor's, and is taken afresh (and anchored)
    /// otherwise. The same speed as `at` to a few ulps of the argument (bit for bit for a
    /// table or a constant), whatever cursor is given.
    pub fn at_from(&self, s: f64, cursor: &mut SpeedCursor) -> f64 {
        let SpeedCursor { entry, anchor } = cursor;
        self.at_with(s, entry, |arg| anchor.cos_of(arg))
    }

    /// [`SpeedProfile::at`], with a recorded table searched from entry `*hint` (any value
    /// gives the same speed; `usize::MAX` starts where an evenly sampled table would hold
    /// `s`). `*hint` is left at the entry found, for the next query nearby.
    #[inline]
    pub fn at_hinted(&self, s: f64, hint: &mut usize) -> f64 {
        self.at_with(s, hint, f64::cos)
    }

    /// [`SpeedProfile::at_hinted`] with `cos` for a sinusoid's cosine. Each caller's
    /// `cos` makes a copy of its own, which inlines where it is called.
    #[inline]
    fn at_with(&self, s: f64, hint: &mut usize, cos: impl FnOnce(f64) -> f64) -> f64 {
        match self {
            Self::Constant { speed } => *speed,
            Self::Sinusoid {
                mean,
                amplitude,
                cycles,
                phase,
                length,
            } => (mean + amplitude * cos(TAU * cycles * s / length + phase)).max(0.0),
            Self::Table { s: ss, v } => {
                // Recorded profiles are sampled nearly evenly: without a hint, start where
                // `s` would be.
                let guess = if *hint == usize::MAX {
                    crate::lookup::even_guess(ss, s)
                } else {
                    *hint
                };
                let i = crate::lookup::partition_from(ss, guess, s);
                *hint = i.saturating_sub(1);
                if i == 0 {
                    v[0]
                } else if i == ss.len() {
                    v[v.len() - 1]
                } else {
                    let u = (s - ss[i - 1]) / (ss[i] - ss[i - 1]);
                    v[i - 1] + u * (v[i] - v[i - 1])
                }
            }
        }
    }
}
