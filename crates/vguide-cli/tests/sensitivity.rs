//! `vguide experiment --sensitivity` as a user runs it.

mod common;
use common::{ok, vguide};

fn scratch(name: &str) -> std::path::PathBuf {
    common::scratch_in("cli-sens", name)
}

/// `--sensitivity` on the trajectory test: the nominal study is untouched, every model
/// has its row under both familiarisation forms, summary.md says which claims are robust,
/// and a bad option is refused before anything is written.
#[test]
fn sensitivity_reports_every_claim_over_every_model() {
    let (plain, robust) = (scratch("sens-plain"), scratch("sens"));
    let args = |d: &std::path::Path| -> Vec<String> {
        [
            "experiment",
            "trajectory",
            "--subjects",
            "2",
            "--trials",
            "3",
            "-q",
            "--out",
            d.to_str().unwrap(),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let run = |a: &[String]| vguide(&a.iter().map(String::as_str).collect::<Vec<_>>());
    ok(&run(&args(&plain)));
    let mut with = args(&robust);
    with.extend(["--sensitivity", "--lhs-samples", "3"].map(String::from));
    let out = run(&with);
    ok(&out);
    assert_eq!(
        std::fs::read(plain.join("results.csv")).unwrap(),
        std::fs::read(robust.join("results.csv")).unwrap(),
        "the nominal study does not change"
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("Robustness to the operator model"),
        "{stdout}"
    );
    let md = std::fs::read_to_string(robust.join("summary.md")).unwrap();
    assert!(md.contains("## Robustness to the operator model"), "{md}");
    for claim in [
        "speed guidance lowers Err",
        "Err falls over trials",
        "changes little",
    ] {
        let rows = md
            .lines()
            .filter(|l| l.starts_with("| ") && l.contains(claim));
        assert_eq!(
            rows.count(),
            2,
            "{claim}: a row per familiarisation form\n{md}"
        );
        let verdict = md
            .lines()
            .find(|l| l.starts_with("- **") && l.contains(claim))
            .unwrap_or_else(|| panic!("no verdict for {claim}\n{md}"));
        assert!(
            verdict.contains("**Robust**") || verdict.contains("**Hangs on the model**"),
            "{verdict}"
        );
    }
    let mut reader = csv::Reader::from_path(robust.join("sensitivity.csv")).unwrap();
    let headers = reader.headers().unwrap().clone();
    assert_eq!(headers.len(), 3 + 12 + 3 * 4);
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 2 * (1 + 24 + 3));
    for form in ["neutral", "condition"] {
        let of: Vec<_> = rows.iter().filter(|r| &r[2] == form).collect();
        assert_eq!(of.len(), 1 + 24 + 3, "{form}");
        // The nominal model scales nothing; a one-at-a-time model scales one key.
        assert!(
            of[0].iter().skip(3).take(12).all(|f| f == "1"),
            "{:?}",
            of[0]
        );
        assert_eq!(
            of[1].iter().skip(3).take(12).filter(|f| *f != "1").count(),
            1
        );
        for r in &of {
            for c in 0..3 {
                let (m, lo, hi): (f64, f64, f64) = (
                    r[15 + 4 * c].parse().unwrap(),
                    r[16 + 4 * c].parse().unwrap(),
                    r[17 + 4 * c].parse().unwrap(),
                );
                assert!(lo <= m && m <= hi, "{r:?}");
            }
        }
    }

    let bad = scratch("sens-bad").join("out");
    for (flag, value, says) in [
        ("--lhs-samples", "1", "[2, 1000]"),
        ("--sensitivity-span", "1.2", "(0, 0.9]"),
    ] {
        let mut a = args(&bad);
        a.extend(["--sensitivity", flag, value].map(String::from));
        let out = run(&a);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success());
        assert!(
            err.contains(flag) && err.contains(value) && err.contains(says),
            "{err}"
        );
        assert!(!bad.exists(), "nothing written for {flag} {value}");
    }
}
