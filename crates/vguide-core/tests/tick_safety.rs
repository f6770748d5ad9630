//! The tick's safety guarantees: finite, saturated force for any finite input; non-finite
//! input gives zero force and a latched fault; the semi-implicit proxy is stable where
//! explicit Euler diverges.

use proptest::prelude::*;
use vguide_core::prelude::*;

/// A 5 cm circle or a 0.2 m line along x, 5 cm/s, the given fixture and force limit.
fn builder(closed: bool, fixture: Fixture, max_force: f64) -> vguide_testkit::ControllerBuilder {
    let b = if closed {
        vguide_testkit::ControllerBuilder::circle(0.05)
    } else {
        vguide_testkit::ControllerBuilder::line_x(0.2)
    };
    b.fixture(fixture).max_force(max_force)
}

fn fixture_strategy() -> impl Strategy<Value = Fixture> {
    let speed_loop =
        (any::<bool>(), 0.0f64..1e4, 0.0f64..1e3).prop_map(|(speed_guidance, k_pf, f_push)| {
            SpeedLoopParams {
                speed_guidance,
                k_pf,
                f_push,
            }
        });
    let passive = (
        any::<bool>(),
        1e-3f64..1e3,
        0.0f64..1e2,
        1e-3f64..=1.0,
        1e-6f64..1.0,
        1.0f64..1e6,
    )
        .prop_map(
            |(speed_guidance, k_v, k_sv, k_tau, k_delta_min, k_delta_max)| PassiveParams {
                speed_guidance,
                k_v,
                k_sv,
                k_tau,
                k_delta_min,
                k_delta_max,
            },
        );
    prop_oneof![
        Just(Fixture::None),
        Just(Fixture::Free),
        speed_loop.clone().prop_map(Fixture::Impedance),
        speed_loop.prop_map(Fixture::Active),
        passive.prop_map(Fixture::Passive),
    ]
}

fn coupling_strategy() -> impl Strategy<Value = Coupling> {
    (1e-3f64..1e7, 0.0f64..1e3, 1e-4f64..1e4, 0.0f64..1e3).prop_map(
        |(stiffness, damping, admittance, coupling_damping)| Coupling {
            stiffness,
            damping,
            admittance,
            coupling_damping,
        },
    )
}

fn finite_vector(scale: f64) -> impl Strategy<Value = Vector> {
    (-scale..scale, -scale..scale, -scale..scale).prop_map(|(x, y, z)| Vector::new(x, y, z))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn force_is_finite_and_within_the_limit(
        fixture in fixture_strategy(),
        coupling in coupling_strategy(),
        max_force in 1e-3f64..100.0,
        closed in any::<bool>(),
        dt in 1e-6f64..0.1,
        states in prop::collection::vec((finite_vector(1e3), finite_vector(1e6)), 1..20),
    ) {
        let mut c = builder(closed, fixture, max_force).coupling(coupling).build();
        for (p, v) in states {
            let out = c.tick(&MasterSample { position: Point::from(p), velocity: v }, dt);
            prop_assert!(out.force.iter().all(|f| f.is_finite()));
            prop_assert!(out.force.norm() <= max_force * (1.0 + 1e-12), "{} > {}", out.force.norm(), max_force);
        }
    }
}

fn controller(fixture: Fixture) -> Controller {
    builder(false, fixture, 3.0).build()
}

#[test]
fn non_finite_input_gives_zero_force_and_latches() {
    let good = MasterSample {
        position: Point::new(0.05, 0.001, 0.0),
        velocity: Vector::new(0.01, 0.0, 0.0),
    };
    let fixtures = [
        Fixture::Active(SpeedLoopParams {
            speed_guidance: true,
            k_pf: 5.0,
            f_push: 0.0,
        }),
        Fixture::Impedance(SpeedLoopParams {
            speed_guidance: false,
            k_pf: 5.0,
            f_push: 1.0,
        }),
    ];
    let bad_inputs: [(MasterSample, f64, &str); 4] = [
        (
            MasterSample {
                position: Point::new(f64::NAN, 0.0, 0.0),
                ..good
            },
            1e-3,
            "master position",
        ),
        (
            MasterSample {
                velocity: Vector::new(0.0, f64::INFINITY, 0.0),
                ..good
            },
            1e-3,
            "master velocity",
        ),
        (good, f64::NAN, "period"),
        (good, 0.0, "period"),
    ];
    for fixture in fixtures {
        for (bad, dt, what) in bad_inputs {
            let mut c = controller(fixture);
            // The fixture pushes a resting master before the fault.
            assert!(c.tick(&good, 1e-3).force.norm() > 0.0);
            let out = c.tick(&bad, dt);
            assert_eq!(out.force, Vector::zeros(), "{what}");
            let fault = out.fault.expect("fault latched");
            assert!(
                fault.to_string().contains(what),
                "{fault} should name {what}"
            );
            // Latched: good input still gives zero force, with the same reason.
            for _ in 0..10 {
                let again = c.tick(&good, 1e-3);
                assert_eq!(again.force, Vector::zeros());
                assert_eq!(again.fault, Some(fault));
            }
            c.reset();
            assert!(c.fault().is_none());
            assert!(
                c.tick(&good, 1e-3).force.norm() > 0.0,
                "force returns after an explicit reset"
            );
        }
    }
}

#[test]
fn saturation_keeps_direction() {
    let push = Fixture::Impedance(SpeedLoopParams {
        speed_guidance: false,
        k_pf: 0.0,
        f_push: 50.0,
    });
    let mut c = builder(false, push, 2.0).build();
    let out = c.tick(
        &MasterSample {
            position: Point::new(0.05, 0.0, 0.0),
            velocity: Vector::zeros(),
        },
        1e-3,
    );
    assert!(out.saturated);
    assert!(
        (out.force - Vector::new(2.0, 0.0, 0.0)).norm() < 1e-12,
        "{:?}",
        out.force
    );
}

/// The proxy alone, with the master held still: the semi-implicit update converges where
/// explicit Euler of the same law, `x_p += T α k_r (x_m − x_p)`, diverges.
#[test]
fn semi_implicit_proxy_is_stable_where_explicit_euler_diverges() {
    let coupling = Coupling {
        stiffness: 5000.0,
        damping: 0.1,
        admittance: 2.0,
        coupling_damping: 0.0,
    };
    let dt = 1e-3;
    let alpha = coupling.free_admittance();
    let explicit_factor = 1.0 - dt * alpha * coupling.stiffness;
    assert!(
        explicit_factor.abs() > 1.0,
        "the case must be one where explicit Euler diverges: {explicit_factor}"
    );

    // Equilibrium stretch: zero, except the active fixture's, whose proxy leads the held
    // master by k_pf v_d / k_r along δ_d (where ẋ_p = α k_r e + c v_d = 0).
    for (fixture, equilibrium) in [
        (Fixture::Free, 0.0),
        (
            Fixture::Active(SpeedLoopParams {
                speed_guidance: true,
                k_pf: 5.0,
                f_push: 0.0,
            }),
            5.0 * 0.05 / 5000.0,
        ),
        (
            Fixture::Passive(PassiveParams {
                speed_guidance: false,
                k_v: 1.0,
                k_sv: 0.0,
                k_tau: 0.5,
                k_delta_min: 0.01,
                k_delta_max: 10.0,
            }),
            0.0,
        ),
    ] {
        let mut c = builder(false, fixture, 1e9).coupling(coupling).build();
        let start = MasterSample {
            position: Point::new(0.1, 0.0, 0.0),
            velocity: Vector::zeros(),
        };
        c.tick(&start, dt); // proxy starts at the master
        let held = MasterSample {
            position: Point::new(0.1, 0.003, 0.002),
            ..start
        };
        let mut explicit_stretch = (held.position - start.position).norm();
        let mut last = f64::INFINITY;
        for _ in 0..200 {
            let out = c.tick(&held, dt);
            let stretch = (held.position - out.proxy_position).norm();
            assert!(
                stretch <= last + 1e-15 || equilibrium > 0.0,
                "{fixture:?}: stretch grew from {last} to {stretch}"
            );
            last = stretch;
            explicit_stretch *= explicit_factor.abs();
        }
        assert!(
            (last - equilibrium).abs() < 1e-9,
            "{fixture:?}: semi-implicit proxy did not converge ({last} vs {equilibrium})"
        );
        assert!(
            explicit_stretch > 1e3,
            "explicit Euler should have diverged ({explicit_stretch})"
        );
    }
}

#[test]
fn placing_the_proxy_refuses_non_finite_states_and_keeps_the_last_good_one() {
    let mut c = builder(false, vguide_testkit::passive_with_speed_guidance(), 3.0).build();
    let good = Point::new(0.05, 0.0, 0.0);
    assert!(c.place_proxy(good, Vector::zeros()).is_ok());
    for (p, v) in [
        (Point::new(f64::NAN, 0.0, 0.0), Vector::zeros()),
        (good, Vector::new(0.0, f64::INFINITY, 0.0)),
    ] {
        assert_eq!(
            c.place_proxy(p, v),
            Err(Fault::NonFiniteInput {
                quantity: "proxy state"
            })
        );
    }
    // The proxy is where it was last placed: with the master there, no spring force.
    let out = c.tick(
        &MasterSample {
            position: good,
            velocity: Vector::zeros(),
        },
        1e-3,
    );
    assert!(out.fault.is_none());
    assert!(out.force.norm() < 1e-12, "{}", out.force.norm());
}

/// A finite master so far out that the coupling force overflows: the tick latches
/// `NonFiniteOutput { force }` and commands zero, on that tick and after it.
#[test]
fn an_overflowing_force_gives_zero_force_and_latches() {
    let mut c = builder(false, vguide_testkit::passive_with_speed_guidance(), 3.0).build();
    assert!(c.place_proxy(Point::origin(), Vector::zeros()).is_ok());
    let far = MasterSample {
        position: Point::new(1e307, 0.0, 0.0),
        velocity: Vector::zeros(),
    };
    let out = c.tick(&far, 1e-3);
    assert_eq!(out.force, Vector::zeros());
    assert_eq!(
        out.fault,
        Some(Fault::NonFiniteOutput { quantity: "force" })
    );
    let near = MasterSample {
        position: Point::new(0.05, 0.001, 0.0),
        velocity: Vector::zeros(),
    };
    assert_eq!(c.tick(&near, 1e-3).force, Vector::zeros());
    assert_eq!(
        c.fault(),
        Some(Fault::NonFiniteOutput { quantity: "force" })
    );
}
