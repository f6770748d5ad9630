//! `vguide demo synth`: realistic synthetic demonstrations for tests and tutorials.
//!
//! A shape is traversed at a cruise speed with smooth (raised-cosine) starts and stops,
//! holding still at each requested pause. On top: physiological tremor (two sinusoids per
//! axis at random frequencies in 8–12 Hz, `noise` amplitude in all) and sensor noise
//! (Gaussian, `noise / 2` RMS per axis). Sample times jitter by ±10% of the period.

use std::f64::consts::{PI, TAU};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;
use vguide_core::prelude::*;

use crate::error::{DemoError, check_within};

/// The shapes `synth` can draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A straight line of `4 × size` along +x.
    Line,
    /// One lap of a circle of radius `size` in the xy plane.
    Circle,
    /// A figure-eight (lemniscate of Gerono, half-width `2 × size`) whose branches cross
    /// twice, stopped short of its start.
    Figure8,
    /// Two turns of a helix of radius `size` and pitch `size / 2`.
    Helix,
    /// A running stitch: five semicircular arcs of radius `size / 2` in the xz plane,
    /// alternating sides.
    Suture,
}

impl Shape {
    /// Parses a shape name.
    pub fn parse(name: &str) -> Result<Self, DemoError> {
        Ok(match name {
            "line" => Shape::Line,
            "circle" => Shape::Circle,
            "figure8" => Shape::Figure8,
            "helix" => Shape::Helix,
            "suture" => Shape::Suture,
            _ => {
                return Err(DemoError::Option {
                    name: "--shape",
                    value: name.into(),
                    range: "one of line, circle, figure8, helix, suture".into(),
                });
            }
        })
    }

    /// Dense points along the shape.
    fn points(self, size: f64) -> Vec<Point> {
        let n = 20_000;
        let u = |i: usize| i as f64 / n as f64;
        (0..=n)
            .map(|i| match self {
                Shape::Line => Point::new(4.0 * size * u(i), 0.0, 0.0),
                Shape::Circle => {
                    let th = TAU * u(i);
                    Point::new(size * th.cos(), size * th.sin(), 0.0)
                }
                Shape::Figure8 => {
                    let th = (TAU - 0.6) * u(i);
                    let a = 2.0 * size;
                    Point::new(a * th.cos(), a * th.sin() * th.cos(), 0.0)
                }
                Shape::Helix => {
                    let th = 2.0 * TAU * u(i);
                    Point::new(size * th.cos(), size * th.sin(), size / 2.0 * th / TAU)
                }
                Shape::Suture => {
                    let arcs = 5.0;
                    let x = arcs * u(i);
                    let k = x.floor().min(arcs - 1.0);
                    let phi = PI * (x - k);
                    let r = size / 2.0;
                    let side = if (k as i64) % 2 == 0 { 1.0 } else { -1.0 };
                    Point::new(r * (2.0 * k + 1.0 - phi.cos()), 0.0, side * r * phi.sin())
                }
            })
            .collect()
    }
}

/// What to synthesise.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthOptions {
    /// The shape.
    pub shape: Shape,
    /// Its size, m. Default 0.05.
    pub size: f64,
    /// Sample rate, Hz. Default 100.
    pub rate_hz: f64,
    /// Cruise speed, m/s. Default 0.05.
    pub speed: f64,
    /// Tremor amplitude, m (sensor noise is half of it, RMS). Default 0.0002.
    pub noise_m: f64,
    /// Pauses as (arclength m, dwell s).
    pub pauses: Vec<(f64, f64)>,
    /// Start and stop ramp time, s. Default 0.25.
    pub ramp_s: f64,
    /// Random seed. Default 1.
    pub seed: u64,
}

impl Default for SynthOptions {
    fn default() -> Self {
        Self {
            shape: Shape::Circle,
            size: 0.05,
            rate_hz: 100.0,
            speed: 0.05,
            noise_m: 0.0002,
            pauses: Vec::new(),
            ramp_s: 0.25,
            seed: 1,
        }
    }
}

/// The ground truth of a synthetic demonstration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SynthTruth {
    /// Path length, m.
    pub length_m: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Mean speed while moving, m/s.
    pub speed_mean: f64,
    /// The pauses.
    pub pauses: Vec<crate::guide::GuidePause>,
    /// Samples written.
    pub samples: usize,
}

/// A synthetic demonstration: times (s) and positions (m), with its truth.
#[derive(Debug, Clone)]
pub struct Synthetic {
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Positions, m.
    pub p: Vec<[f64; 3]>,
    /// What an importer should recover.
    pub truth: SynthTruth,
}

/// One leg of motion between stops: from arclength `s0` over `length` in `duration`.
struct Leg {
    s0: f64,
    length: f64,
    duration: f64,
    ramp: f64,
    cruise: f64,
}

impl Leg {
    fn new(s0: f64, length: f64, cruise: f64, ramp: f64) -> Self {
        // Each raised-cosine ramp covers cruise·ramp/2; shorten the ramps on short legs.
        let ramp = ramp.min(length / cruise);
        Self {
            s0,
            length,
            duration: length / cruise + ramp,
            ramp,
            cruise,
        }
    }

    /// Arclength reached `tau` seconds into the leg.
    fn s_at(&self, tau: f64) -> f64 {
        if self.length == 0.0 {
            return self.s0;
        }
        let (r, v) = (self.ramp, self.cruise);
        let tau = tau.clamp(0.0, self.duration);
        // v(τ) = v (1 − cos(πτ/r)) / 2 on the ramps; its integral is v (τ − r/π sin(πτ/r)) / 2.
        let ramp_distance = |x: f64| {
            if r > 0.0 {
                0.5 * v * (x - r / PI * (PI * x / r).sin())
            } else {
                0.0
            }
        };
        let d = if tau < r {
            ramp_distance(tau)
        } else if tau <= self.duration - r {
            ramp_distance(r) + v * (tau - r)
        } else {
            self.length - ramp_distance(self.duration - tau)
        };
        self.s0 + d.clamp(0.0, self.length)
    }
}

/// Most samples a synthetic demonstration may have.
pub const MAX_SAMPLES: f64 = 2e7;

/// The pauses sorted by arclength, each checked to lie strictly inside the path.
fn checked_pauses(options: &SynthOptions, length: f64) -> Result<Vec<(f64, f64)>, DemoError> {
    let mut pauses = options.pauses.clone();
    pauses.sort_by(|a, b| a.0.total_cmp(&b.0));
    for &(s, dwell) in &pauses {
        if !(s > 0.0 && s < length) {
            return Err(DemoError::Option {
                name: "--pause",
                value: format!("{s}:{dwell}"),
                range: format!("an arclength strictly inside (0, {length:.4}) m"),
            });
        }
        check_within("--pause dwell", dwell, 0.0, 600.0)?;
    }
    Ok(pauses)
}

/// The motion's phases: legs between the start, the pauses and the end, with a hold (a leg
/// of length 0) at each pause, as (start time, end time, leg).
fn phases(options: &SynthOptions, length: f64, pauses: &[(f64, f64)]) -> Vec<(f64, f64, Leg)> {
    let mut phases = Vec::new();
    let (mut s0, mut t0) = (0.0, 0.0);
    for &(s, dwell) in pauses {
        let leg = Leg::new(s0, s - s0, options.speed, options.ramp_s);
        let end = t0 + leg.duration;
        phases.push((t0, end, leg));
        let hold = Leg {
            s0: s,
            length: 0.0,
            duration: dwell,
            ramp: 0.0,
            cruise: options.speed,
        };
        phases.push((end, end + dwell, hold));
        t0 = end + dwell;
        s0 = s;
    }
    let last = Leg::new(s0, length - s0, options.speed, options.ramp_s);
    phases.push((t0, t0 + last.duration, last));
    phases
}

/// Makes a synthetic demonstration.
pub fn synthesise(options: &SynthOptions) -> Result<Synthetic, DemoError> {
    // What a hand-held device and its recorder do.
    check_within("--size", options.size, 1e-3, 1.0)?;
    check_within("--rate", options.rate_hz, 1.0, 10_000.0)?;
    check_within("--speed", options.speed, 1e-3, 2.0)?;
    check_within("--noise-mm", options.noise_m, 0.0, 0.01)?;
    check_within("--ramp", options.ramp_s, 0.0, 10.0)?;
    let shape = Polyline::new(options.shape.points(options.size), false).map_err(|e| {
        DemoError::Option {
            name: "--shape",
            value: format!("{:?}", options.shape),
            range: e.to_string(),
        }
    })?;
    let length = shape.length();
    let pauses = checked_pauses(options, length)?;
    let phases = phases(options, length, &pauses);
    let duration = phases.last().map_or(0.0, |ph| ph.1);
    let samples = duration * options.rate_hz;
    if samples > MAX_SAMPLES {
        return Err(DemoError::Option {
            name: "--rate",
            value: options.rate_hz.to_string(),
            range: format!(
                "low enough for at most {MAX_SAMPLES:e} samples: {duration:.0} s at this rate makes {samples:.3e}"
            ),
        });
    }
    let s_at = |t: f64| {
        let k = phases.partition_point(|ph| ph.1 < t).min(phases.len() - 1);
        let (start, _, leg) = &phases[k];
        leg.s_at(t - start)
    };

    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
    let tremor: Vec<[(f64, f64); 2]> = (0..3)
        .map(|_| std::array::from_fn(|_| (rng.random_range(8.0..12.0), rng.random_range(0.0..TAU))))
        .collect();
    let sensor =
        Normal::new(0.0, (options.noise_m / 2.0).max(0.0)).map_err(|e| DemoError::Option {
            name: "--noise-mm",
            value: options.noise_m.to_string(),
            range: e.to_string(),
        })?;
    let period = 1.0 / options.rate_hz;
    let count = (duration / period).floor() as usize + 1;
    let mut t = Vec::with_capacity(count);
    let mut p = Vec::with_capacity(count);
    for k in 0..count {
        let jitter = if k == 0 || k + 1 == count {
            0.0
        } else {
            rng.random_range(-0.1..0.1) * period
        };
        let tk = (k as f64 * period + jitter).min(duration);
        let base = shape.point(s_at(tk));
        let mut q = [base.x, base.y, base.z];
        for (axis, waves) in tremor.iter().enumerate() {
            let wobble: f64 = waves
                .iter()
                .map(|&(f, ph)| (TAU * f * tk + ph).sin())
                .sum::<f64>()
                * options.noise_m
                / 2.0;
            q[axis] += wobble + sensor.sample(&mut rng);
        }
        t.push(tk);
        p.push(q);
    }
    let total_dwell: f64 = pauses.iter().map(|p| p.1).sum();
    let truth = SynthTruth {
        length_m: length,
        duration_s: t[t.len() - 1] - t[0],
        speed_mean: length / (duration - total_dwell),
        pauses: pauses
            .iter()
            .map(|&(s, d)| crate::guide::GuidePause { s, dwell_s: d })
            .collect(),
        samples: t.len(),
    };
    Ok(Synthetic { t, p, truth })
}

impl Synthetic {
    /// Writes `t,x,y,z` CSV (positions in `scale` units per metre: 1 for m, 1000 for mm).
    pub fn write_csv(&self, path: &std::path::Path, scale: f64) -> Result<(), DemoError> {
        let io = |source| DemoError::Io {
            path: path.to_path_buf(),
            source,
        };
        let file = std::fs::File::create(path).map_err(io)?;
        let mut w = std::io::BufWriter::new(file);
        use std::io::Write;
        writeln!(w, "t,x,y,z").map_err(io)?;
        for (t, p) in self.t.iter().zip(&self.p) {
            writeln!(
                w,
                "{t:.6},{:.9},{:.9},{:.9}",
                p[0] * scale,
                p[1] * scale,
                p[2] * scale
            )
            .map_err(io)?;
        }
        w.flush().map_err(io)
    }
}
