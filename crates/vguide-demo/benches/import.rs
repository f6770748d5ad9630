//! Demonstration import throughput on a 1e6-sample CSV, and tracked versus global
//! nearest-point queries on guide paths of 1e4, 1e5 and 1e6 points.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use vguide_core::prelude::*;
use vguide_demo::{ImportOptions, Shape, SynthOptions, import, synthesise};

fn bench_import(c: &mut Criterion) {
    // One lap of a 16 cm circle (1 m) at 1 cm/s, sampled at 10 kHz: 1e6 samples.
    let synth = synthesise(&SynthOptions {
        shape: Shape::Circle,
        size: 1.0 / std::f64::consts::TAU,
        rate_hz: 10_000.0,
        speed: 0.01,
        ramp_s: 0.5,
        ..SynthOptions::default()
    })
    .unwrap();
    let path = std::env::temp_dir().join(format!("vguide-bench-import-{}.csv", std::process::id()));
    synth.write_csv(&path, 1.0).unwrap();
    let mut group = c.benchmark_group("import");
    group.sample_size(10);
    group.throughput(Throughput::Elements(synth.t.len() as u64));
    group.bench_function("csv_1e6_samples", |b| {
        b.iter(|| black_box(import(&path, &ImportOptions::default()).unwrap()))
    });
    group.finish();
    let _ = std::fs::remove_file(&path);
}

/// A guide-like path: a wavy spiral with `n` points 1 mm apart.
fn guide_path(n: usize) -> Polyline {
    let points = (0..n)
        .map(|i| {
            let s = i as f64 * 1e-3;
            let r = 0.05 + 1e-6 * i as f64;
            let th = s / r;
            Point::new(r * th.cos(), r * th.sin(), 0.005 * (3.0 * th).sin())
        })
        .collect();
    Polyline::new(points, false).unwrap()
}

fn bench_queries(c: &mut Criterion) {
    let mut tracked = c.benchmark_group("tracked_query");
    let mut paths = Vec::new();
    for n in [10_000usize, 100_000, 1_000_000] {
        let poly = guide_path(n);
        let path: Path = poly.clone().into();
        let l = path.length();
        // A tool moving 0.1 mm per tick along the path, 0.5 mm off it.
        let samples: Vec<Point> = (0..10_000)
            .map(|k| path.point((k as f64 * 1e-4) % l) + Vector::new(0.0, 0.0, 5e-4))
            .collect();
        let mut tracker = Tracker::new(TrackingConfig::default()).unwrap();
        tracker.update(&path, &samples[0]);
        let mut k = 0;
        tracked.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                k = (k + 1) % samples.len();
                if k == 0 {
                    tracker.reset();
                }
                black_box(tracker.update(&path, black_box(&samples[k])))
            })
        });
        paths.push((n, poly));
    }
    tracked.finish();

    let mut global = c.benchmark_group("reacquire");
    global.sample_size(10);
    for (n, poly) in &paths {
        let queries: Vec<Point> = (0..64)
            .map(|i| Point::new(0.03 * (i as f64).cos(), 0.07 * (i as f64 * 0.3).sin(), 0.01))
            .collect();
        assert!(
            (poly.nearest(&queries[3]).distance - poly.distance_by_scan(&queries[3])).abs() < 1e-12
        );
        let mut k = 0;
        global.bench_with_input(BenchmarkId::new("bvh", n), n, |b, _| {
            b.iter(|| {
                k = (k + 1) % queries.len();
                black_box(poly.nearest(black_box(&queries[k])))
            })
        });
        global.bench_with_input(BenchmarkId::new("linear_scan", n), n, |b, _| {
            b.iter(|| {
                k = (k + 1) % queries.len();
                black_box(poly.distance_by_scan(black_box(&queries[k])))
            })
        });
    }
    global.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = bench_queries, bench_import
}
criterion_main!(benches);
