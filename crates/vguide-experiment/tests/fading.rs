//! The `fading` condition and the retention block. Checked against the schedule's rule
//! replayed here on the trials' own Err, and by running the same study with and without
//! a retention block: training is untouched by what comes after it.

use vguide_experiment::config::set_key;
use vguide_experiment::{
    Condition, ExperimentConfig, ExperimentKind, ExperimentSpec, run_experiment,
};

fn spec(retention: f64, name: &str) -> ExperimentSpec {
    let mut table = ExperimentConfig::default_table();
    set_key(&mut table, "protocol.retention_trials", retention).unwrap();
    let dir = std::env::temp_dir().join(format!("vguide-fading-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    ExperimentSpec {
        kind: ExperimentKind::Trajectory,
        config: ExperimentConfig::from_table(table, std::path::Path::new("test")).unwrap(),
        subjects: 6,
        trials: 8,
        seed: 3,
        guide: None,
        work_dir: dir,
        traced_subjects: 0,
        conditions: Some(Condition::parse_list("passive+sg,fading").unwrap()),
        all_traces: false,
    }
}

#[test]
fn the_fading_level_follows_its_rule_on_the_trials_own_err() {
    let outcome = run_experiment(&spec(2.0, "rule"), 0, &|_, _| {}).unwrap();
    assert_eq!(outcome.fading.len(), 6 * 8, "a level per fading trial");
    let (step, threshold) = (0.25, 1.0);
    for subject in 1..=6 {
        let rows: Vec<_> = outcome
            .rows
            .iter()
            .filter(|r| r.subject == subject && r.condition == "fading")
            .collect();
        let levels: Vec<f64> = outcome
            .fading
            .iter()
            .filter(|f| f.subject == subject)
            .map(|f| f.level)
            .collect();
        // Replayed: start at 1; down a step after a trial at or under the first's Err,
        // up a step after one above it.
        let mut level = 1.0;
        for (row, logged) in rows.iter().zip(&levels) {
            assert_eq!(*logged, level, "subject {subject} trial {}", row.trial);
            level = if row.metrics.err <= threshold * rows[0].metrics.err {
                f64::max(level - step, 0.0)
            } else {
                f64::min(level + step, 1.0)
            };
        }
        assert!(
            levels.iter().any(|l| *l < 1.0),
            "guidance faded for subject {subject}"
        );
    }
}

#[test]
fn retention_is_freehand_after_training_and_leaves_training_untouched() {
    let with = run_experiment(&spec(3.0, "with"), 0, &|_, _| {}).unwrap();
    let without = run_experiment(&spec(0.0, "without"), 0, &|_, _| {}).unwrap();
    assert_eq!(with.rows, without.rows, "training rows are identical");
    assert!(without.retention.is_empty());
    assert_eq!(
        with.retention.len(),
        6 * 3 * 3,
        "subjects × conditions × retention trials"
    );
    for r in &with.retention {
        assert!(
            (9..=11).contains(&r.trial),
            "numbered on from training: {}",
            r.trial
        );
        assert!(r.metrics.completed);
    }
    // summary.md reports it, with the fading schedule.
    let md = vguide_experiment::report::summary_markdown(
        &with,
        &vguide_experiment::report::summarise(&with, 3),
        "test",
        3,
    );
    assert!(
        md.contains("## Retention") && md.contains("| fading |"),
        "{md}"
    );
    assert!(
        md.contains("### Fading: the guidance level by trial"),
        "{md}"
    );
}
