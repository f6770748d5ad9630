//! Global nearest point on a 1e6-segment polyline: parry's BVH against a linear scan of
//! every segment, measured in the same run.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use vguide_core::prelude::*;

fn helix_points(n: usize) -> Vec<Point> {
    (0..n)
        .map(|i| {
            let th = i as f64 * 0.001;
            Point::new(0.05 * th.cos(), 0.05 * th.sin(), 1e-4 * th)
        })
        .collect()
}

fn bench_nearest(c: &mut Criterion) {
    let poly = Polyline::new(helix_points(1_000_001), false).unwrap();
    let queries: Vec<Point> = (0..256)
        .map(|i| {
            let th = i as f64 * 3.9;
            Point::new(
                0.06 * th.cos(),
                0.045 * th.sin(),
                0.05 + 0.04 * (0.7 * th).sin(),
            )
        })
        .collect();
    // Same answers, or the comparison means nothing.
    for q in &queries[..8] {
        assert!((poly.nearest(q).distance - poly.distance_by_scan(q)).abs() < 1e-12);
    }
    let mut group = c.benchmark_group("global_nearest_1e6_segments");
    let mut k = 0usize;
    group.bench_function("parry_bvh", |b| {
        b.iter(|| {
            k = (k + 1) % queries.len();
            black_box(poly.nearest(black_box(&queries[k])))
        })
    });
    group.sample_size(10);
    group.bench_function("linear_scan", |b| {
        b.iter(|| {
            k = (k + 1) % queries.len();
            black_box(poly.distance_by_scan(black_box(&queries[k])))
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(4));
    targets = bench_nearest
}
criterion_main!(benches);
