//! A real-time session with `[slave]` on the simulated device: the slave is driven every
//! tick and logged, at the configured scale.

mod common;

#[test]
fn a_session_drives_and_logs_the_slave_at_its_scale() {
    let dir = common::scratch_in("teleop", "run");
    let (h, rows) = common::session_rows(
        &dir,
        "[fixture]\nkind = \"passive\"\n[input]\nkind = \"tangent\"\nmagnitude = 0.1\n\
         [slave]\nscale = 0.25\n",
        "1.5",
    );
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let num = |r: &csv::StringRecord, name: &str| r[col(name)].parse::<f64>().unwrap();
    assert!(rows.len() > 1000, "{} ticks", rows.len());
    assert!(
        rows.iter()
            .all(|r| num(r, "xs_x").is_finite() && num(r, "xsd_y").is_finite())
    );
    // Without a tremor filter the set-point is the proxy's displacement at a quarter.
    let (first, last) = (&rows[0], &rows[rows.len() - 1]);
    for axis in ["x", "y"] {
        let proxy = num(last, &format!("xp_{axis}")) - num(first, &format!("xp_{axis}"));
        let set = num(last, &format!("xsd_{axis}")) - num(first, &format!("xsd_{axis}"));
        assert!(
            (set - 0.25 * proxy).abs() < 1e-9 + 1e-6 * proxy.abs(),
            "{axis}: {set} vs {proxy}"
        );
    }
    let moved =
        (num(last, "xm_x") - num(first, "xm_x")).hypot(num(last, "xm_y") - num(first, "xm_y"));
    assert!(moved > 0.02, "the master moved {moved} m");
}
