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
