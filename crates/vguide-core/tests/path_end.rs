//! Past the end of an open path, moving on must be no easier than coming back: for every
//! fixture that guides, the force resisting a move away from the end is at least the force
//! resisting the move back at the same speed.

use vguide_core::prelude::*;

/// The force along the motion after 60 ms of the master moving at `v` (m/s, along x) from
/// 15 mm past the end of a 0.2 m line (it stays past the end), proxy starting at the
/// master. Negative: resisting.
fn force_along_motion(fixture: Fixture, v: f64) -> f64 {
    let mut c = vguide_testkit::ControllerBuilder::line_x(0.2)
        .fixture(fixture)
        .build();
    let x0 = 0.215;
    let mut last = Vector::zeros();
    for k in 0..60 {
        let t = k as f64 * 1e-3;
        let out = c.tick(
            &MasterSample {
                position: Point::new(x0 + v * t, 0.0, 0.0),
                velocity: Vector::new(v, 0.0, 0.0),
            },
            1e-3,
        );
        assert!(out.fault.is_none());
        last = out.force;
    }
    last.x * v.signum()
}

#[test]
fn past_the_end_moving_away_is_resisted_at_least_as_much_as_coming_back() {
    let loop_params = |speed_guidance| SpeedLoopParams {
        speed_guidance,
        k_pf: 5.0,
        f_push: 0.3,
    };
    let fixtures = [
        ("passive+sg", vguide_testkit::passive_with_speed_guidance()),
        (
            "passive",
            Fixture::Passive(PassiveParams {
                speed_guidance: false,
                ..PassiveParams::TABLE_I
            }),
        ),
        ("active+sg", Fixture::Active(loop_params(true))),
        ("impedance+sg", Fixture::Impedance(loop_params(true))),
        ("free", Fixture::Free),
    ];
    for (name, fixture) in fixtures {
        for speed in [0.02, 0.05, 0.1] {
            let away = force_along_motion(fixture, speed);
            let back = force_along_motion(fixture, -speed);
            assert!(
                -away >= -back - 1e-12,
                "{name} at {speed} m/s: resisting {} N moving away, {} N coming back",
                -away,
                -back
            );
        }
    }
}
