//! The sensitivity analysis: its designs (one at a time, a Latin hypercube checked for
//! its stratification), the claims evaluated on outcomes built by hand with known
//! effects, Wilson intervals against their closed form, and a small run end to end in
//! which each familiarisation form really changes the trials.

use vguide_experiment::config::{Familiarisation, set_key};
use vguide_experiment::robustness::{Fraction, summarise};
use vguide_experiment::sensitivity::{self, Claim, Design, KEYS, Options, evaluate};
use vguide_experiment::{
    Condition, ExperimentConfig, ExperimentKind, ExperimentOutcome, ExperimentSpec, TrialMetrics,
    TrialRow, run_experiment,
};
use vguide_sim::operator::{Population, Spread};

#[test]
fn the_hypercube_puts_one_point_in_every_stratum_of_every_key() {
    let (n, span) = (17, 0.5);
    let points = sensitivity::latin_hypercube(n, span, 9);
    assert_eq!(points.len(), n);
    for key in 0..KEYS {
        let mut seen = vec![0; n];
        for p in &points {
            let f = p[key];
            assert!((1.0 - span..=1.0 + span).contains(&f), "factor {f}");
            let stratum = (((f - (1.0 - span)) / (2.0 * span)) * n as f64).floor() as usize;
            seen[stratum.min(n - 1)] += 1;
        }
        assert!(seen.iter().all(|c| *c == 1), "key {key}: strata {seen:?}");
    }
    // Keys are permuted independently: not every key in the same order.
    let order = |k: usize| {
        let mut idx: Vec<usize> = (0..n).collect();
        idx.sort_by(|a, b| points[*a][k].total_cmp(&points[*b][k]));
        idx
    };
    assert!((1..KEYS).any(|k| order(k) != order(0)));
}

#[test]
fn models_are_nominal_then_each_key_down_and_up_then_the_hypercube() {
    let options = Options {
        span: 0.3,
        lhs_samples: 5,
    };
    let models = sensitivity::models(&options, 1);
    assert_eq!(models.len(), 1 + 2 * KEYS + 5);
    assert_eq!(models[0].design, Design::Nominal);
    assert_eq!(models[0].factors, [1.0; KEYS]);
    for key in 0..KEYS {
        for (j, factor) in [0.7, 1.3].into_iter().enumerate() {
            let m = &models[1 + 2 * key + j];
            assert_eq!(m.design, Design::OneAtATime { key, factor });
            for (i, f) in m.factors.iter().enumerate() {
                assert_eq!(*f, if i == key { factor } else { 1.0 });
            }
        }
    }
    assert!(
        models[1 + 2 * KEYS..]
            .iter()
            .all(|m| matches!(m.design, Design::Latin { .. }))
    );
}

#[test]
fn a_scaled_population_draws_scaled_subjects() {
    let base = Population {
        hand_stiffness: Spread::Fixed(200.0),
        learning_rate: Spread::Uniform([0.2, 0.2]),
        initial_speed_offset: Spread::Fixed(0.2),
        ..Population::default()
    };
    let mut factors = [1.0; KEYS];
    factors[0] = 1.5; // hand_stiffness
    factors[10] = 0.5; // learning_rate
    factors[11] = 0.5; // initial_speed_offset
    let p = base.scaled(&factors).draw(0.1, 4).unwrap();
    assert_eq!(p.hand_stiffness, 300.0);
    assert_eq!(p.learning_rate, 0.1);
    assert!((p.initial_speed - 0.1 * 1.1).abs() < 1e-15);
    assert_eq!(Population::KEYS[0], "hand_stiffness");
    assert_eq!(Population::KEYS[10], "learning_rate");
}

#[test]
fn wilson_intervals_match_their_closed_form() {
    // 10/20: p = 0.5, z² = 3.8415; centre 0.5, half = z·sqrt(0.0125 + 0.0024)/1.1921.
    let f = Fraction::wilson(10, 20);
    assert!(
        (f.lo - 0.2993).abs() < 1e-4 && (f.hi - 0.7007).abs() < 1e-4,
        "{f:?}"
    );
    // 0/20: lower bound 0, upper z²/(n + z²) = 0.1611.
    let f = Fraction::wilson(0, 20);
    assert_eq!(f.lo, 0.0);
    assert!((f.hi - 0.1611).abs() < 1e-4, "{f:?}");
    let f = Fraction::wilson(20, 20);
    assert!((f.lo - 0.8389).abs() < 1e-4 && f.hi == 1.0, "{f:?}");
}

fn row(subject: usize, condition: &'static str, trial: usize, err: f64) -> TrialRow {
    TrialRow {
        subject,
        condition,
        trial,
        profile: "p".into(),
        metrics: TrialMetrics {
            err,
            rms_speed_err: 0.0,
            mean_path_dev: 0.0,
            max_path_dev: 0.0,
            duration: 1.0,
            completed: true,
            err_first_lap: err,
            err_last_lap: err,
        },
    }
}

/// Subjects whose freehand Err is `base`, passive `passive × base`, and passive+sg
/// `guided × base` falling by `fall` per trial (relative), over 6 trials.
fn outcome(passive: f64, guided: f64, fall: f64) -> ExperimentOutcome {
    let mut rows = Vec::new();
    for s in 1..=8 {
        let base = 1e-3 * (1.0 + 0.1 * s as f64);
        for t in 1..=6 {
            let wiggle = 1.0 + 0.01 * ((s * 7 + t * 3) % 5) as f64;
            rows.push(row(s, "freehand", t, base * wiggle));
            rows.push(row(s, "passive", t, passive * base * wiggle));
            let trend = 1.0 - fall * (t as f64 - 3.5);
            rows.push(row(s, "passive+sg", t, guided * base * trend));
        }
    }
    ExperimentOutcome {
        kind: ExperimentKind::Trajectory,
        conditions: Condition::parse_list("passive,passive+sg").unwrap(),
        rows,
        retention: Vec::new(),
        fading: Vec::new(),
        traces: Vec::new(),
        guide: None,
    }
}

#[test]
fn claims_hold_and_fail_as_the_built_outcomes_say() {
    let built = outcome(1.02, 0.6, 0.05);
    let c = evaluate(&built, 1);
    assert!(c.iter().all(|r| r.holds), "{c:?}");
    // Effects are relative: the mean paired difference over passive's mean Err is the
    // ratio of the two conditions' mean Err, less one; the slope is −0.05 of the mean per
    // trial.
    let mean_of = |name: &str| {
        let v: Vec<f64> = built
            .rows
            .iter()
            .filter(|r| r.condition == name)
            .map(|r| r.metrics.err)
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let ratio = mean_of("passive+sg") / mean_of("passive") - 1.0;
    assert!(
        (c[0].effect.mean - ratio).abs() < 1e-12,
        "{:?} vs {ratio}",
        c[0]
    );
    assert!((ratio - (0.6 / 1.02 / 1.02 - 1.0)).abs() < 0.005, "{ratio}");
    assert!((c[1].effect.mean + 0.05).abs() < 1e-9, "{:?}", c[1]);
    assert!((c[2].effect.mean - 0.02).abs() < 1e-9, "{:?}", c[2]);

    let c = evaluate(&outcome(1.3, 1.4, -0.02), 1);
    assert!(c.iter().all(|r| !r.holds), "{c:?}");
    // "Changes little" fails on either side of ±10%.
    assert!(!evaluate(&outcome(0.85, 0.6, 0.05), 1)[2].holds);
    assert!(evaluate(&outcome(0.95, 0.6, 0.05), 1)[2].holds);
}

fn spec(name: &str) -> ExperimentSpec {
    let mut table = ExperimentConfig::default_table();
    set_key(&mut table, "protocol.retention_trials", 1.0).unwrap();
    let dir = std::env::temp_dir().join(format!("vguide-sens-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    ExperimentSpec {
        kind: ExperimentKind::SpeedMatching,
        config: ExperimentConfig::from_table(table, std::path::Path::new("test")).unwrap(),
        subjects: 3,
        trials: 3,
        seed: 5,
        guide: None,
        work_dir: dir,
        traced_subjects: 0,
        conditions: None,
        all_traces: false,
    }
}

#[test]
fn familiarisation_on_the_condition_changes_guided_trials_only() {
    let neutral = run_experiment(&spec("neutral"), 0, &|_, _| {}).unwrap();
    let mut s = spec("condition");
    s.config.protocol.familiarisation = Familiarisation::Condition;
    let condition = run_experiment(&s, 0, &|_, _| {}).unwrap();
    for (a, b) in neutral.rows.iter().zip(&condition.rows) {
        // A condition without speed guidance is its own neutral form.
        let guided = a.condition.ends_with("+sg");
        assert_eq!(
            guided,
            a.metrics != b.metrics,
            "{} trial {}",
            a.condition,
            a.trial
        );
    }
}

#[test]
fn a_small_analysis_runs_every_model_under_both_forms() {
    let s = spec("run");
    let options = Options {
        span: 0.5,
        lhs_samples: 2,
    };
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let out = sensitivity::run(&s, &options, None, 0, &|_, total| {
        calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        assert_eq!(total, sensitivity::total_trials(&s, &options));
    })
    .unwrap();
    let models = 1 + 2 * KEYS + 2;
    assert_eq!(out.results.len(), 2 * models);
    assert_eq!(calls.into_inner(), 2 * models * 3 * 3 * 3);
    assert!(
        out.results[..models]
            .iter()
            .all(|r| r.familiarisation == Familiarisation::Neutral)
    );
    // The summary counts what the results say, claim by claim.
    let summary = summarise(&out);
    assert_eq!(summary.len(), 2 * Claim::ALL.len());
    for c in &summary {
        let index = Claim::ALL.iter().position(|x| *x == c.claim).unwrap();
        let held = out
            .results
            .iter()
            .filter(|r| r.familiarisation == c.familiarisation && r.model.design.kind() == "oat")
            .filter(|r| r.claims[index].holds)
            .count();
        assert_eq!(c.one_at_a_time.k, held);
        assert_eq!(c.one_at_a_time.n, 2 * KEYS);
        assert_eq!(c.broken_by.len() + c.held_by.len(), 2 * KEYS);
    }
    // A bad option is refused before anything runs.
    let bad = Options {
        span: 1.5,
        lhs_samples: 2,
    };
    let err = sensitivity::run(&s, &bad, None, 0, &|_, _| panic!("ran")).unwrap_err();
    assert!(err.to_string().contains("--sensitivity-span"), "{err}");
}
