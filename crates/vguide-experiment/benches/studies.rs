//! Whole studies, as the README runs them: the three Table II experiments (8 subjects ×
//! 10 trials, seed 1) on two threads, each beside the same study on one thread in the same
//! run (the ratio is the parallel speed-up), and the sweep `--experiment circle --vary
//! k_tau=0.05:1:10 --vary k_sv=0:40:11` on two threads.
//!
//! The sweep takes about a minute an iteration: `cargo bench -p vguide-experiment --bench
//! studies -- table_ii` runs the experiments alone.

use criterion::{Criterion, criterion_group, criterion_main};
use vguide_experiment::sweep::{parse_axis, run_sweep};
use vguide_experiment::{ExperimentKind, ExperimentSpec, SpecOptions, run_experiment};

/// The experiment defaults as a config table (what `vguide` starts from with no file).
fn defaults() -> toml::Table {
    vguide_experiment::config::load_with_overrides(None, &[]).unwrap()
}

fn spec(kind: ExperimentKind, out: &str) -> ExperimentSpec {
    let options = SpecOptions {
        kind,
        config_file: None,
        subjects: 8,
        trials: 10,
        seed: 1,
        guide: None,
        out: std::env::temp_dir().join(out),
        conditions: None,
        replace: true,
    };
    ExperimentSpec::new(&options, defaults()).unwrap()
}

fn table_ii(c: &mut Criterion) {
    let mut group = c.benchmark_group("table_ii");
    group.sample_size(10);
    for (kind, name) in [
        (ExperimentKind::SpeedMatching, "speed_matching"),
        (ExperimentKind::Circle, "circle"),
        (ExperimentKind::Trajectory, "trajectory"),
    ] {
        let spec = spec(kind, &format!("vguide-bench-{name}"));
        for threads in [2, 1] {
            group.bench_function(format!("{name}_{threads}_threads"), |b| {
                b.iter(|| {
                    run_experiment(&spec, threads, &|_, _| {})
                        .unwrap()
                        .rows
                        .len()
                })
            });
        }
    }
    group.finish();
}

fn sweep(c: &mut Criterion) {
    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    let spec = spec(ExperimentKind::Circle, "vguide-bench-sweep");
    let axes = [
        parse_axis("k_tau=0.05:1:10").unwrap(),
        parse_axis("k_sv=0:40:11").unwrap(),
    ];
    let table = defaults();
    group.bench_function("circle_k_tau_10_x_k_sv_11_2_threads", |b| {
        b.iter(|| {
            run_sweep(&spec, &table, &axes, 2, &|_, _| {}, None)
                .unwrap()
                .len()
        })
    });
    group.finish();
}

criterion_group!(benches, table_ii, sweep);
criterion_main!(benches);
