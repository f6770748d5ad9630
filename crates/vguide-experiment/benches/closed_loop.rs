//! Closed-loop simulation speed: ticks per second per core of device + operator + fixture +
//! metrics, against the controller and device alone in the same run, and the wall time of
//! the speed-matching experiment with 8 subjects on one thread.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use vguide_core::controller::MasterSample;
use vguide_core::path::Curve;
use vguide_experiment::config::ExperimentConfig;
use vguide_experiment::protocol::{self, Condition};
use vguide_experiment::trial::{TrialSetup, run_trial};
use vguide_experiment::{ExperimentKind, ExperimentSpec, run_experiment};
use vguide_sim::operator::{Operator, PassLesson};

fn closed_loop(c: &mut Criterion) {
    let dir = std::env::temp_dir().join("vguide-bench-closed-loop");
    let guide = protocol::synthesise_demonstration(1, &dir.join("demo.guide.json")).unwrap();
    let config = ExperimentConfig::default();
    let target = protocol::trajectory_target(&guide);
    let template = protocol::scenario_config(&config, &Condition::PASSIVE_SG, &target, &dir)
        .build()
        .unwrap();
    let profile = template.controller.field().speed_profile().clone();
    let path = template.controller.field().path().clone();
    let params = config.operator.draw(0.06, 1).unwrap();
    let fresh = Operator::new(
        params,
        &path,
        template.dt,
        config.protocol.bin_length,
        template.controller.tracker().config(),
        2,
    )
    .unwrap();
    let setup = TrialSetup {
        template: &template,
        target: &profile,
        laps: 1,
        timeout: 30.0,
        lesson: PassLesson::Nothing,
    };
    let ticks = (run_trial(&setup, &mut fresh.clone(), None).duration / template.dt).round() as u64;

    let mut group = c.benchmark_group("closed_loop");
    group.throughput(Throughput::Elements(ticks));
    group.bench_function("trajectory_trial_passive_sg_full", |b| {
        b.iter(|| {
            let mut op = fresh.clone();
            run_trial(&setup, &mut op, None)
        })
    });
    // Baseline: the same number of ticks of controller + device only, with a constant
    // hand force along the path.
    group.bench_function("trajectory_controller_and_device_only", |b| {
        b.iter(|| {
            let mut s = template.clone();
            for _ in 0..ticks {
                let master = MasterSample {
                    position: s.device.position(),
                    velocity: s.device.velocity(),
                };
                let out = s.controller.tick(&master, s.dt);
                let hand = path.tangent(out.field.s).as_ref() * 0.1;
                s.device.step(&(out.force + hand), s.dt, s.substeps);
            }
            s.device.position()
        })
    });
    group.finish();

    let mut group = c.benchmark_group("experiment");
    group.sample_size(10);
    let spec = ExperimentSpec {
        kind: ExperimentKind::SpeedMatching,
        config,
        subjects: 8,
        trials: 10,
        seed: 1,
        guide: None,
        work_dir: dir.clone(),
        traced_subjects: 0,
        conditions: None,
        all_traces: false,
    };
    group.bench_function("speed_matching_8_subjects_1_thread", |b| {
        b.iter(|| run_experiment(&spec, 1, &|_, _| {}).unwrap().rows.len())
    });
    group.finish();
}

criterion_group!(benches, closed_loop);
criterion_main!(benches);
