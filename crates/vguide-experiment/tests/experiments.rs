//! The claims, run on the model's own mechanics: with speed guidance the passive
//! and active fixtures beat freehand in the trajectory test, Err falls over trials, a zero
//! learning rate removes that trend, the circle converges within a trial, and results do
//! not depend on the number of threads.

use std::path::PathBuf;

use vguide_experiment::config::{ExperimentConfig, set_key};
use vguide_experiment::report::{ConditionSummary, summarise};
use vguide_experiment::{ExperimentKind, ExperimentSpec, run_experiment};

fn work_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vguide-exp-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn spec(kind: ExperimentKind, sets: &[(&str, f64)], name: &str) -> ExperimentSpec {
    let mut table = ExperimentConfig::default_table();
    for (k, v) in sets {
        set_key(&mut table, k, *v).unwrap();
    }
    ExperimentSpec {
        kind,
        config: ExperimentConfig::from_table(table, std::path::Path::new("test")).unwrap(),
        subjects: 8,
        trials: 10,
        seed: 7,
        guide: None,
        work_dir: work_dir(name),
        traced_subjects: 0,
        conditions: None,
        all_traces: false,
    }
}

fn run(spec: &ExperimentSpec) -> Vec<ConditionSummary> {
    let outcome = run_experiment(spec, 0, &|_, _| {}).unwrap();
    assert!(
        outcome.rows.iter().all(|r| r.metrics.completed),
        "every trial completes"
    );
    summarise(&outcome, spec.seed)
}

fn get<'a>(s: &'a [ConditionSummary], name: &str) -> &'a ConditionSummary {
    s.iter().find(|c| c.condition == name).unwrap()
}

#[test]
fn trajectory_speed_guidance_beats_freehand_and_learning_drives_the_trend() {
    let learning = run(&spec(ExperimentKind::Trajectory, &[], "traj"));
    for name in ["passive+sg", "active+sg"] {
        let c = get(&learning, name);
        let d = c.vs_freehand.unwrap();
        assert!(
            d.below_zero(),
            "{name}: paired Err − freehand {:.5} [{:.5}, {:.5}] must lie below zero",
            d.mean,
            d.lo,
            d.hi
        );
        let l = c.learning_slope;
        assert!(
            l.below_zero(),
            "{name}: Err slope {:.6} [{:.6}, {:.6}] per trial must lie below zero",
            l.mean,
            l.lo,
            l.hi
        );
    }

    // The same subjects, nothing learnt between trials: the trend goes.
    let frozen = run(&spec(
        ExperimentKind::Trajectory,
        &[("operator.learning_rate", 0.0)],
        "traj-frozen",
    ));
    for name in ["passive+sg", "active+sg"] {
        let with = get(&learning, name).learning_slope.mean;
        let without = get(&frozen, name).learning_slope;
        assert!(
            without.mean.abs() < 0.1 * with.abs(),
            "{name}: frozen slope {:.6} not small beside {with:.6}",
            without.mean
        );
    }
    // Freehand with haptics only has nothing to learn from: its own speed.
    let free = get(&learning, "freehand").learning_slope.mean;
    let guided = get(&learning, "passive+sg").learning_slope.mean;
    assert!(
        free.abs() < 0.2 * guided.abs(),
        "freehand slope {free} vs guided {guided}"
    );
}

#[test]
fn circle_speed_converges_to_the_profile_within_a_trial() {
    let s = run(&spec(ExperimentKind::Circle, &[], "circle"));
    let guided = get(&s, "passive+sg");
    assert!(
        guided.within_trial_change.below_zero(),
        "last-lap − first-lap Err {:?} must lie below zero",
        guided.within_trial_change
    );
    assert!(guided.vs_freehand.unwrap().below_zero());
    // Freehand, haptics only, converges far less (it only learns its own speed).
    let free = get(&s, "freehand").within_trial_change.mean;
    assert!(
        free.abs() < 0.3 * guided.within_trial_change.mean.abs(),
        "freehand change {free}"
    );
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let mut sp = spec(ExperimentKind::SpeedMatching, &[], "threads");
    sp.subjects = 3;
    sp.trials = 3;
    let one = run_experiment(&sp, 1, &|_, _| {}).unwrap();
    let two = run_experiment(&sp, 2, &|_, _| {}).unwrap();
    assert_eq!(one.rows, two.rows);
    // And a different seed gives different subjects.
    sp.seed += 1;
    let other = run_experiment(&sp, 2, &|_, _| {}).unwrap();
    assert_ne!(one.rows, other.rows);
}

#[test]
fn bad_settings_name_the_key_and_range() {
    let mut table = ExperimentConfig::default_table();
    let e = set_key(&mut table, "k_nonsense", 1.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("k_nonsense"), "{e}");
    let e = set_key(&mut table, "fixture.k_nonsense", 1.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("fixture.k_nonsense"), "{e}");
    set_key(&mut table, "protocol.bin_length", 5.0).unwrap();
    let e = ExperimentConfig::from_table(table, std::path::Path::new("cfg.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("cfg.toml")
            && e.contains("protocol.bin_length = 5")
            && e.contains("[0.0001, 0.1]"),
        "{e}"
    );
    let mut sp = spec(ExperimentKind::SpeedMatching, &[], "bad");
    sp.subjects = 0;
    let e = run_experiment(&sp, 1, &|_, _| {}).unwrap_err().to_string();
    assert!(e.contains("--subjects = 0"), "{e}");
}
