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
//! once: `(x − c)·u_k ≥ x·ū − c·ū − |x − c| |u_k − ū|` by Cauchy–Schwarz, with `c` the
//! block's first vertex. `c·ū` and the extent of the block's vertices along its directions
//! are kept as one bias, and `|x − c|` is bounded by a walk's *reach*: the distance from
//! `x` to the first block's origin it tests, plus the chords from origin to origin since
//! (the triangle inequality), except across blocks along which the distance is already
//! known to fall. So a block's test is a dot product, a product and a comparison.

use std::ops::Range;

use super::blocks::BLOCK_SEGMENTS;
use super::{Point, Vector};

/// How surely a segment must rise or fall before the search passes over it, m (relative to
/// `1 + |x|² + max |v|²`): far above the rounding of `a_k`, of a block's bias and of a
/// reach, so a certified segment truly rises or falls.
pub const SLOPE_MARGIN_M: f64 = 1e-12;

/// Blocks in a group whose one cone a falling walk tests before its blocks'.
const GROUP_BLOCKS: usize = 4;

/// One block's cone of directions, with the biases of its tests (what a test reads first).
#[derive(Debug, Clone, Copy)]
struct Cone {
    /// The normalised mean of the block's segment directions (zero if they cancel).
    mean_direction: Vector,
    /// `max |u_k − ū|`, padded for rounding.
    spread: f64,
    /// `c·ū + max (v_{k+1} − c)·u_k` over the block's segments, m.
    fall_bias: f64,
    /// `c·ū + min (v_k − c)·u_k` over the block's segments, m.
    rise_bias: f64,
    /// `|c − c'|`, `c'` the previous block's origin (0 for the first block), m.
    from_previous: f64,
}

/// The cones of every block of a polyline's segments. A segment's own test reads the
/// polyline's vertex, direction and arclength tables, which the projections read anyway:
/// a separate per-segment table made the tick slower for all its fewer instructions.
#[derive(Debug, Clone)]
pub struct SlopeBlocks {
    cones: Vec<Cone>,
    /// The cones of groups of [`GROUP_BLOCKS`] blocks, each from its first block's origin.
    groups: Vec<Cone>,
    /// Each block's first vertex `c`, the origin of its offsets.
    origins: Vec<Point>,
    /// `max |v|²` over the vertices, m²: the scale of the margin's rounding.
    extent_squared: f64,
}

/// A bound on the distance from `x` to the origin of the block a walk over the blocks has
/// reached: exact at the walk's first block, and grown by the chord to each next origin
/// where the distance is not known to fall on the way.
#[derive(Debug, Clone, Copy)]
pub struct Reach {
    /// `x`, m.
    x: Point,
    /// The margin a slope must clear at `x`, m.
    margin: f64,
    /// `>= |x − c|` for the reached block's origin `c`, m.
    radius: f64,
}

impl SlopeBlocks {
    /// The cones of `directions.len()` segments through `vertices` (segment `k` joins
    /// vertex `k` to vertex `(k + 1) mod n`).
    pub fn new(vertices: &[Point], directions: &[Vector]) -> Self {
        let segments = directions.len();
        let blocks = segments.div_ceil(BLOCK_SEGMENTS);
        // The chord from block `b`'s origin to the next's.
        let chord =
            |b: usize| (vertices[(b + 1) * BLOCK_SEGMENTS] - vertices[b * BLOCK_SEGMENTS]).norm();
        let cones: Vec<Cone> = (0..blocks)
            .map(|b| {
                let range = b * BLOCK_SEGMENTS..((b + 1) * BLOCK_SEGMENTS).min(segments);
                let from_previous = if b > 0 { chord(b - 1) } else { 0.0 };
                Cone::of_block(vertices, directions, range, from_previous)
            })
            .collect();
        let extent_squared = vertices
            .iter()
            .map(|v| v.coords.norm_squared())
            .fold(0.0, f64::max);
        let group_segments = GROUP_BLOCKS * BLOCK_SEGMENTS;
        let groups = (0..segments.div_ceil(group_segments))
            .map(|g| {
                let range = g * group_segments..((g + 1) * group_segments).min(segments);
                Cone::of_block(vertices, directions, range, 0.0)
            })
            .collect();
        let origins = (0..blocks).map(|b| vertices[b * BLOCK_SEGMENTS]).collect();
        Self {
            cones,
            groups,
            origins,
            extent_squared,
        }
    }

    /// `max |v|²` over the vertices, m²: the scale of the rounding in a squared distance.
    pub fn extent_squared(&self) -> f64 {
        self.extent_squared
    }

    /// The margin a slope must clear at `x`, m: `6 ε_s (1 + |x|² + max |v|²)` with `ε_s`
    /// [`SLOPE_MARGIN_M`]. It exceeds `ε_s (1 + |x − c|²)` for any vertex `c` by at least
    /// `ε_s (1 + 2 (|x| + |c|))`, which holds the rounding of `x·ū`, a bias and a reach
    /// (each a few ulps of `|x| + |c|` or less).
    pub fn margin(&self, x: &Point) -> f64 {
        6.0 * SLOPE_MARGIN_M * (1.0 + x.coords.norm_squared() + self.extent_squared)
    }

    /// Asks for the cones, origins and groups of the blocks a window's walks test, from
    /// block `first` on, to be brought into cache.
    #[inline(always)]
    pub fn prefetch(&self, first: usize) {
        use crate::prefetch::prefetch_lines;
        prefetch_lines::<9, _>(&self.cones, first);
        prefetch_lines::<4, _>(&self.origins, first);
        prefetch_lines::<3, _>(&self.groups, first / GROUP_BLOCKS);
    }

    /// A walk's reach from block `b`, at `x` with `margin` ([`SlopeBlocks::margin`]).
    #[inline(always)]
    pub fn reach(&self, b: usize, x: &Point, margin: f64) -> Reach {
        Reach {
            x: *x,
            margin,
            radius: (x - self.origins[b]).norm(),
        }
    }

    /// The first of `blocks` along which the distance from `x` does not surely fall, by
    /// one test a block from the first, `reach` at it; `reach` then holds at the block
    /// returned. `None` when it surely falls along them all.
    ///
    /// The reach needs no chord while blocks pass: the distance falls along a passed
    /// block's segments, which run from its origin to the next one's, so that origin is
    /// nearer `x` than the one `reach` bounds.
    #[inline(always)]
    pub fn first_not_falling(&self, blocks: Range<usize>, reach: &Reach) -> Option<usize> {
        // The loop's bound is the cones' bounds check; every block has its group.
        let cones = &self.cones[..blocks.end];
        let mut b = blocks.start;
        while let Some(cone) = cones.get(b) {
            let group = (b % GROUP_BLOCKS == 0).then(|| self.groups.get(b / GROUP_BLOCKS));
            if group.flatten().is_some_and(|g| g.falls(reach)) {
                b += GROUP_BLOCKS;
                continue;
            }
            if !cone.falls(reach) {
                return Some(b);
            }
            b += 1;
        }
        None
    }

    /// Whether the distance from `reach`'s point surely rises along every segment of
    /// block `b`, with `reach` at `b`. (The walk back from a window's end usually stops at
    /// its first block: there a walk over a slice of cones, as the falling one has, cost
    /// more to set up than it saved.)
    #[inline(always)]
    pub fn block_rises(&self, b: usize, reach: &Reach) -> bool {
        self.cones[b].rises(reach)
    }

    /// `reach` carried from block `b` to `b + 1`.
    #[inline(always)]
    pub fn step_forward(&self, reach: &mut Reach, b: usize) {
        reach.radius += self.cones[b + 1].from_previous;
    }

    /// `reach` carried from block `b` to `b − 1`.
    #[inline(always)]
    pub fn step_back(&self, reach: &mut Reach, b: usize) {
        reach.radius += self.cones[b].from_previous;
    }
}

impl Cone {
    /// Whether the distance from `reach`'s point surely falls along every segment, with
    /// `reach` at this block.
    #[inline(always)]
    fn falls(&self, reach: &Reach) -> bool {
        // a_k − h_k = (x − c)·u_k − (v_{k+1} − c)·u_k ≥ x·ū − fall_bias − |x − c| spread.
        let y = reach.x.coords.dot(&self.mean_direction) - self.fall_bias - reach.margin;
        y > reach.radius * self.spread
    }

    /// Whether the distance from `reach`'s point surely rises along every segment, with
    /// `reach` at this block.
    #[inline(always)]
    fn rises(&self, reach: &Reach) -> bool {
        // −a_k = (v_k − c)·u_k − (x − c)·u_k ≥ rise_bias − x·ū − |x − c| spread.
        let z = self.rise_bias - reach.x.coords.dot(&self.mean_direction) - reach.margin;
        z > reach.radius * self.spread
    }

    /// The cone of the segments `range`, whose first vertex is `from_previous` from the
    /// previous block's.
    fn of_block(
        vertices: &[Point],
        directions: &[Vector],
        range: Range<usize>,
        from_previous: f64,
    ) -> Self {
        let n = vertices.len();
        let origin = vertices[range.start];
        let sum: Vector = directions[range.clone()].iter().sum();
        let norm = sum.norm();
        let mean_direction = if norm > 1e-9 {
            sum / norm
        } else {
            Vector::zeros()
        };
        let (mut spread, mut least_start, mut greatest_end) =
            (0.0_f64, f64::INFINITY, f64::NEG_INFINITY);
        for k in range {
            let u = directions[k];
            let start = (vertices[k] - origin).dot(&u);
            let end = (vertices[(k + 1) % n] - origin).dot(&u);
            spread = spread.max((u - mean_direction).norm() * (1.0 + 1e-9) + 1e-12);
            least_start = least_start.min(start);
            greatest_end = greatest_end.max(end);
        }
        let along = origin.coords.dot(&mean_direction);
        Self {
            mean_direction,
            spread,
            fall_bias: along + greatest_end,
            rise_bias: along + least_start,
            from_previous,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small xorshift generator: the cases are the same on every run.
    struct Rng(u64);
    impl Rng {
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            lo + (hi - lo) * (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        fn vector(&mut self, half: f64) -> Vector {
            Vector::new(
                self.uniform(-half, half),
                self.uniform(-half, half),
                self.uniform(-half, half),
            )
        }
    }

    /// An open curve of `segments` segments, 0.2–1.5 m long, turning up to about
    /// `2 turn` rad a vertex, and its unit directions.
    fn curve(rng: &mut Rng, segments: usize, turn: f64) -> (Vec<Point>, Vec<Vector>) {
        let mut vertices = vec![Point::from(rng.vector(1.0))];
        let mut heading = Vector::x();
        for _ in 0..segments {
            heading = (heading + rng.vector(turn)).normalize();
            let next = vertices[vertices.len() - 1] + heading * rng.uniform(0.2, 1.5);
            vertices.push(next);
        }
        let directions = vertices
            .windows(2)
            .map(|w| (w[1] - w[0]).normalize())
            .collect();
        (vertices, directions)
    }

    /// Every block a walk certifies, forward from the first block or back from the last,
    /// truly falls (or rises) along each of its segments: with the reach grown by the chord
    /// at each step, and the margin, the cone's bound holds wherever the walk goes.
    #[test]
    fn a_walk_certifies_only_blocks_that_truly_fall_or_rise() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let (mut falls, mut rises) = (0, 0);
        for case in 0..3000 {
            let turn = [0.02, 0.1, 0.35][case % 3];
            let (vertices, directions) = curve(&mut rng, 24 + case % 57, turn);
            let blocks = SlopeBlocks::new(&vertices, &directions);
            let near = vertices[(rng.uniform(0.0, 1.0) * vertices.len() as f64) as usize];
            // Near the curve, and up to a few segments off it.
            let x = near + rng.vector(if case % 2 == 0 { 0.3 } else { 3.0 });
            let margin = blocks.margin(&x);
            let count = blocks.cones.len();
            let slope = |k: usize| (x - vertices[k]).dot(&directions[k]);
            let segments =
                |b: usize| b * BLOCK_SEGMENTS..((b + 1) * BLOCK_SEGMENTS).min(directions.len());
            // Forward from each block: every block passed over falls; the walk goes on
            // past each block it stops at.
            for first in 0..count {
                let (mut b, mut reach) = (first, blocks.reach(first, &x, margin));
                loop {
                    let stop = blocks.first_not_falling(b..count, &reach);
                    for c in b..stop.unwrap_or(count) {
                        falls += 1;
                        for k in segments(c) {
                            let falls_by = slope(k) - (vertices[k + 1] - vertices[k]).norm();
                            assert!(falls_by > 0.0, "case {case}, block {c}, segment {k}");
                        }
                    }
                    match stop {
                        Some(f) if f + 1 < count => {
                            blocks.step_forward(&mut reach, f);
                            b = f + 1;
                        }
                        _ => break,
                    }
                }
            }
            // Back from the last block: every block certified rises.
            let mut reach = blocks.reach(count - 1, &x, margin);
            for b in (0..count).rev() {
                if blocks.block_rises(b, &reach) {
                    rises += 1;
                    for k in segments(b) {
                        assert!(slope(k) < 0.0, "case {case}, block {b}, segment {k}");
                    }
                }
                if b > 0 {
                    blocks.step_back(&mut reach, b);
                }
            }
        }
        // Not vacuous: many blocks were certified each way.
        assert!(
            falls > 1000 && rises > 1000,
            "{falls} falling, {rises} rising"
        );
    }
}
