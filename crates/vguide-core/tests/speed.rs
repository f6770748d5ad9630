//! Speed profiles: evaluation and its checks, and the hinted and cursor lookups a tick
//! takes, each against the plain lookup.

use proptest::prelude::*;
use vguide_core::prelude::*;
use vguide_core::speed::SpeedCursor;

#[test]
fn speed_profiles_evaluate_and_reject_negative_speeds() {
    let c = SpeedProfile::constant(0.1).unwrap();
    assert_eq!(c.at(123.0), 0.1);
    assert!(SpeedProfile::constant(-0.1).is_err());
    assert!(SpeedProfile::sinusoid(0.05, 0.06, 1.0, 0.0, 1.0).is_err());
    let s = SpeedProfile::sinusoid(0.05, 0.02, 2.0, 0.0, 1.0).unwrap();
    assert!((s.at(0.25) - 0.03).abs() < 1e-12 && (s.at(0.5) - 0.07).abs() < 1e-12);
    let t = SpeedProfile::table(vec![0.0, 1.0, 2.0], vec![0.0, 0.2, 0.1]).unwrap();
    assert!((t.at(0.5) - 0.1).abs() < 1e-12 && (t.at(1.5) - 0.15).abs() < 1e-12);
    assert_eq!((t.at(-1.0), t.at(5.0)), (0.0, 0.1));
    // Entries 0.5 and 1.5 apart (a spacing of 1 hides a product for the quotient): a
    // quarter of the way in, and half of the way.
    let uneven = SpeedProfile::table(vec![0.0, 0.5, 2.0], vec![0.1, 0.2, 0.5]).unwrap();
    assert!((uneven.at(0.125) - 0.125).abs() < 1e-15 && (uneven.at(1.25) - 0.35).abs() < 1e-15);
    assert!(SpeedProfile::table(vec![0.0, 0.0], vec![0.1, 0.1]).is_err());
    assert!(SpeedProfile::table(vec![0.0, 1.0], vec![0.1, -0.1]).is_err());
}

proptest! {
    /// A speed table looked up from any hint gives the speed of the plain lookup, and
    /// leaves the hint at the entry that starts the interval holding `s`.
    #[test]
    fn a_speed_table_from_any_hint_is_the_plain_lookup(
        steps in prop::collection::vec(1e-4f64..0.01, 2..300),
        query in -0.1f64..1.5,
        hint in 0usize..400,
    ) {
        let mut ss = vec![0.0];
        for d in &steps {
            ss.push(ss[ss.len() - 1] + d);
        }
        let v: Vec<f64> = (0..ss.len()).map(|i| 0.05 + 0.01 * (i as f64).sin()).collect();
        let table = SpeedProfile::table(ss.clone(), v).unwrap();
        let s = query * ss[ss.len() - 1];
        let mut h = hint;
        prop_assert_eq!(table.at_hinted(s, &mut h).to_bits(), table.at(s).to_bits());
        let expected = ss.partition_point(|&c| c <= s).saturating_sub(1);
        prop_assert_eq!(h, expected);
    }

    /// A sinusoid looked up from a cursor along a walk (steps up to 2 mm, now and then a
    /// jump) is its plain lookup to 8 ulps of the argument times the amplitude, also when
    /// the cursor was last moved by another sinusoid; a table and a constant are bit for
    /// bit.
    #[test]
    fn a_speed_from_a_cursor_is_the_plain_lookup(
        mean in 0.02f64..0.1,
        depth in 0.0f64..1.0,
        cycles in 0.5f64..5.0,
        phase in -4.0f64..4.0,
        length in 0.1f64..2.0,
        steps in prop::collection::vec(-0.002f64..0.002, 100),
        jumps in prop::collection::vec(0.0f64..1.0, 100),
    ) {
        let sinusoid = SpeedProfile::sinusoid(mean, depth * mean, cycles, phase, length).unwrap();
        let other = SpeedProfile::sinusoid(mean, depth * mean, cycles + 0.3, -phase, length).unwrap();
        let table = SpeedProfile::table(vec![0.0, 0.3 * length, length], vec![0.02, 0.09, 0.05]).unwrap();
        let constant = SpeedProfile::constant(mean).unwrap();
        let mut cursor = SpeedCursor::default();
        let mut s = 0.5 * length;
        for (k, (step, jump)) in steps.iter().zip(&jumps).enumerate() {
            s += if *jump > 0.95 { jump * length } else { *step };
            let arg = std::f64::consts::TAU * cycles * s / length + phase;
            let tolerance = 8.0 * f64::EPSILON * (1.0 + arg.abs()) * depth * mean + f64::EPSILON * mean;
            let (from, plain) = (sinusoid.at_from(s, &mut cursor), sinusoid.at(s));
            prop_assert!((from - plain).abs() <= tolerance, "s = {}: {} against {}", s, from, plain);
            if k % 7 == 3 {
                // Another sinusoid moves the cursor; the next lookups must not care.
                let _ = other.at_from(s + 0.01, &mut cursor);
            }
            prop_assert_eq!(table.at_from(s, &mut cursor).to_bits(), table.at(s).to_bits());
            prop_assert_eq!(constant.at_from(s, &mut cursor).to_bits(), constant.at(s).to_bits());
        }
    }
}

/// `a` and `b` agree to `rel` of `b`.
fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

#[test]
fn the_mean_moving_speed_is_length_over_the_time_taken() {
    let constant = SpeedProfile::constant(0.1).unwrap();
    assert!(close(constant.mean_moving_speed(0.3), 0.1, 1e-12));
    // Over whole cycles, ∫ ds / (v₀ + v₁ cos(2π s / L)) = L / √(v₀² − v₁²): the mean
    // moving speed of v₀ = 0.05, v₁ = 0.03 is 0.04, not the mean speed 0.05.
    let sinusoid = SpeedProfile::sinusoid(0.05, 0.03, 1.0, 0.0, 0.2).unwrap();
    assert!(close(sinusoid.mean_moving_speed(0.2), 0.04, 1e-9));
    // A ramp from 0.05 to 0.15 m/s over 1 m takes ∫ ds / (0.05 + 0.1 s) = 10 ln 3 s.
    let ramp = SpeedProfile::table(vec![0.0, 1.0], vec![0.05, 0.15]).unwrap();
    assert!(close(ramp.mean_moving_speed(1.0), 0.1 / 3f64.ln(), 1e-6));
    // Standing still counts as 0.1 mm/s, so the time stays finite.
    let still = SpeedProfile::table(vec![0.0, 1.0], vec![0.0, 0.0]).unwrap();
    assert!(close(still.mean_moving_speed(1.0), 1e-4, 1e-12));
}

#[test]
fn the_max_speed_is_the_largest_anywhere() {
    assert_eq!(SpeedProfile::constant(0.1).unwrap().max_speed(), 0.1);
    // A negative amplitude peaks half a cycle on, at the same height.
    let sinusoid = SpeedProfile::sinusoid(0.05, -0.02, 1.0, 0.0, 1.0).unwrap();
    assert!(close(sinusoid.max_speed(), 0.07, 1e-15));
    assert!(close(sinusoid.at(0.5), 0.07, 1e-12));
    let table = SpeedProfile::table(vec![0.0, 0.3, 1.0], vec![0.02, 0.09, 0.05]).unwrap();
    assert_eq!(table.max_speed(), 0.09);
    let still = SpeedProfile::table(vec![0.0, 1.0], vec![0.0, 0.0]).unwrap();
    assert_eq!(still.max_speed(), 0.0);
}

#[test]
fn a_scaled_profile_keeps_its_timing() {
    // Scaled by k, the speed at k·s is k times the speed at s, so each stretch takes as
    // long as before.
    let k = 2.0;
    let profiles = [
        SpeedProfile::constant(0.1).unwrap(),
        SpeedProfile::sinusoid(0.05, 0.02, 3.0, 0.7, 0.4).unwrap(),
        SpeedProfile::table(vec![0.0, 0.25, 0.5], vec![0.02, 0.09, 0.05]).unwrap(),
    ];
    for profile in &profiles {
        let scaled = profile.scaled(k);
        for i in 0..=20 {
            let s = 0.025 * f64::from(i);
            assert!(
                close(scaled.at(k * s), k * profile.at(s), 1e-12),
                "{profile:?} at {s}: {} against {}",
                scaled.at(k * s),
                k * profile.at(s)
            );
        }
        assert!(close(scaled.max_speed(), k * profile.max_speed(), 1e-15));
    }
}

#[test]
fn a_speed_is_never_negative_even_from_a_hand_built_sinusoid() {
    // The constructor refuses |v₁| > v₀; a variant built by hand is clamped at 0 instead.
    let deep = SpeedProfile::Sinusoid {
        mean: 0.01,
        amplitude: 0.05,
        cycles: 1.0,
        phase: 0.0,
        length: 1.0,
    };
    assert_eq!(deep.at(0.5), 0.0);
    assert!(close(deep.at(0.0), 0.06, 1e-12));
}

#[test]
fn bad_profiles_name_the_bad_value() {
    let message =
        |r: Result<SpeedProfile, vguide_core::error::CoreError>| r.unwrap_err().to_string();
    // Each of the sinusoid's numbers is checked, and named.
    for (name, m) in [
        (
            "mean",
            message(SpeedProfile::sinusoid(-0.01, 0.0, 1.0, 0.0, 1.0)),
        ),
        (
            "amplitude",
            message(SpeedProfile::sinusoid(0.05, f64::NAN, 1.0, 0.0, 1.0)),
        ),
        (
            "cycles",
            message(SpeedProfile::sinusoid(0.05, 0.0, f64::INFINITY, 0.0, 1.0)),
        ),
        (
            "phase",
            message(SpeedProfile::sinusoid(0.05, 0.0, 1.0, f64::NAN, 1.0)),
        ),
        (
            "length",
            message(SpeedProfile::sinusoid(0.05, 0.0, 1.0, 0.0, 0.0)),
        ),
        (
            "amplitude",
            message(SpeedProfile::sinusoid(0.05, -0.06, 1.0, 0.0, 1.0)),
        ),
    ] {
        assert!(m.starts_with(&format!("{name} = ")), "{name}: {m}");
    }
    // An amplitude of exactly the mean touches zero speed and is allowed, either sign.
    assert!(SpeedProfile::sinusoid(0.05, 0.05, 1.0, 0.0, 1.0).is_ok());
    assert!(SpeedProfile::sinusoid(0.05, -0.05, 1.0, 0.0, 1.0).is_ok());
    // A table names the entry and its value.
    let table = |s: Vec<f64>, v: Vec<f64>| message(SpeedProfile::table(s, v));
    assert!(table(vec![0.0, 1.0], vec![0.1]).contains("got 2 and 1"));
    assert!(table(vec![], vec![]).contains("got 0 and 0"));
    assert!(table(vec![0.0, f64::NAN], vec![0.1, 0.1]).contains("s[1] = NaN"));
    assert!(table(vec![0.0, 1.0], vec![0.1, f64::INFINITY]).contains("v[1] = inf"));
    assert!(
        table(vec![0.0, 1.0, 0.5], vec![0.1; 3])
            .contains("s[2] = 0.5: must be greater than s[1] = 1")
    );
    assert!(SpeedProfile::table(vec![0.0, 1.0], vec![0.0, 0.1]).is_ok());
}

#[test]
fn a_circle_sinusoid_is_the_profile_read_off_the_angle() {
    use vguide_core::speed::CircleSinusoid;
    let length = 0.3;
    let profile = SpeedProfile::sinusoid(0.05, 0.02, 1.0, 0.4, length).unwrap();
    let on = CircleSinusoid::on_circle(&profile, length).unwrap();
    for i in 0..16 {
        let theta = std::f64::consts::TAU * f64::from(i) / 16.0;
        let s = theta * length / std::f64::consts::TAU;
        let (sin, cos) = theta.sin_cos();
        assert!(
            close(on.at_angle(cos, sin), profile.at(s), 1e-14),
            "θ = {theta}"
        );
    }
    // Two cycles, another length, or not a sinusoid: the angle's argument is not θ + φ.
    let twice = SpeedProfile::sinusoid(0.05, 0.02, 2.0, 0.4, length).unwrap();
    assert_eq!(CircleSinusoid::on_circle(&twice, length), None);
    assert_eq!(CircleSinusoid::on_circle(&profile, 0.31), None);
    assert_eq!(
        CircleSinusoid::on_circle(&SpeedProfile::constant(0.05).unwrap(), length),
        None
    );
}
