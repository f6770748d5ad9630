//! One full servo tick: tracked projection + field + passive fixture + proxy update, on a
//! circle and on a 1e5-vertex polyline (by slopes, by blocks, and by the window scan as the
//! baseline).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use vguide_core::path::WindowSearch;
use vguide_core::prelude::*;

fn controller(path: Path) -> Controller {
    vguide_testkit::ControllerBuilder::on(path)
        .speed(0.1)
        .build()
}

fn bench_tick(c: &mut Criterion) {
    let mut group = c.benchmark_group("tick_passive");
    let cases: [(&str, Path); 4] = [
        (
            "circle",
            Circle::new(Point::origin(), 0.05, Vector::z())
                .unwrap()
                .into(),
        ),
        (
            "polyline_1e5",
            vguide_testkit::guides::wavy_loop(100_000).into(),
        ),
        // The previous search, by blocks bounded by capsules, for comparison.
        (
            "polyline_1e5_blocks",
            vguide_testkit::guides::wavy_loop(100_000)
                .with_window_search(WindowSearch::Blocks)
                .into(),
        ),
        // The baseline, measured in the same run: the same guide searched by scanning
        // every segment of the ±32-segment window.
        (
            "polyline_1e5_scan_baseline",
            vguide_testkit::guides::wavy_loop(100_000)
                .with_window_search(WindowSearch::Scan)
                .into(),
        ),
    ];
    for (name, path) in cases {
        let mut ctl = controller(path.clone());
        let l = path.length();
        // The master moves along the path at 0.1 m/s, 1 mm off it: a new point every tick.
        let samples: Vec<MasterSample> = (0..4096)
            .map(|k| {
                let s = (k as f64 * 1e-4) % l;
                MasterSample {
                    position: path.point(s) + Vector::new(0.0, 0.0, 0.001),
                    velocity: path.tangent(s).into_inner() * 0.1,
                }
            })
            .collect();
        let mut k = 0usize;
        group.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) % samples.len();
                black_box(ctl.tick(black_box(&samples[k]), 1e-3))
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(50).measurement_time(std::time::Duration::from_secs(3));
    targets = bench_tick
}
criterion_main!(benches);
