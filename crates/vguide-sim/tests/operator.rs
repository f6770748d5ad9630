//! The simulated operator against closed forms: steady speeds under a known load, the
//! learning update, tremor frequency, signal-dependent noise, parameter validation.

use vguide_core::prelude::*;
use vguide_sim::device::{DeviceParams, SimDevice};
use vguide_sim::operator::{Operator, OperatorParams, PassLesson, Population};

/// A quiet operator: no noise, no tremor, so steady states are exact.
fn quiet(initial_speed: f64) -> OperatorParams {
    OperatorParams {
        hand_stiffness: 200.0,
        hand_damping: 5.0,
        hand_mass: 0.2,
        reanchor_time: 0.15,
        reaction_delay: 0.12,
        cue_compliance: 0.3,
        motor_noise: 0.0,
        noise_bandwidth_hz: 5.0,
        tremor_amplitude: 0.0,
        tremor_frequency: 10.0,
        learning_rate: 0.5,
        initial_speed,
    }
}

const DT: f64 = 1e-3;

fn line() -> Path {
    LineSegment::new(Point::origin(), Point::new(1.0, 0.0, 0.0))
        .unwrap()
        .into()
}

/// Runs the operator on `fixture` along a 1 m line for `seconds`; returns the device speed
/// at the end.
fn steady_speed(operator: &mut Operator, fixture: Fixture, seconds: f64) -> f64 {
    let mut controller = vguide_testkit::ControllerBuilder::on(line())
        .fixture(fixture)
        .max_force(10.0)
        .build();
    let path = controller.field().path().clone();
    let params = DeviceParams {
        mass: 0.06 + operator.params().hand_mass,
        damping: 0.0,
        coulomb_friction: 0.0,
    };
    let mut device = SimDevice::new(params, Point::origin(), Vector::zeros()).unwrap();
    operator.start_pass(&path, &Point::origin());
    for _ in 0..(seconds / DT) as usize {
        let master = MasterSample {
            position: device.position(),
            velocity: device.velocity(),
        };
        let out = controller.tick(&master, DT);
        let hand = operator.force(&path, &master.position, &master.velocity, &out.force);
        device.step(&(out.force + hand), DT, 4);
    }
    device.velocity().x
}

fn passive_plain() -> Fixture {
    Fixture::Passive(PassiveParams {
        speed_guidance: false,
        ..PassiveParams::TABLE_I
    })
}

#[test]
fn freehand_steady_speed_is_the_believed_speed() {
    let mut op = Operator::new(
        quiet(0.05),
        &line(),
        DT,
        0.005,
        TrackingConfig::default(),
        1,
    )
    .unwrap();
    let v = steady_speed(&mut op, Fixture::None, 4.0);
    // Within 1%: the intent integrates explicitly against the hand sampled a tick earlier,
    // a bias of order T/τ_a = 0.7%.
    assert!((v - 0.05).abs() < 0.01 * 0.05, "freehand steady speed {v}");
}

#[test]
fn an_unexpected_passive_load_slows_the_operator_as_derived() {
    // Passive fixture without guidance: resistance r = v (1/(k_s k_v) + b). With nothing
    // expected (R̂ = B̂ = 0) the cue gives up c_f·r of intended speed and the hand's
    // re-anchored spring lags r / (K_h τ_a + B_h):  v = v̂ / (1 + ρ (c_f + 1/(K_h τ_a + B_h))).
    let p = quiet(0.05);
    let c = Coupling::TABLE_I;
    let rho = 1.0 / (c.admittance * PassiveParams::TABLE_I.k_v) + c.damping;
    let expected = p.initial_speed
        / (1.0
            + rho
                * (p.cue_compliance + 1.0 / (p.hand_stiffness * p.reanchor_time + p.hand_damping)));
    let mut op = Operator::new(p, &line(), DT, 0.005, TrackingConfig::default(), 1).unwrap();
    let v = steady_speed(&mut op, passive_plain(), 5.0);
    assert!(
        (v - expected).abs() < 0.01 * expected,
        "steady speed {v}, derived {expected}"
    );
    assert!(v < 0.8 * p.initial_speed, "the load must slow the operator");
}

#[test]
fn familiarisation_learns_the_load_so_the_believed_speed_is_kept() {
    let p = quiet(0.05);
    let mut op = Operator::new(p, &line(), DT, 0.005, TrackingConfig::default(), 1).unwrap();
    steady_speed(&mut op, passive_plain(), 5.0);
    op.end_pass(PassLesson::Familiarise);
    let (r0, b) = op.expected_load();
    let c = Coupling::TABLE_I;
    let rho = 1.0 / (c.admittance * PassiveParams::TABLE_I.k_v) + c.damping;
    assert!(
        (b - rho).abs() < 0.05 * rho,
        "fitted B̂ {b}, load slope {rho}"
    );
    assert!(r0.abs() < 0.01, "fitted R̂ {r0}");
    let v = steady_speed(&mut op, passive_plain(), 5.0);
    assert!(
        (v - 0.05).abs() < 0.01 * 0.05,
        "speed with the load expected {v}"
    );
}

#[test]
fn learning_moves_visited_bins_by_the_rate_toward_the_shown_target() {
    let p = quiet(0.05);
    let mut op = Operator::new(p, &line(), DT, 0.01, TrackingConfig::default(), 1).unwrap();
    // Travel about 0.2 m of the 1 m line, then learn toward 0.08 m/s.
    steady_speed(&mut op, Fixture::None, 4.0);
    let reached = op.progress();
    op.end_pass(PassLesson::Shown(&SpeedProfile::constant(0.08).unwrap()));
    let bins = op.believed_profile();
    let visited = (reached / op.bin_length()) as usize;
    assert!(visited >= 10, "visited {visited} bins");
    for (i, v) in bins.iter().enumerate() {
        if i < visited {
            assert!(
                (v - 0.065).abs() < 1e-12,
                "bin {i}: {v}, expected 0.05 + 0.5 (0.08 − 0.05)"
            );
        } else if i > visited + 1 {
            assert_eq!(
                *v, 0.05,
                "bin {i} was never visited and must keep the guess"
            );
        }
    }
    op.reset_belief();
    assert!(op.believed_profile().iter().all(|v| *v == 0.05));
}

#[test]
fn zero_learning_rate_keeps_the_belief() {
    let p = OperatorParams {
        learning_rate: 0.0,
        ..quiet(0.05)
    };
    let mut op = Operator::new(p, &line(), DT, 0.01, TrackingConfig::default(), 1).unwrap();
    steady_speed(&mut op, Fixture::None, 2.0);
    op.end_pass(PassLesson::FeltSpeed);
    assert!(op.believed_profile().iter().all(|v| *v == 0.05));
}

#[test]
fn tremor_appears_at_its_frequency_and_amplitude() {
    let p = OperatorParams {
        tremor_amplitude: 1e-4,
        tremor_frequency: 9.0,
        initial_speed: 1e-4,
        cue_compliance: 0.0,
        ..quiet(0.05)
    };
    let path = line();
    let mut op = Operator::new(p, &path, DT, 0.01, TrackingConfig::default(), 7).unwrap();
    op.start_pass(&path, &Point::origin());
    // Hold the device still at the start: the hand force is the spring on the tremor
    // displacement (plus a tiny drift of the slow intent).
    let forces: Vec<Vector> = (0..2000)
        .map(|_| op.force(&path, &Point::origin(), &Vector::zeros(), &Vector::zeros()))
        .collect();
    // Remove the slow drift with a first difference, then count sign changes of the
    // component with the largest swing.
    let axis = (0..3)
        .max_by(|&a, &b| {
            let swing = |k: usize| forces.iter().map(|f| f[k].abs()).fold(0.0, f64::max);
            swing(a).total_cmp(&swing(b))
        })
        .unwrap();
    let d: Vec<f64> = forces.windows(2).map(|w| w[1][axis] - w[0][axis]).collect();
    let crossings = d
        .windows(2)
        .filter(|w| w[0].signum() != w[1].signum())
        .count();
    // 2 s at 9 Hz: 36 sign changes of the derivative.
    assert!((34..=38).contains(&crossings), "{crossings} sign changes");
    let peak = forces
        .iter()
        .map(|f| (f - forces[0]).norm())
        .fold(0.0, f64::max);
    let expected = p.hand_stiffness * p.tremor_amplitude * 2.0;
    assert!(
        peak < 1.3 * expected && peak > 0.5 * expected,
        "peak swing {peak}, 2 K_h A = {expected}"
    );
}

#[test]
fn motor_noise_is_signal_dependent() {
    // Device held still: the intent runs ahead until the re-anchored spring force is
    // steady along the path (x). The noise across it (y) then has standard deviation
    // σ·|f_vol| (unit-variance band-limited noise per axis).
    let run = |noise: f64| {
        let p = OperatorParams {
            motor_noise: noise,
            cue_compliance: 0.0,
            ..quiet(0.05)
        };
        let path = line();
        let mut op = Operator::new(p, &path, DT, 0.01, TrackingConfig::default(), 3).unwrap();
        op.start_pass(&path, &Point::origin());
        let forces: Vec<Vector> = (0..20_000)
            .map(|_| op.force(&path, &Point::origin(), &Vector::zeros(), &Vector::zeros()))
            .collect();
        let late = &forces[2000..];
        let along = late.iter().map(|f| f.x).sum::<f64>() / late.len() as f64;
        let across = (late.iter().map(|f| f.y * f.y).sum::<f64>() / late.len() as f64).sqrt();
        (along, across)
    };
    let (along, across) = run(0.1);
    let expected = 0.1 * along.abs();
    assert!(along > 0.5, "the held hand must pull forward: {along} N");
    assert!(
        (across - expected).abs() < 0.25 * expected,
        "noise RMS {across} N, σ|f| = {expected} N"
    );
    let (_, none) = run(0.0);
    assert_eq!(none, 0.0, "no noise without σ");
}

#[test]
fn population_draws_stay_in_range_and_bad_ranges_name_the_key() {
    let pop = Population::default();
    for seed in 0..50 {
        let p = pop.draw(0.06, seed).unwrap();
        assert!((100.0..=300.0).contains(&p.hand_stiffness));
        assert!((8.0..=12.0).contains(&p.tremor_frequency));
        assert!((0.06 * 0.7..=0.06 * 1.3).contains(&p.initial_speed));
    }
    let bad = Population {
        learning_rate: vguide_sim::operator::Spread::Uniform([0.5, 1.5]),
        ..Population::default()
    };
    let e = (0..20)
        .find_map(|s| bad.draw(0.06, s).err())
        .expect("some draw exceeds 1");
    assert!(e.to_string().contains("operator.learning_rate"), "{e}");
    let reversed = Population {
        hand_damping: vguide_sim::operator::Spread::Uniform([8.0, 3.0]),
        ..Population::default()
    };
    let e = reversed.draw(0.06, 0).unwrap_err().to_string();
    assert!(
        e.contains("operator.hand_damping") && e.contains("lo <= hi"),
        "{e}"
    );
}

/// The hand's progress on a closed path is unwrapped across the seam: a hand carried round
/// a circle at a steady angular speed has progressed by the arc it swept (radius times
/// angle), laps included, not by that less whole laps. Backwards, the tracked point lags
/// by at most the tracker's hysteresis (it moves back only once the path is that much
/// nearer behind).
#[test]
fn progress_on_a_circle_is_the_arc_swept_across_the_seam_both_ways() {
    let radius = 0.05;
    let circle: Path = Circle::new(Point::origin(), radius, Vector::z())
        .unwrap()
        .into();
    let on_circle = |angle: f64| Point::new(radius * angle.cos(), radius * angle.sin(), 0.0);
    let tracking = TrackingConfig::default();
    for (turn_per_tick, laps, lag) in [(2e-3f64, 2.5, 0.0), (-3e-3, 1.5, tracking.hysteresis_m)] {
        let mut op = Operator::new(quiet(0.05), &circle, DT, 0.005, tracking, 3).unwrap();
        op.start_pass(&circle, &on_circle(0.0));
        let ticks = (std::f64::consts::TAU * laps / turn_per_tick.abs()) as usize;
        for k in 1..=ticks {
            let angle = turn_per_tick * k as f64;
            let still = Vector::zeros();
            op.force(&circle, &on_circle(angle), &still, &still);
            let swept = radius * angle;
            assert!(
                (op.progress() - swept).abs() <= lag + 1e-9,
                "tick {k} at {turn_per_tick} rad a tick: progress {} m, swept {swept} m",
                op.progress()
            );
        }
        assert!(op.progress().abs() > (laps - 0.1) * std::f64::consts::TAU * radius);
    }
}

/// A step the tracker takes in one tick counts as it is, up to half a lap: a jump of 0.3 of
/// a circle either way is 0.3 of a lap of progress (no lap is taken off), one of 0.6
/// forward is 0.4 back and one of 0.7 back across the seam 0.3 forward (the nearer way
/// round), and on an open line a jump of 0.8 of its length
/// is 0.8 of it (an open path has no laps). A tracking window wider than the paths lets
/// the tracker take each jump at once.
#[test]
fn progress_counts_a_one_tick_jump_up_to_half_a_lap_as_it_is() {
    let wide = TrackingConfig {
        window_m: 1.0,
        ..TrackingConfig::default()
    };
    let still = Vector::zeros();
    let radius = 0.05;
    let circle: Path = Circle::new(Point::origin(), radius, Vector::z())
        .unwrap()
        .into();
    let lap = std::f64::consts::TAU * radius;
    let at = |fraction: f64| {
        let angle = std::f64::consts::TAU * fraction;
        Point::new(radius * angle.cos(), radius * angle.sin(), 0.0)
    };
    let mut op = Operator::new(quiet(0.05), &circle, DT, 0.005, wide, 5).unwrap();
    op.start_pass(&circle, &at(0.0));
    // Fractions of a lap visited in turn, and the progress expected after each.
    for (fraction, progress) in [(0.3, 0.3), (0.6, 0.6), (0.3, 0.3), (0.9, -0.1), (0.2, 0.2)] {
        op.force(&circle, &at(fraction), &still, &still);
        assert!(
            (op.progress() - progress * lap).abs() < 1e-12,
            "at {fraction} of the lap: progress {} m, expected {} m",
            op.progress(),
            progress * lap
        );
    }
    let line = line();
    let mut op = Operator::new(quiet(0.05), &line, DT, 0.005, wide, 5).unwrap();
    op.start_pass(&line, &Point::new(0.1, 0.0, 0.0));
    op.force(&line, &Point::new(0.9, 0.0, 0.0), &still, &still);
    assert!((op.progress() - 0.8).abs() < 1e-12, "{}", op.progress());
}
