//! docs/run.md's `vguide run --guide out/guide.json --fixture active --duration 20`, on a
//! guide made as the README makes one (a line here, to be short): the simulated operator
//! reaches the guide's end, and the session ends there, without a fault, before its 20 s.

mod common;

fn run(args: &[&str]) -> String {
    let out = common::vguide(args);
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "vguide {args:?}: {text}");
    text
}

#[test]
fn a_guided_active_session_ends_at_the_guides_end_without_a_fault() {
    let dir = common::scratch_in("run-guide", "end");
    let (demo, guide, log) = (
        dir.join("demo.csv"),
        dir.join("guide.json"),
        dir.join("s.mcap"),
    );
    run(&[
        "demo",
        "synth",
        "--shape",
        "line",
        "--size",
        "0.03",
        "--out",
        demo.to_str().unwrap(),
    ]);
    run(&[
        "demo",
        "import",
        demo.to_str().unwrap(),
        "--out",
        guide.to_str().unwrap(),
    ]);
    let text = run(&[
        "run",
        "--guide",
        guide.to_str().unwrap(),
        "--fixture",
        "active",
        "--duration",
        "20",
        "--realtime",
        "off",
        "--log",
        log.to_str().unwrap(),
    ]);
    println!("{text}");
    assert!(text.contains("stopped: path end reached"), "{text}");
    assert!(text.contains("fault: none"), "{text}");
    let ticks: f64 = text
        .split("session: ")
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no tick count in {text}"));
    assert!(ticks < 20_000.0, "ended before the duration: {ticks} ticks");
    let summary = run(&["log", "summary", log.to_str().unwrap()]);
    assert!(
        summary.contains("Err (eq. 23)") && summary.contains("|v| - v_d"),
        "{summary}"
    );
}
