//! Blocks of a polyline's segments, each bounded by a capsule: the chord from the block's
//! first vertex to its last, fattened by the largest distance of any of its vertices from
//! that chord. Every point of the block lies inside its capsule (a segment lies in the
//! convex hull of its ends, and the distance to a convex set is convex along a segment), so
//! `distance(x, chord) − radius` is a lower bound on the distance from `x` to any point of
//! the block. The windowed nearest-point search scans the block with the least bound
//! first and then only the blocks whose bound does not exceed the best distance found: it
//! returns what a scan of every segment in the window returns, having projected onto a
//! fraction of them.

use super::{Point, Vector};

/// Segments per block. With 8 a ±32-segment window is about 9 blocks: more capsule tests
/// than with 16, but only the nearest 8 or so segments are projected onto, and the
/// closed-loop trajectory trial ran in 8 ms a trial against 14.6 ms with 16 (criterion
/// medians on the same machine; the answer is the same for any block size).
pub const BLOCK_SEGMENTS: usize = 8;

/// A block is skipped only when its bound exceeds the best distance by more than this, m:
/// far above the rounding of either number, so a skipped block never held a point as
/// close as the best.
pub const PRUNE_MARGIN_M: f64 = 1e-12;

/// One block's capsule.
#[derive(Debug, Clone, Copy)]
struct Capsule {
    /// The chord's start (the block's first vertex).
    start: Point,
    /// The chord's unit direction (zero for a degenerate chord).
    direction: Vector,
    /// The chord's length, m.
    length: f64,
    /// The largest distance of a block vertex from the chord, padded for rounding, m.
    radius: f64,
}

/// The capsules of every block of a polyline's segments.
#[derive(Debug, Clone)]
pub struct Blocks {
    capsules: Vec<Capsule>,
}

/// Squared distance from `x` to the segment from `a` along unit `u` for `len`.
fn to_chord_squared(x: &Point, a: &Point, u: &Vector, len: f64) -> f64 {
    let t = (x - a).dot(u).clamp(0.0, len);
    (x - (a + u * t)).norm_squared()
}

impl Blocks {
    /// The blocks of `segments` segments through `vertices` (segment `i` joins vertex `i`
    /// to vertex `(i + 1) mod n`).
    pub fn new(vertices: &[Point], segments: usize) -> Self {
        let n = vertices.len();
        let capsules = (0..segments.div_ceil(BLOCK_SEGMENTS))
            .map(|b| {
                let first = b * BLOCK_SEGMENTS;
                let last = (first + BLOCK_SEGMENTS).min(segments);
                let start = vertices[first];
                let end = vertices[last % n];
                let d = end - start;
                let length = d.norm();
                let direction = if length > 0.0 {
                    d / length
                } else {
                    Vector::zeros()
                };
                let widest = (first..=last)
                    .map(|k| to_chord_squared(&vertices[k % n], &start, &direction, length).sqrt())
                    .fold(0.0, f64::max);
                // Pad for the rounding of the bound itself (relative to the coordinates).
                let scale = start.coords.norm().max(end.coords.norm()).max(1.0);
                Capsule {
                    start,
                    direction,
                    length,
                    radius: widest * (1.0 + 1e-9) + 1e-14 * scale,
                }
            })
            .collect();
        Self { capsules }
    }

    /// The squared distance from `x` to block `b`'s chord, m², and the block's radius, m:
    /// no point of the block is nearer `x` than `sqrt(d²) − radius`.
    pub fn chord_distance(&self, b: usize, x: &Point) -> (f64, f64) {
        let c = &self.capsules[b];
        (
            to_chord_squared(x, &c.start, &c.direction, c.length),
            c.radius,
        )
    }
}

/// Whether a block at squared chord distance `d2` with capsule `radius` may hold a point
/// within `best` (m) of `x`, with [`PRUNE_MARGIN_M`] to spare: false only when
/// `sqrt(d2) − radius > best + margin`, decided without a square root.
pub fn may_hold(d2: f64, radius: f64, best: f64) -> bool {
    let reach = best + PRUNE_MARGIN_M + radius;
    d2 <= reach * reach
}

/// A run of consecutive visited segments within one block.
#[derive(Debug, Clone, Copy, Default)]
pub struct Run {
    /// First segment index.
    pub segment: usize,
    /// Segments in the run.
    pub count: usize,
    /// Added to a segment's cumulative arclength for its unwrapped start (whole laps), m.
    pub offset: f64,
    /// Position of the first segment in the window's order (ties go to the earliest).
    pub order: usize,
    /// The squared distance from the point to the block's chord, m².
    pub chord_d2: f64,
    /// The block's capsule radius, m.
    pub radius: f64,
}

/// Most runs a window is searched in by blocks (a ±32-segment window needs at most 10);
/// a wider range falls back to the scan.
pub const MAX_RUNS: usize = 20;
