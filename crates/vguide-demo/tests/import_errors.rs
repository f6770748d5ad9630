//! Bad demonstrations are rejected with the line and value; duplicates are counted; units
//! convert.

use std::path::Path;

use vguide_demo::import::{Units, build_guide, read_demonstration_from};
use vguide_demo::{DemoError, ImportOptions};

fn read(text: &str, units: Units) -> Result<vguide_demo::import::Demonstration, DemoError> {
    read_demonstration_from(text.as_bytes(), Path::new("demo.csv"), units)
}

fn err(text: &str) -> String {
    read(text, Units::Metres).expect_err(text).to_string()
}

#[test]
fn bad_rows_name_their_line_and_value() {
    let e = err("t,x,y,z\n0,0,0,0\n0.01,0.001,0,0\n0.01,0.002,0,0\n");
    assert!(
        e.contains("demo.csv:4") && e.contains("0.01") && e.contains("must increase"),
        "{e}"
    );
    let e = err("t,x,y,z\n0,0,0,0\n0.01,0.001,0,0\n0.005,0.002,0,0\n");
    assert!(e.contains("demo.csv:4") && e.contains("0.005"), "{e}");
    let e = err("t,x,y,z\n0,0,0,0\n0.01,NaN,0,0\n");
    assert!(e.contains("demo.csv:3") && e.contains("finite"), "{e}");
    let e = err("t,x,y,z\n0,0,0,0\n0.01,inf,0,0\n");
    assert!(e.contains("demo.csv:3") && e.contains("inf"), "{e}");
    let e = err("t,x,y,z\n0,0,0,0\n0.01,abc,0,0\n");
    assert!(e.contains("demo.csv:3") && e.contains("abc"), "{e}");
    let e = err("t,x,y\n0,0,0\n");
    assert!(
        e.contains("demo.csv:1") && e.contains("missing column \\\"z\\\"")
            || e.contains("missing column \"z\""),
        "{e}"
    );
    let e = err("t,x,y,z\n0,0,0,0\n0.01,0.001,0\n");
    assert!(e.contains("demo.csv:3") && e.contains("\"z\""), "{e}");
}

#[test]
fn too_few_points_and_no_motion_are_rejected() {
    let e = err("t,x,y,z\n0,0,0,0\n0.01,0.001,0,0\n");
    assert!(
        e.contains("at least 3 distinct points") && e.contains("found 2"),
        "{e}"
    );
    let still: String = (0..100)
        .map(|i| format!("{},{},0,0\n", i as f64 * 0.01, 1e-5 * (i % 3) as f64))
        .collect();
    let demo = read(&format!("t,x,y,z\n{still}"), Units::Metres).unwrap();
    let e = build_guide(&demo, &ImportOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("never moves"), "{e}");
}

#[test]
fn a_motion_slower_than_the_pause_threshold_everywhere_is_an_error_not_a_panic() {
    // 2 mm/s for 10 s: it moves 2 cm, but never above the 5 mm/s pause threshold.
    let rows: String = (0..1000)
        .map(|i| format!("{},{},0,0\n", i as f64 * 0.01, i as f64 * 2e-5))
        .collect();
    let demo = read(&format!("t,x,y,z\n{rows}"), Units::Metres).unwrap();
    let e = build_guide(&demo, &ImportOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("--pause-speed"), "{e}");
    // With a lower threshold the same motion imports.
    let guide = build_guide(
        &demo,
        &ImportOptions {
            pause_speed: 0.001,
            ..ImportOptions::default()
        },
    )
    .unwrap();
    assert!(
        (guide.length_m - 0.01998).abs() < 5e-4,
        "{}",
        guide.length_m
    );
}

#[test]
fn exact_duplicates_are_dropped_and_counted_and_extra_columns_ignored() {
    let rows: String = (0..200)
        .flat_map(|i| {
            let row = format!("{},{},0,0,7\n", i as f64 * 0.01, i as f64 * 0.5);
            if i % 10 == 0 {
                vec![row.clone(), row]
            } else {
                vec![row]
            }
        })
        .collect();
    let demo = read(&format!("t,x,y,z,button\n{rows}"), Units::Millimetres).unwrap();
    assert_eq!(demo.duplicates_dropped, 20);
    assert_eq!(demo.t.len(), 200);
    // 0.5 mm per sample, converted to metres.
    assert!((demo.p[199][0] - 0.0995).abs() < 1e-12);
    let guide = build_guide(
        &demo,
        &ImportOptions {
            units: Units::Millimetres,
            ..ImportOptions::default()
        },
    )
    .unwrap();
    assert_eq!(guide.provenance.duplicates_dropped, 20);
    assert!((guide.length_m - 0.0995).abs() < 1e-3, "{}", guide.length_m);
    // A 0.05 m/s constant motion has no pauses.
    assert!(guide.pauses.is_empty());
}

#[test]
fn bad_options_are_named() {
    let bad = ImportOptions {
        pause_min_s: 0.0,
        ..ImportOptions::default()
    };
    assert!(
        bad.validate()
            .unwrap_err()
            .to_string()
            .contains("--pause-min")
    );
    let bad = ImportOptions {
        filter_order: 7,
        ..ImportOptions::default()
    };
    assert!(bad.validate().unwrap_err().to_string().contains("1 to 3"));
}
