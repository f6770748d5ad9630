//! A sweep over fixture gains runs the freehand condition once and takes its trials from
//! there at every other grid point, and familiarises each block once per family of points
//! that differ only in gains no familiarisation reads (`k_sv`). That must change nothing:
//! each point's summary equals the summary of the same experiment run in full on its own.

use vguide_experiment::config::{ExperimentConfig, freehand_ignores, set_key, set_string};
use vguide_experiment::report::summarise;
use vguide_experiment::sweep::{parse_axis, run_sweep};
use vguide_experiment::{
    Condition, ExperimentKind, ExperimentSpec, Familiarised, Reuse, SpecOptions, run_experiment,
    run_experiment_reusing,
};

/// The experiment defaults as a config table (what `vguide` starts from with no file).
fn defaults() -> toml::Table {
    vguide_experiment::config::load_with_overrides(None, &[]).unwrap()
}

fn spec(out: &str) -> ExperimentSpec {
    spec_from(out, defaults())
}

fn spec_from(out: &str, table: toml::Table) -> ExperimentSpec {
    let options = SpecOptions {
        kind: ExperimentKind::Circle,
        config_file: None,
        subjects: 2,
        trials: 2,
        seed: 5,
        guide: None,
        out: std::env::temp_dir().join(out),
        conditions: None,
        replace: true,
    };
    ExperimentSpec::new(&options, table).unwrap()
}

/// The grid's points (k_τ, 5) and (k_τ, 30) share their familiarised operators, since
/// neutral familiarisation runs the passive fixture without speed guidance.
#[test]
fn a_sweep_point_with_reused_freehand_trials_and_familiarisation_equals_its_full_run() {
    let base = spec("vguide-test-sweep-reuse");
    let axes = [
        parse_axis("k_tau=0.2:0.8:2").unwrap(),
        parse_axis("k_sv=5:30:2").unwrap(),
    ];
    let points = run_sweep(&base, &defaults(), &axes, 2, &|_, _| {}, None).unwrap();
    assert_eq!(points.len(), 4);
    for point in &points {
        let mut table = defaults();
        for (axis, v) in axes.iter().zip(&point.values) {
            set_key(&mut table, &axis.key, *v).unwrap();
        }
        let mut config =
            ExperimentConfig::from_table(table, std::path::Path::new("point")).unwrap();
        config.protocol.retention_trials = 0;
        let full = ExperimentSpec {
            config,
            traced_subjects: 0,
            ..base.clone()
        };
        let alone = summarise(&run_experiment(&full, 2, &|_, _| {}).unwrap(), full.seed);
        assert_eq!(
            point.summary.as_ref().unwrap(),
            &alone,
            "at {:?}",
            point.values
        );
    }
}

#[test]
fn only_fixture_gains_freehand_never_reads_are_reused() {
    for key in ["k_tau", "fixture.k_sv", "k_pf", "speed_filter_hz"] {
        assert!(freehand_ignores(key), "{key}");
    }
    // k_c shapes the field the freehand metrics read; the coupling and the rest are not
    // fixture gains at all.
    for key in [
        "k_c",
        "fixture.k_c",
        "stiffness",
        "coupling.k_tau",
        "operator.k_tau",
        "nonsense",
    ] {
        assert!(!freehand_ignores(key), "{key}");
    }
}

#[test]
fn only_gains_no_familiarisation_reads_share_the_familiarised_operators() {
    // Neutral familiarisation: the circle's passive+sg familiarises without guidance.
    let neutral = spec("vguide-test-familiar-neutral");
    for key in [
        "k_sv",
        "fixture.k_sv",
        "k_delta_min",
        "k_delta_max",
        "speed_filter_hz",
    ] {
        assert!(neutral.familiarisation_ignores(key), "{key}");
    }
    for key in [
        "k_tau",
        "k_v",
        "k_c",
        "stiffness",
        "operator.k_tau",
        "nonsense",
    ] {
        assert!(!neutral.familiarisation_ignores(key), "{key}");
    }
    // Familiarised on the condition itself, the speed gains are read.
    let mut table = defaults();
    set_string(&mut table, "protocol", "familiarisation", "condition");
    let itself = spec_from("vguide-test-familiar-condition", table);
    for key in ["k_sv", "k_delta_min", "speed_filter_hz", "k_tau"] {
        assert!(!itself.familiarisation_ignores(key), "{key}");
    }
    // The active fixture's familiarisation (the plain proxy) reads none of its gains.
    let mut active = spec("vguide-test-familiar-active");
    active.conditions = Some(vguide_experiment::Condition::parse_list("active+sg").unwrap());
    for key in ["k_pf", "f_push", "k_sv", "k_tau"] {
        assert!(active.familiarisation_ignores(key), "{key}");
    }
}

/// Grid points run side by side on the sweep's threads; whatever their number, the points
/// come back in grid order (the first axis slowest) with the same summaries, and the
/// progress counts every point once.
#[test]
fn a_sweep_gives_the_same_points_in_grid_order_on_any_number_of_threads() {
    let base = spec("vguide-test-sweep-threads");
    // The first grid reuses freehand's trials (its axes are gains freehand never reads);
    // the second cannot (freehand's metrics read k_c), so every point runs in parallel.
    for axes in [
        ["k_tau=0.2:0.8:2", "k_sv=5:30:2"],
        ["k_c=100:400:2", "k_sv=5:30:2"],
    ] {
        let axes: Vec<_> = axes.iter().map(|a| parse_axis(a).unwrap()).collect();
        let runs: Vec<_> = [1, 3]
            .into_iter()
            .map(|threads| {
                let seen = std::sync::Mutex::new(Vec::new());
                let record = |done: usize, total: usize| seen.lock().unwrap().push((done, total));
                let points = run_sweep(&base, &defaults(), &axes, threads, &record, None).unwrap();
                let mut seen = seen.into_inner().unwrap();
                seen.sort();
                assert_eq!(seen, (1..=4).map(|d| (d, 4)).collect::<Vec<_>>());
                points
            })
            .collect();
        for (i, (one, three)) in runs[0].iter().zip(&runs[1]).enumerate() {
            let grid = vec![axes[0].values[i / 2], axes[1].values[i % 2]];
            assert_eq!((one.index, &one.values), (i, &grid));
            assert_eq!((three.index, &three.values), (i, &grid));
            assert!(one.summary.is_ok(), "{:?}", one.summary);
            assert_eq!(one.summary, three.summary, "at {grid:?}");
        }
    }
}

/// `spec` run on one thread with `store` for its familiarised operators.
fn run_with_store(
    spec: &ExperimentSpec,
    store: &Familiarised,
) -> Result<vguide_experiment::ExperimentOutcome, vguide_experiment::ExperimentError> {
    let reuse = Reuse {
        freehand: None,
        familiarised: Some(store),
    };
    run_experiment_reusing(spec, 1, &|_, _| {}, reuse)
}

/// A store of familiarised operators made for another spec (a subject or a condition
/// fewer) is refused with an error naming the block it does not hold, not read past its
/// end or at another block's place.
#[test]
fn a_familiarisation_store_of_another_spec_is_an_error() {
    let full = spec("vguide-test-familiar-store");
    let one = ExperimentSpec {
        subjects: 1,
        ..full.clone()
    };
    let freehand_only = ExperimentSpec {
        conditions: Some(vec![Condition::FREEHAND]),
        ..full.clone()
    };
    // Subject 2 is not in the first store; in the second, subject 1's passive+sg would sit
    // where subject 2's freehand does.
    for (store_spec, missing) in [
        (&one, "block 2 / freehand"),
        (&freehand_only, "block 1 / passive+sg"),
    ] {
        let store = Familiarised::for_spec(store_spec);
        let message = run_with_store(&full, &store)
            .expect_err(missing)
            .to_string();
        assert!(message.contains(missing), "{message}");
    }
    // The store's own spec runs from it, filling it the first time and reading it the
    // second, and gives what a run without it gives.
    let store = Familiarised::for_spec(&one);
    let without = run_experiment(&one, 1, &|_, _| {}).unwrap();
    for _ in 0..2 {
        assert_eq!(run_with_store(&one, &store).unwrap().rows, without.rows);
    }
}
