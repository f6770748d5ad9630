//! `vguide experiment` and `vguide sweep` as a user runs them.

use std::path::PathBuf;
use std::process::Command;

mod common;
use common::{is_png, ok, vguide};

fn scratch(name: &str) -> PathBuf {
    common::scratch_in("cli-exp", name)
}

#[test]
fn speed_matching_writes_every_output_and_is_identical_across_thread_counts() {
    let (a, b) = (scratch("sm-1"), scratch("sm-2"));
    for (dir, threads) in [(&a, "1"), (&b, "2")] {
        let out = vguide(&[
            "experiment",
            "speed-matching",
            "--subjects",
            "8",
            "--threads",
            threads,
            "--out",
            dir.to_str().unwrap(),
        ]);
        ok(&out);
    }
    let ra = std::fs::read(a.join("results.csv")).unwrap();
    assert_eq!(
        ra,
        std::fs::read(b.join("results.csv")).unwrap(),
        "results.csv differs"
    );
    let text = String::from_utf8(ra).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with(
        "subject,condition,trial,profile,err,rms_speed_err,mean_path_dev,max_path_dev,duration"
    ));
    // 8 subjects x 5 conditions x 10 trials.
    assert_eq!(lines.count(), 400);
    let summary = std::fs::read_to_string(a.join("summary.md")).unwrap();
    for needle in [
        "## Table II",
        "| Condition | Speed guidance? | Mean Err",
        "| freehand | no |",
        "| passive | yes |",
        "| active | yes |",
        "## Paired comparison with freehand",
        "## Learning over trials",
        "vguide experiment speed-matching",
    ] {
        assert!(
            summary.contains(needle),
            "summary.md lacks {needle:?}:\n{summary}"
        );
    }
    for fig in [
        "fig4_speed_vs_position.png",
        "fig5_speed_vs_time.png",
        "learning_curves.png",
    ] {
        assert!(is_png(&a.join(fig)), "{fig} missing or not a PNG");
    }
}

#[test]
fn trajectory_writes_its_demonstration_and_accepts_a_guide() {
    let dir = scratch("traj");
    let d = dir.to_str().unwrap();
    ok(&vguide(&[
        "experiment",
        "trajectory",
        "--subjects",
        "2",
        "--trials",
        "2",
        "--out",
        d,
        "-q",
    ]));
    let guide = dir.join("demonstration.guide.json");
    assert!(guide.is_file());
    let again = scratch("traj-guide");
    ok(&vguide(&[
        "experiment",
        "trajectory",
        "--subjects",
        "2",
        "--trials",
        "2",
        "--guide",
        guide.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
        "-q",
    ]));
    // A relative --out, as a user types it, from another working directory.
    let cwd = scratch("traj-rel");
    let out = Command::new(env!("CARGO_BIN_EXE_vguide"))
        .args([
            "experiment",
            "trajectory",
            "--subjects",
            "1",
            "--trials",
            "1",
            "--out",
            "rel/dir",
            "-q",
        ])
        .current_dir(&cwd)
        .output()
        .unwrap();
    ok(&out);
    assert!(cwd.join("rel/dir/results.csv").is_file());
    // The same guide and seed: the same results.
    assert_eq!(
        std::fs::read(dir.join("results.csv")).unwrap(),
        std::fs::read(again.join("results.csv")).unwrap()
    );
}

/// The command: `--conditions ...,fading` gives the retention table in summary.md,
/// with a row per condition trained in, and the retention trials in retention.csv.
#[test]
fn fading_with_retention_writes_the_retention_table() {
    let dir = scratch("fading");
    ok(&vguide(&[
        "experiment",
        "trajectory",
        "--conditions",
        "passive+sg,fading",
        "--subjects",
        "4",
        "--trials",
        "6",
        "--out",
        dir.to_str().unwrap(),
        "-q",
    ]));
    let summary = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    println!("{summary}");
    for needle in [
        "## Retention",
        "| freehand |",
        "| passive+sg |",
        "| fading |",
        "### Fading: the guidance level by trial",
    ] {
        assert!(summary.contains(needle), "summary.md lacks {needle:?}");
    }
    let retention = std::fs::read_to_string(dir.join("retention.csv")).unwrap();
    // 4 subjects × 3 conditions × 3 retention trials, and the header.
    assert_eq!(retention.lines().count(), 1 + 4 * 3 * 3);
    let results = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    assert_eq!(results.lines().count(), 1 + 4 * 3 * 6);
}

/// A sweep cut into three shards and merged is byte-identical to the sweep run whole; a
/// merge missing a shard is refused and writes nothing.
#[test]
fn a_sharded_sweep_merges_into_the_unsharded_sweep_byte_for_byte() {
    let dir = scratch("shards");
    let grid = [
        "sweep",
        "--experiment",
        "circle",
        "--vary",
        "k_tau=0.25:1:3",
        "--vary",
        "k_sv=0:20:2",
        "--subjects",
        "2",
        "--trials",
        "2",
        "-q",
        "--out",
    ];
    let run = |out: &std::path::Path, extra: &[&str]| {
        let mut args = grid.to_vec();
        let out = out.to_str().unwrap().to_string();
        args.push(&out);
        args.extend_from_slice(extra);
        ok(&vguide(&args));
    };
    let whole = dir.join("whole");
    run(&whole, &[]);
    let shards: Vec<PathBuf> = (1..=3).map(|i| dir.join(format!("shard{i}"))).collect();
    for (i, shard) in shards.iter().enumerate() {
        run(shard, &["--shard", &format!("{}/3", i + 1)]);
        assert!(shard.join("shard.toml").is_file());
        assert!(
            !shard.join("sweep.png").exists(),
            "a shard draws no partial heat map"
        );
    }
    let merged = dir.join("merged");
    let paths: Vec<&str> = shards.iter().map(|p| p.to_str().unwrap()).collect();
    let mut args = vec!["sweep", "merge", "--out", merged.to_str().unwrap()];
    args.extend(&paths);
    ok(&vguide(&args));
    assert_eq!(
        std::fs::read(merged.join("sweep.csv")).unwrap(),
        std::fs::read(whole.join("sweep.csv")).unwrap()
    );
    assert!(is_png(&merged.join("sweep.png")));
    let partial = dir.join("partial");
    let out = vguide(&[
        "sweep",
        "merge",
        "--out",
        partial.to_str().unwrap(),
        paths[0],
        paths[2],
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("shard 2/3 is missing"),
        "{err}"
    );
    assert!(!partial.exists(), "nothing written");
}

/// `--traces` writes every subject's every trial, and tracing changes no result.
#[test]
fn traces_hold_every_trial_and_change_no_result() {
    let (plain, traced) = (scratch("untraced"), scratch("traced"));
    let args = |d: &std::path::Path| {
        let d = d.to_str().unwrap().to_string();
        [
            "experiment",
            "speed-matching",
            "--subjects",
            "2",
            "--trials",
            "2",
            "-q",
            "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([d])
        .collect::<Vec<String>>()
    };
    let run = |a: &[String]| ok(&vguide(&a.iter().map(String::as_str).collect::<Vec<_>>()));
    run(&args(&plain));
    let mut with = args(&traced);
    with.push("--traces".into());
    run(&with);
    assert_eq!(
        std::fs::read(plain.join("results.csv")).unwrap(),
        std::fs::read(traced.join("results.csv")).unwrap()
    );
    assert!(!plain.join("traces.csv").exists(), "only when asked");
    let mut reader = csv::Reader::from_path(traced.join("traces.csv")).unwrap();
    assert_eq!(
        reader.headers().unwrap().iter().collect::<Vec<_>>(),
        ["subject", "condition", "trial", "t", "s", "v", "v_d"]
    );
    let mut trials = std::collections::BTreeMap::<(String, String, String), Vec<f64>>::new();
    for row in reader.records() {
        let row = row.unwrap();
        let key = (row[0].to_string(), row[1].to_string(), row[2].to_string());
        trials.entry(key).or_default().push(row[3].parse().unwrap());
    }
    // 2 subjects × 5 conditions × 2 trials, each with its time increasing.
    assert_eq!(trials.len(), 2 * 5 * 2, "{:?}", trials.keys());
    assert!(
        trials
            .values()
            .all(|t| t.len() > 10 && t.windows(2).all(|w| w[1] > w[0]))
    );
}

/// A second study into the same folder is refused before anything is written, unless
/// `--force` is given.
#[test]
fn an_earlier_studys_results_are_not_overwritten_without_force() {
    let dir = scratch("again");
    let d = dir.to_str().unwrap();
    let args = [
        "experiment",
        "speed-matching",
        "--subjects",
        "2",
        "--trials",
        "2",
        "-q",
        "--out",
        d,
    ];
    ok(&vguide(&args));
    let results = dir.join("results.csv");
    let before = std::fs::read(&results).unwrap();
    std::fs::write(&results, b"an earlier study\n").unwrap();
    let out = vguide(&args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "refused");
    assert!(
        err.contains("--out") && err.contains("--force") && err.contains(d),
        "{err}"
    );
    assert_eq!(
        std::fs::read(&results).unwrap(),
        b"an earlier study\n",
        "untouched"
    );
    let mut forced = args.to_vec();
    forced.push("--force");
    ok(&vguide(&forced));
    assert_eq!(
        std::fs::read(&results).unwrap(),
        before,
        "replaced by the same study"
    );
}

#[test]
fn bad_input_exits_non_zero_and_names_the_problem() {
    let dir = scratch("bad");
    let d = dir.to_str().unwrap();
    let cases: [(&[&str], &str); 8] = [
        (
            &[
                "sweep",
                "--vary",
                "k_sv=0:5:2",
                "--shard",
                "4/3",
                "--out",
                d,
            ],
            "--shard = 4/3",
        ),
        (
            &[
                "experiment",
                "trajectory",
                "--conditions",
                "passive+sg,fadeing",
                "--out",
                d,
            ],
            "--conditions = fadeing",
        ),
        (
            &[
                "experiment",
                "trajectory",
                "--set",
                "protocol.fading_step=1.5",
                "--out",
                d,
            ],
            "protocol.fading_step",
        ),
        (
            &["experiment", "nonsense", "--out", d],
            "speed-matching, circle, trajectory",
        ),
        (
            &["experiment", "circle", "--subjects", "0", "--out", d],
            "--subjects = 0",
        ),
        (
            &["experiment", "circle", "--set", "k_bogus=1", "--out", d],
            "k_bogus",
        ),
        (
            &[
                "experiment",
                "circle",
                "--set",
                "operator.learning_rate=2",
                "--out",
                d,
            ],
            "operator.learning_rate",
        ),
        (
            &["sweep", "--vary", "k_sv=0:5", "--out", d],
            "start:stop:count",
        ),
    ];
    for (args, needle) in cases {
        let out = vguide(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} should fail");
        assert!(
            err.contains(needle),
            "{args:?}: stderr lacks {needle:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    }
    let cfg = dir.join("bad.toml");
    std::fs::write(&cfg, "[fixture]\nkind = \"active\"\n").unwrap();
    let out = vguide(&[
        "experiment",
        "circle",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        d,
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("bad.toml") && err.contains("fixture.kind"),
        "{err}"
    );
}

#[test]
fn sweep_writes_a_grid_and_a_heat_map() {
    let dir = scratch("sweep");
    let out = vguide(&[
        "sweep",
        "--experiment",
        "circle",
        "--vary",
        "k_tau=0.25:1:2",
        "--vary",
        "k_sv=0:20:2",
        "--subjects",
        "2",
        "--trials",
        "2",
        "--out",
        dir.to_str().unwrap(),
        "-q",
    ]);
    ok(&out);
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let mut lines = csv.lines();
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("fixture.k_tau,fixture.k_sv,condition,mean_err")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            vec![
                f[0].parse().unwrap(),
                f[1].parse().unwrap(),
                f[3].parse().unwrap(),
            ]
        })
        .collect();
    assert_eq!(rows.len(), 4);
    assert!(rows.iter().any(|r| r[0] == 0.25 && r[1] == 20.0));
    // Steeper speed guidance lowers Err on the circle at either k_tau.
    for tau in [0.25, 1.0] {
        let at = |ksv: f64| rows.iter().find(|r| r[0] == tau && r[1] == ksv).unwrap()[2];
        assert!(
            at(20.0) < at(0.0),
            "k_tau {tau}: Err at k_sv 20 {} vs 0 {}",
            at(20.0),
            at(0.0)
        );
    }
    assert!(is_png(&dir.join("sweep.png")));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("beat freehand"), "{stdout}");
}
