//! 3-DOF: a 5 cm circle, the `tangent` hand input and the passive fixture. After the first
//! lap the master stays within 1 mm of the circle, at the speed the 1-DOF fixed point
//! predicts.

use vguide_core::prelude::*;
use vguide_sim::Scenario;
use vguide_sim::analytic::passive_steady_speed;
use vguide_sim::device::{DeviceParams, SimDevice};
use vguide_sim::input::HandInput;

#[test]
fn passive_fixture_holds_the_tangent_follower_on_a_circle_at_the_fixed_point_speed() {
    let radius = 0.05;
    let center = Point::new(0.1, -0.02, 0.03);
    let normal = Vector::new(0.2, -0.1, 1.0);
    let circle = Circle::new(center, radius, normal).unwrap();
    let lap = circle.length();
    let params = PassiveParams {
        speed_guidance: true,
        ..PassiveParams::TABLE_I
    };
    let (desired, hand) = (0.1, 0.2);
    let controller = vguide_testkit::ControllerBuilder::on(circle.clone().into())
        .speed(desired)
        .end_ramp(0.0)
        .build();
    // Start on the circle, 2 mm outside it, at rest.
    let start = circle.point(0.0) + (circle.point(0.0) - center) * (0.002 / radius);
    let dt = 1e-3;
    let mut scenario = Scenario {
        dt,
        ticks: 8000,
        substeps: 4,
        controller,
        device: SimDevice::new(
            DeviceParams {
                mass: 0.06,
                damping: 0.0,
                coulomb_friction: 0.0,
            },
            start,
            Vector::zeros(),
        )
        .unwrap(),
        input: HandInput::tangent(hand, 0.0, TrackingConfig::default()).unwrap(),
        warnings: Vec::new(),
        passivity: vguide_device::passivity::PassivityObserver::new(
            vguide_device::passivity::PassivityMode::Observe,
            0.0,
        ),
        force_limit_n: 1e9,
        slave: None,
        weight: vguide_core::path::Vector::zeros(),
        gravity: None,
    };
    let records = scenario.run_to_vec();

    // Distance travelled along the path, unwrapped, to find the end of the first lap.
    let mut travelled = 0.0;
    let mut first_lap_end = None;
    for w in records.windows(2) {
        let mut ds = w[1].s - w[0].s;
        if ds < -lap / 2.0 {
            ds += lap;
        }
        travelled += ds;
        if travelled >= lap && first_lap_end.is_none() {
            first_lap_end = Some(w[1].t);
        }
    }
    let first_lap_end = first_lap_end.expect("the follower completes a lap");
    assert!(
        travelled > 2.0 * lap,
        "needs more than two laps to judge the speed, got {:.2}",
        travelled / lap
    );
    let t_end = records.last().unwrap().t;

    let mut worst = 0.0f64;
    let (mut speed_sum, mut n) = (0.0, 0usize);
    for r in &records {
        if r.t >= first_lap_end {
            worst = worst.max(circle.nearest(&r.xm).distance);
        }
        if r.t >= t_end - 2.0 {
            speed_sum += r.vm.norm();
            n += 1;
        }
    }
    assert!(
        worst < 1e-3,
        "master strayed {:.3} mm from the circle after the first lap",
        worst * 1e3
    );

    let predicted = passive_steady_speed(&Coupling::TABLE_I, &params, hand, desired, 0.0);
    let mean_speed = speed_sum / n as f64;
    let rel = (mean_speed - predicted).abs() / predicted;
    assert!(
        rel < 0.01,
        "mean speed {mean_speed:.5} m/s vs fixed point {predicted:.5} m/s ({:.2}%)",
        rel * 100.0
    );
    eprintln!(
        "circle: first lap ends at {first_lap_end:.3} s; worst distance after it {:.3} mm; speed {mean_speed:.5} vs {predicted:.5} m/s",
        worst * 1e3
    );
}
