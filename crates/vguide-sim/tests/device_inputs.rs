//! The simulated device's dynamics and the scripted hand inputs, against closed forms.

use nalgebra::Unit;
use vguide_core::prelude::*;
use vguide_sim::device::{DeviceParams, SimDevice, exact_linear_step};
use vguide_sim::input::HandInput;

#[test]
fn exact_step_matches_the_closed_form_and_its_undamped_limit() {
    let (m, b, h) = (0.2, 0.7, 0.013);
    let v0 = Vector::new(0.1, -0.2, 0.05);
    let f = Vector::new(0.3, 0.1, -0.4);
    let (dx, v) = exact_linear_step(m, b, &v0, &f, h);
    // m v̇ = f − b v: v(t) = f/b + (v0 − f/b) e^{−bt/m}; x by integrating that.
    let tau = m / b;
    let v_inf = f / b;
    let v_ref = v_inf + (v0 - v_inf) * (-h / tau).exp();
    let x_ref = v_inf * h + (v0 - v_inf) * tau * (1.0 - (-h / tau).exp());
    assert!((v - v_ref).norm() < 1e-14 && (dx - x_ref).norm() < 1e-14);
    // b → 0 gives constant acceleration.
    let (dx0, v0b) = exact_linear_step(m, 0.0, &v0, &f, h);
    assert!((v0b - (v0 + f * (h / m))).norm() < 1e-15);
    assert!((dx0 - (v0 * h + f * (h * h / (2.0 * m)))).norm() < 1e-15);
    // And the series branch joins the exponential one smoothly.
    let (dx_small, _) = exact_linear_step(m, 1e-9, &v0, &f, h);
    assert!((dx_small - dx0).norm() < 1e-12);
}

/// A friction-free device, its start `(x0, v0)` and a held force `f`.
fn friction_free() -> (DeviceParams, Point, Vector, Vector) {
    let params = DeviceParams {
        mass: 0.16,
        damping: 0.35,
        coulomb_friction: 0.0,
    };
    let (x0, v0) = (Point::new(0.01, -0.02, 0.03), Vector::new(0.1, -0.2, 0.05));
    (params, x0, v0, Vector::new(0.3, 0.1, -0.4))
}

/// An undamped device coasting at 0.05 m/s along x under μ = 0.1 N of Coulomb friction
/// (μ/m = 1 m/s²).
fn coasting_device() -> SimDevice {
    let params = DeviceParams {
        mass: 0.1,
        damping: 0.0,
        coulomb_friction: 0.1,
    };
    SimDevice::new(params, Point::origin(), Vector::new(0.05, 0.0, 0.0)).unwrap()
}

#[test]
fn a_friction_free_tick_is_the_exact_solution_whatever_its_substeps() {
    let (params, x0, v0, f) = friction_free();
    let (dt, ticks) = (1e-3, 250);
    // m v̇ = f − b v from (x0, v0) with f held: the closed form at t.
    let (tau, v_inf) = (params.mass / params.damping, f / params.damping);
    let at = |t: f64| {
        let decay = (-t / tau).exp();
        (
            x0 + v_inf * t + (v0 - v_inf) * tau * (1.0 - decay),
            v_inf + (v0 - v_inf) * decay,
        )
    };
    for substeps in [1, 4, 10] {
        let mut d = SimDevice::new(params, x0, v0).unwrap();
        for k in 1..=ticks {
            d.step(&f, dt, substeps);
            let (x, v) = at(k as f64 * dt);
            assert!(
                (d.position() - x).norm() < 1e-15,
                "substeps {substeps}, tick {k}"
            );
            assert!(
                (d.velocity() - v).norm() < 1e-14,
                "substeps {substeps}, tick {k}"
            );
        }
    }
}

#[test]
fn a_device_whose_period_changes_takes_the_exact_step_of_each() {
    let (params, x0, v0, f) = friction_free();
    let mut d = SimDevice::new(params, x0, v0).unwrap();
    let (mut x, mut v) = (x0, v0);
    for k in 0..40 {
        let dt = if k % 3 == 0 { 2.5e-3 } else { 1e-3 };
        d.step(&f, dt, 4);
        let (dx, v_next) = exact_linear_step(params.mass, params.damping, &v, &f, dt);
        (x, v) = (x + dx, v_next);
        assert!((d.position() - x).norm() < 1e-15, "tick {k}, dt {dt}");
        assert!((d.velocity() - v).norm() < 1e-15, "tick {k}, dt {dt}");
    }
}

#[test]
fn friction_decelerates_a_coasting_device_at_its_level_over_time() {
    // No damping: while it moves, friction is the constant μ against the motion, so the
    // speed falls by μ/m = 1 m/s², sub-step after sub-step.
    let mut d = coasting_device();
    for _ in 0..20 {
        d.step(&Vector::zeros(), 1e-3, 4);
    }
    assert!((d.velocity().x - 0.03).abs() < 1e-12, "{}", d.velocity().x);
    // x = v0 t − ½ a t².
    assert!((d.position().x - (0.05 * 0.02 - 0.5 * 0.02 * 0.02)).abs() < 1e-12);
}

#[test]
fn a_device_breaks_away_from_rest_with_the_force_beyond_static_friction() {
    let params = DeviceParams {
        mass: 0.1,
        damping: 0.5,
        coulomb_friction: 0.2,
    };
    let mut d = SimDevice::new(params, Point::origin(), Vector::zeros()).unwrap();
    let f = Vector::new(0.45, 0.0, 0.0);
    d.step(&f, 1e-3, 1);
    // At rest static friction takes μ of the push; what is left accelerates it.
    let (dx, v) = exact_linear_step(
        0.1,
        0.5,
        &Vector::zeros(),
        &Vector::new(0.25, 0.0, 0.0),
        1e-3,
    );
    assert!((d.velocity() - v).norm() < 1e-18 && (d.position().coords - dx).norm() < 1e-18);
}

#[test]
fn friction_that_would_reverse_a_substep_stops_the_device_half_way() {
    let params = DeviceParams {
        mass: 0.1,
        damping: 0.0,
        coulomb_friction: 0.1,
    };
    let v0 = Vector::new(4e-4, 0.0, 0.0);
    let mut d = SimDevice::new(params, Point::origin(), v0).unwrap();
    d.step(&Vector::zeros(), 1e-3, 1);
    // Under μ against it the step would end at 4e-4 − 1e-3 m/s, reversed: the device
    // stops instead, having moved half that step's displacement.
    let (dx, v) = exact_linear_step(0.1, 0.0, &v0, &Vector::new(-0.1, 0.0, 0.0), 1e-3);
    assert!(v.x < 0.0);
    assert_eq!(d.velocity(), Vector::zeros());
    assert!(
        (d.position().x - 0.5 * dx.x).abs() < 1e-20,
        "{} against {}",
        d.position().x,
        0.5 * dx.x
    );
}

#[test]
fn coulomb_friction_holds_below_its_level_and_subtracts_above_it() {
    let params = DeviceParams {
        mass: 0.1,
        damping: 0.5,
        coulomb_friction: 0.2,
    };
    let mut stuck = SimDevice::new(params, Point::origin(), Vector::zeros()).unwrap();
    for _ in 0..1000 {
        stuck.step(&Vector::new(0.15, 0.0, 0.0), 1e-3, 4);
    }
    assert_eq!(stuck.velocity(), Vector::zeros());
    assert_eq!(stuck.position(), Point::origin());

    let mut sliding = SimDevice::new(params, Point::origin(), Vector::zeros()).unwrap();
    for _ in 0..5000 {
        sliding.step(&Vector::new(0.0, 0.45, 0.0), 1e-3, 4);
    }
    // Steady: 0 = F − μ − b v.
    assert!(
        (sliding.velocity().y - (0.45 - 0.2) / 0.5).abs() < 1e-6,
        "{}",
        sliding.velocity().y
    );
}

#[test]
fn coulomb_friction_stops_a_coasting_device_without_reversing_it() {
    let mut d = coasting_device();
    let mut min_v = f64::INFINITY;
    for _ in 0..200 {
        d.step(&Vector::zeros(), 1e-3, 4);
        min_v = min_v.min(d.velocity().x);
    }
    // Deceleration μ/m = 1 m/s² stops 0.05 m/s in 50 ms after 1.25 mm.
    assert_eq!(d.velocity(), Vector::zeros());
    assert!(min_v >= 0.0);
    assert!(
        (d.position().x - 0.00125).abs() < 2e-5,
        "{}",
        d.position().x
    );
}

#[test]
fn scripted_inputs_take_their_documented_values() {
    let line: Path = LineSegment::new(Point::origin(), Point::new(1.0, 0.0, 0.0))
        .unwrap()
        .into();
    let x = Point::new(0.5, 0.01, 0.0);
    let dir = Unit::new_normalize(Vector::new(0.0, 3.0, 4.0));
    let mut step = HandInput::Step {
        magnitude: 2.0,
        direction: dir,
        start: 0.1,
    };
    assert_eq!(step.force(0.05, &x, &line), Vector::zeros());
    assert!((step.force(0.1, &x, &line) - Vector::new(0.0, 1.2, 1.6)).norm() < 1e-12);
    let mut ramp = HandInput::Ramp {
        magnitude: 1.0,
        direction: dir,
        start: 1.0,
        duration: 2.0,
    };
    assert!((ramp.force(2.0, &x, &line).norm() - 0.5).abs() < 1e-12);
    assert!((ramp.force(9.0, &x, &line).norm() - 1.0).abs() < 1e-12);
    let mut sine = HandInput::Sinusoid {
        magnitude: 0.3,
        direction: dir,
        start: 0.0,
        frequency: 2.0,
        phase: 0.0,
    };
    assert!((sine.force(0.125, &x, &line).dot(&dir) - 0.3).abs() < 1e-12);
    let mut table = HandInput::Table {
        t: vec![0.0, 1.0],
        f: vec![Vector::zeros(), Vector::new(1.0, 2.0, 0.0)],
    };
    assert!((table.force(0.25, &x, &line) - Vector::new(0.25, 0.5, 0.0)).norm() < 1e-12);
    assert_eq!(table.force(5.0, &x, &line), Vector::new(1.0, 2.0, 0.0));
    let mut tangent = HandInput::tangent(0.4, 0.0, TrackingConfig::default()).unwrap();
    assert!((tangent.force(0.0, &x, &line) - Vector::new(0.4, 0.0, 0.0)).norm() < 1e-12);
}

#[test]
fn the_pointer_hand_is_a_saturated_spring_damper_that_lets_go_without_a_target() {
    use vguide_sim::input::PointerHand;
    let path: Path = LineSegment::new(Point::origin(), Point::new(0.1, 0.0, 0.0))
        .unwrap()
        .into();
    let mut input = HandInput::Pointer(Box::new(PointerHand::new(100.0, 2.0, 1.5)));
    let target = input.pointer().unwrap();
    let x = Point::new(0.01, 0.0, 0.0);
    assert_eq!(
        input.force(0.0, &x, &path),
        Vector::zeros(),
        "no target: no force"
    );
    target.store(&Vector::new(0.015, 0.002, 0.0));
    // At rest (same point twice): k (target − x).
    let f = input.force(0.001, &x, &path);
    assert!((f - Vector::new(0.5, 0.2, 0.0)).norm() < 1e-12, "{f}");
    // Moving at 0.1 m/s along x: the damper takes b·v off.
    let x2 = Point::new(0.0101, 0.0, 0.0);
    let f2 = input.force(0.002, &x2, &path);
    let expected = Vector::new(100.0 * 0.0049 - 2.0 * 0.1, 0.2, 0.0);
    assert!((f2 - expected).norm() < 1e-9, "{f2} vs {expected}");
    // Far away: saturated at 1.5 N, pointing at the target.
    target.store(&Vector::new(1.0, 0.0, 0.0));
    let f3 = input.force(0.003, &x2, &path);
    assert!((f3.norm() - 1.5).abs() < 1e-12 && f3.x > 0.0, "{f3}");
    target.clear();
    assert_eq!(input.force(0.004, &x2, &path), Vector::zeros(), "let go");
}
