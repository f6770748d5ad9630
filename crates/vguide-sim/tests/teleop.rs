//! Teleoperation through the proxy with the simulated slave: motion scaling in the steady
//! state, the tremor filter's attenuation (a Fourier fit at 10 Hz) and its stated lag for
//! slow motion, and a wall felt at the master as `force_scale` times the contact force,
//! without oscillation.

use std::path::Path as FsPath;

use vguide_core::path::Vector;
use vguide_core::stability::SampledDevice;
use vguide_core::stability::teleop::SlaveLoop;
use vguide_sim::input::HandInput;
use vguide_sim::runner::Record;
use vguide_sim::{Scenario, ScenarioConfig};

fn scenario(fixture: &str, slave: &str, duration: f64) -> Scenario {
    config(fixture, slave, duration, false).build().unwrap()
}

/// A force table along `direction`, sampled every millisecond.
fn table(duration: f64, direction: Vector, f: impl Fn(f64) -> f64) -> HandInput {
    let n = (duration * 1000.0) as usize + 1;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
    let f = t.iter().map(|&t| direction * f(t)).collect();
    HandInput::Table { t, f }
}

#[test]
fn a_slave_at_scale_0_2_moves_a_fifth_of_the_master() {
    let mut s = scenario(
        "kind = \"passive\"\nspeed_guidance = false",
        "scale = 0.2\nforce_scale = 1.0",
        3.0,
    );
    // 0.17 N along the line for 0.5 s, then the hand lets go: about 50 mm of travel.
    s.input = table(3.0, Vector::x(), |t| if t < 0.5 { 0.17 } else { 0.0 });
    let records = s.run_to_vec();
    let (first, last) = (records[0], records[records.len() - 1]);
    let master = last.xm.x - first.xm.x;
    let slave = last.slave.xs.x - first.slave.xs.x;
    assert!((0.045..0.055).contains(&master), "master moved {master} m");
    assert!(
        (slave / master - 0.2).abs() <= 0.2 * 0.02,
        "slave moved {slave} m for the master's {master} m: ratio {}",
        slave / master
    );
    assert!(
        last.vm.norm() < 1e-4 && last.slave.vs.norm() < 1e-4,
        "at rest"
    );
}

/// Least-squares fit of `a + b t + c sin(ωt) + d cos(ωt)`: returns `(a, b, amplitude)`.
fn fit(t: &[f64], y: &[f64], hz: f64) -> (f64, f64, f64) {
    let w = std::f64::consts::TAU * hz;
    let rows: Vec<[f64; 4]> = t
        .iter()
        .map(|&t| [1.0, t, (w * t).sin(), (w * t).cos()])
        .collect();
    let mut ata = nalgebra::Matrix4::<f64>::zeros();
    let mut aty = nalgebra::Vector4::<f64>::zeros();
    for (r, &y) in rows.iter().zip(y) {
        let r = nalgebra::Vector4::from_column_slice(r);
        ata += r * r.transpose();
        aty += r * y;
    }
    let c = ata.lu().solve(&aty).unwrap();
    (c[0], c[1], (c[2] * c[2] + c[3] * c[3]).sqrt())
}

#[test]
fn the_tremor_filter_takes_10_hz_out_and_lets_slow_motion_through_late_by_its_lag() {
    let mut s = scenario(
        "kind = \"passive\"\nspeed_guidance = false",
        "scale = 1.0\nforce_scale = 1.0\ntremor_filter_hz = 4.0",
        4.0,
    );
    let lag = s.slave.as_ref().unwrap().coupling().lag_s();
    assert!(
        (lag - 2.6131 / (std::f64::consts::TAU * 4.0)).abs() < 1e-4,
        "{lag}"
    );
    // A slow push of 0.02 N with 0.05 N of 10 Hz tremor on top.
    s.input = table(4.0, Vector::x(), |t| {
        0.02 + 0.05 * (std::f64::consts::TAU * 10.0 * t).sin()
    });
    let records: Vec<Record> = s.run_to_vec();
    let window: Vec<&Record> = records.iter().filter(|r| r.t >= 2.0).collect();
    let t: Vec<f64> = window.iter().map(|r| r.t).collect();
    let xp: Vec<f64> = window.iter().map(|r| r.xp.x).collect();
    let xs: Vec<f64> = window.iter().map(|r| r.slave.xs.x).collect();
    let (ap, bp, tremor_p) = fit(&t, &xp, 10.0);
    let (as_, bs, tremor_s) = fit(&t, &xs, 10.0);
    let db = 20.0 * (tremor_s / tremor_p).log10();
    assert!(tremor_p > 1e-5, "the proxy really trembles: {tremor_p} m");
    assert!(
        db <= -20.0,
        "slave 10 Hz motion only {db:.1} dB below the proxy's"
    );
    // Slow motion: the same speed, arriving late by the filter's lag plus the arm's own
    // (its damping over the spring's stiffness, 2/500 s).
    assert!(
        bp > 0.01 && (bs / bp - 1.0).abs() < 0.01,
        "speeds {bp} and {bs}"
    );
    let t_mid = 3.0;
    let delay = ((ap + bp * t_mid) - (as_ + bs * t_mid)) / bp;
    let expected = lag + 2.0 / 500.0;
    assert!(
        (delay - expected).abs() < 0.05 * expected,
        "slow motion late by {delay:.4} s, expected {expected:.4} s"
    );
}

#[test]
fn a_wall_is_felt_at_force_scale_times_the_contact_force_without_oscillation() {
    let force_scale = 0.5;
    let k_wall = 5000.0;
    let mut s = scenario(
        "kind = \"free\"",
        &format!(
            "scale = 1.0\nforce_scale = {force_scale}\nwall_point = [0.0, 0.0, -0.005]\n\
             wall_normal = [0.0, 0.0, 1.0]\nwall_stiffness = {k_wall}\nwall_damping = 5.0"
        ),
        4.0,
    );
    // The hand pushes down with force_scale × 1 N: 1 N of contact balances it.
    s.input = HandInput::Table {
        t: vec![0.0, 4.0],
        f: vec![Vector::z() * -force_scale; 2],
    };
    let records = s.run_to_vec();
    let end: Vec<&Record> = records.iter().filter(|r| r.t >= 3.0).collect();
    let contact = end.iter().map(|r| r.slave.fs.z).sum::<f64>() / end.len() as f64;
    // The device pushes the master back up, away from the wall.
    let felt = end.iter().map(|r| r.fcm.z).sum::<f64>() / end.len() as f64;
    assert!((contact - 1.0).abs() < 0.05, "contact {contact} N");
    assert!(
        (felt - force_scale * contact).abs() <= 0.05 * force_scale * contact,
        "felt {felt} N for {contact} N of contact"
    );
    // Penetration: never deeper than the wall's stiffness allows for the largest contact
    // force seen, and at rest 1 N / k.
    let deepest = records
        .iter()
        .map(|r| -0.005 - r.slave.xs.z)
        .fold(f64::NEG_INFINITY, f64::max);
    let largest = records.iter().map(|r| r.slave.fs.z).fold(0.0, f64::max);
    assert!(
        deepest <= largest / k_wall * 1.05 + 1e-9,
        "{deepest} m for {largest} N"
    );
    let rest_depth = -0.005 - end[end.len() - 1].slave.xs.z;
    assert!((rest_depth - contact / k_wall).abs() < 0.05 * contact / k_wall);
    // Nothing oscillates: still at the end, and the device port never gave out energy.
    assert!(
        end.iter()
            .all(|r| r.slave.vs.norm() < 1e-4 && r.vm.norm() < 1e-4)
    );
    let e_min = records
        .iter()
        .map(|r| r.e_obs)
        .fold(f64::INFINITY, f64::min);
    assert!(e_min >= -1e-6, "energy at the port {e_min} J");
}

/// The test scenario with `fixture` and `[slave]` as given, no hand (a test sets one),
/// and `unchecked` as given.
fn config(fixture: &str, slave: &str, duration: f64, unchecked: bool) -> ScenarioConfig {
    let text = format!(
        "[sim]\ndt = 0.001\nduration = {duration}\nsubsteps = 4\n[device]\nmass = 0.06\ndamping = 0.35\n\
         [coupling]\nstiffness = 200.0\nadmittance = 1.0\n[path]\nkind = \"line\"\nstart = [0.0, 0.0, 0.0]\n\
         end = [0.2, 0.0, 0.0]\n[speed]\nkind = \"constant\"\nvalue = 0.05\n[fixture]\n{fixture}\n\
         [input]\nkind = \"none\"\n[slave]\n{slave}\n"
    );
    let mut c =
        ScenarioConfig::from_toml_str(&text, FsPath::new("test"), FsPath::new(".")).unwrap();
    c.unchecked = unchecked;
    c
}

#[test]
fn the_reflection_warning_is_given_exactly_where_the_filtered_wall_oscillates() {
    // The wall of the test above, behind a 4 Hz tremor filter: its 104 ms lag sits in the
    // force loop. The check's estimate puts the limit at force_scale 0.044; the hand
    // pushes with force_scale × 1 N so that a settled contact is 1 N either way.
    for (force_scale, oscillates) in [(0.035, false), (0.06, true)] {
        let slave = format!(
            "scale = 1.0\nforce_scale = {force_scale}\ntremor_filter_hz = 4.0\n\
             wall_point = [0.0, 0.0, -0.005]\nwall_normal = [0.0, 0.0, 1.0]\n\
             wall_stiffness = 5000.0\nwall_damping = 5.0"
        );
        let mut s = config("kind = \"free\"", &slave, 12.0, false)
            .build()
            .unwrap();
        let warned = s
            .warnings
            .iter()
            .any(|w| w.contains("reflected force may oscillate"));
        s.input = HandInput::Table {
            t: vec![0.0, 12.0],
            f: vec![Vector::z() * -force_scale; 2],
        };
        let records = s.run_to_vec();
        let end = records.iter().filter(|r| r.t >= 9.0).map(|r| r.slave.fs.z);
        let (lo, hi) = end.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), f| {
            (lo.min(f), hi.max(f))
        });
        let swing = hi - lo;
        assert_eq!(
            swing > 0.1,
            oscillates,
            "force_scale {force_scale}: contact force {lo}..{hi} N over the last 3 s"
        );
        assert_eq!(
            warned, oscillates,
            "force_scale {force_scale}: {:?}",
            s.warnings
        );
    }
}

#[test]
fn an_unstable_second_spring_is_refused_with_its_limit_and_diverges_when_run() {
    // The default spring's damping (5 N·s/m) on the default arm (0.2 kg, 2 N·s/m): the
    // check's limit on the stiffness at 1 kHz, from the core's one-tick map.
    let arm = SlaveLoop {
        arm: SampledDevice {
            mass_kg: 0.2,
            damping_n_s_per_m: 2.0,
            period_s: 1e-3,
            delay_ticks: 0,
        },
        stiffness: 1e6,
        damping: 5.0,
    };
    let limit = arm.stiffness_limit(1e6).expect("a limit below 1e6 N/m");
    let slave = |k: f64| format!("stiffness = {k}\nscale = 1.0");
    let e = config("kind = \"free\"", &slave(1.2 * limit), 1.0, false)
        .build()
        .map(drop)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("slave's sampled loop is unstable")
            && e.contains(&format!("lower slave.stiffness below {limit:.1} N/m")),
        "{e}"
    );
    assert!(
        config("kind = \"free\"", &slave(0.8 * limit), 1.0, false)
            .build()
            .is_ok()
    );
    // Run (the simulated arm in four sub-steps a tick), each side does what the check
    // says: a push on the master, then the arm's distance from its set-point.
    let mut ends = Vec::new();
    for k in [0.8 * limit, 1.2 * limit] {
        let mut s = config("kind = \"free\"", &slave(k), 1.0, true)
            .build()
            .unwrap();
        s.input = HandInput::Table {
            t: vec![0.0, 1.0],
            f: vec![Vector::x() * 0.2; 2],
        };
        let records = s.run_to_vec();
        let lag = |r: &Record| (r.slave.xs - r.slave.xsd).norm();
        let worst = |from: usize| {
            records[from..from + 100]
                .iter()
                .map(lag)
                .fold(0.0, f64::max)
        };
        ends.push(worst(900) / worst(0));
    }
    // Growth of the arm's largest distance from its set-point, last 0.1 s over first.
    assert!(ends[0] < 1.0, "dies out below the limit: x{}", ends[0]);
    assert!(ends[1] > 3.0, "grows above it: x{}", ends[1]);
}
