//! Which way the distance to a point runs along a polyline's segments.
//!
//! Along segment `k` (start `v_k`, unit direction `u_k`, length `h_k`) the squared distance
//! from `x` is `|x − v_k|² − 2 t a_k + t²` with `a_k = (x − v_k)·u_k`: it rises over the
//! whole segment when `a_k < 0` and falls over the whole segment when `a_k > h_k`. If every
//! segment before some stretch of a window falls and every segment after it rises, no point
//! outside the stretch is nearer `x` than the stretch's ends, so the window's nearest point
//! is found by projecting onto the stretch alone.
//!
//! Each block of [`BLOCK_SEGMENTS`] segments keeps the cone of its directions (a mean unit
//! direction `ū` and the largest `|u_k − ū|`), so one test decides for all its segments at
//! once: `(x − c)·u_k ≥ (x − c)·ū − |x − c| |u_k − ū|` by Cauchy–Schwarz, with `c` the
//! block's first vertex.

use super::blocks::BLOCK_SEGMENTS;
use super::{Point, Vector};

/// How surely a segment must rise or fall before the search passes over it, m (relative to
/// `1 + |x − c|²`): far above the rounding of `a_k`, so a certified segment truly rises or
/// falls.
pub const SLOPE_MARGIN_M: f64 = 1e-12;

/// One block's cone of directions and the extent of its vertices along them.
#[derive(Debug, Clone, Copy)]
struct Cone {
    /// The block's first vertex, the origin of the block's offsets.
    origin: Point,
    /// The normalised mean of the block's segment directions (zero if they cancel).
    mean_direction: Vector,
    /// `max |u_k − ū|²`, padded for rounding.
    spread_squared: f64,
    /// `min (v_k − c)·u_k` over the block's segments, m.
    least_start: f64,
    /// `max (v_{k+1} − c)·u_k` over the block's segments, m.
    greatest_end: f64,
}

/// The cones of every block of a polyline's segments. A segment's own test reads the
/// polyline's vertex, direction and arclength tables, which the projections read anyway:
/// a separate per-segment table made the tick slower for all its fewer instructions.
#[derive(Debug, Clone)]
pub struct SlopeBlocks {
    cones: Vec<Cone>,
}

/// Where `x` stands against one block: the offset from the block's origin and the margin a
/// segment's slope must clear.
#[derive(Debug, Clone, Copy)]
pub struct BlockView {
    /// `x − c`, m.
    offset: Vector,
    /// `|x − c|²`, m².
    offset_squared: f64,
    /// The margin for this `x`, m.
    margin: f64,
}

impl SlopeBlocks {
    /// The cones of `directions.len()` segments through `vertices` (segment `k` joins
    /// vertex `k` to vertex `(k + 1) mod n`).
    pub fn new(vertices: &[Point], directions: &[Vector]) -> Self {
        let n = vertices.len();
        let segments = directions.len();
        let cones = (0..segments.div_ceil(BLOCK_SEGMENTS))
            .map(|b| {
                let range = b * BLOCK_SEGMENTS..((b + 1) * BLOCK_SEGMENTS).min(segments);
                let origin = vertices[range.start];
                let sum: Vector = directions[range.clone()].iter().sum();
                let norm = sum.norm();
                let mean_direction = if norm > 1e-9 {
                    sum / norm
                } else {
                    Vector::zeros()
                };
                let mut cone = Cone {
                    origin,
                    mean_direction,
                    spread_squared: 0.0,
                    least_start: f64::INFINITY,
                    greatest_end: f64::NEG_INFINITY,
                };
                for k in range {
                    let u = directions[k];
                    let start = (vertices[k] - origin).dot(&u);
                    let end = (vertices[(k + 1) % n] - origin).dot(&u);
                    let spread = (u - mean_direction).norm() * (1.0 + 1e-9) + 1e-12;
                    cone.spread_squared = cone.spread_squared.max(spread * spread);
                    cone.least_start = cone.least_start.min(start);
                    cone.greatest_end = cone.greatest_end.max(end);
                }
                cone
            })
            .collect();
        Self { cones }
    }

    /// `x` seen from block `b`'s origin.
    #[inline(always)]
    pub fn view(&self, b: usize, x: &Point) -> BlockView {
        let offset = x - self.cones[b].origin;
        let offset_squared = offset.norm_squared();
        BlockView {
            offset,
            offset_squared,
            margin: SLOPE_MARGIN_M * (1.0 + offset_squared),
        }
    }

    /// Whether the distance from `x` surely falls along every segment of block `b`.
    #[inline(always)]
    pub fn block_falls(&self, b: usize, view: &BlockView) -> bool {
        let cone = &self.cones[b];
        // a_k − h_k = (x − c)·u_k − (v_{k+1} − c)·u_k ≥ (x − c)·ū − |x − c| spread − end.
        let y = view.offset.dot(&cone.mean_direction) - cone.greatest_end - view.margin;
        y > 0.0 && y * y > view.offset_squared * cone.spread_squared
    }

    /// Whether the distance from `x` surely rises along every segment of block `b`.
    #[inline(always)]
    pub fn block_rises(&self, b: usize, view: &BlockView) -> bool {
        let cone = &self.cones[b];
        // −a_k = (v_k − c)·u_k − (x − c)·u_k ≥ start − (x − c)·ū − |x − c| spread.
        let z = cone.least_start - view.offset.dot(&cone.mean_direction) - view.margin;
        z > 0.0 && z * z > view.offset_squared * cone.spread_squared
    }
}

impl BlockView {
    /// The margin a segment's `a_k` must clear, m.
    pub fn margin(&self) -> f64 {
        self.margin
    }
}
