//! synth → import recovers the synthetic length, duration, mean speed and pauses.

use vguide_demo::import::{Units, build_guide, read_demonstration};
use vguide_demo::{ImportOptions, Shape, SynthOptions, synthesise};

fn round_trip(shape: Shape, pauses: Vec<(f64, f64)>, noise_m: f64, seed: u64) {
    let synth = synthesise(&SynthOptions {
        shape,
        pauses,
        noise_m,
        seed,
        ..SynthOptions::default()
    })
    .unwrap();
    let dir =
        std::env::temp_dir().join(format!("vguide-rt-{}-{shape:?}-{seed}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("demo.csv");
    synth.write_csv(&csv, 1.0).unwrap();
    let demo = read_demonstration(&csv, Units::Metres).unwrap();
    let guide = build_guide(&demo, &ImportOptions::default()).unwrap();
    let sum = guide.summary();
    let truth = &synth.truth;
    let rel = |a: f64, b: f64| (a - b).abs() / b;
    eprintln!(
        "{shape:?}: length {:.5} vs {:.5}, duration {:.3} vs {:.3}, mean {:.5} vs {:.5}, pauses {:?} vs {:?}",
        sum.length_m,
        truth.length_m,
        sum.duration_s,
        truth.duration_s,
        sum.speed_mean,
        truth.speed_mean,
        sum.pauses,
        truth.pauses
    );
    assert!(rel(sum.length_m, truth.length_m) < 0.02, "length");
    assert!(rel(sum.duration_s, truth.duration_s) < 0.02, "duration");
    assert!(rel(sum.speed_mean, truth.speed_mean) < 0.03, "mean speed");
    assert_eq!(sum.pauses.len(), truth.pauses.len(), "pause count");
    // The path neither starts nor ends with a reversal or a sliver of a segment.
    let p = &guide.points;
    let seg = |i: usize| {
        [
            p[i + 1][0] - p[i][0],
            p[i + 1][1] - p[i][1],
            p[i + 1][2] - p[i][2],
        ]
    };
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let n = p.len();
    for (a, b) in [(0, 1), (n - 3, n - 2)] {
        assert!(
            dot(seg(a), seg(b)) > 0.0,
            "{shape:?}: the path reverses at its {}",
            if a == 0 { "start" } else { "end" }
        );
    }
    let step = guide.provenance.resample_step_m;
    assert!(
        guide.s[n - 1] - guide.s[n - 2] >= 0.4 * step,
        "{shape:?}: sliver last segment"
    );
    for (got, want) in sum.pauses.iter().zip(&truth.pauses) {
        assert!(
            (got.dwell_s - want.dwell_s).abs() <= 0.1,
            "dwell {} vs {}",
            got.dwell_s,
            want.dwell_s
        );
        assert!(
            (got.s - want.s).abs() < 0.02 * truth.length_m,
            "pause at {} vs {}",
            got.s,
            want.s
        );
    }
}

#[test]
fn every_shape_round_trips_at_0_2_mm_noise() {
    for seed in [1, 2, 3] {
        round_trip(Shape::Line, vec![(0.08, 1.0)], 0.0002, seed);
        round_trip(Shape::Circle, vec![(0.1, 1.0), (0.2, 0.5)], 0.0002, seed);
        round_trip(Shape::Figure8, vec![(0.3, 1.0)], 0.0002, seed);
        round_trip(Shape::Helix, vec![(0.25, 2.0)], 0.0002, seed);
        round_trip(Shape::Suture, vec![(0.2, 1.0)], 0.0002, seed);
    }
}
