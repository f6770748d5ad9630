//! The trial loop hands the controller's tracked projection of the master to the
//! simulated operator instead of searching the path a second time. That shortcut must
//! change nothing: run side by side, an operator that searches for itself and one that
//! takes the controller's answer give bit-identical hand forces, tick after tick, on a
//! recorded guide (a polyline) and on the circle.

use vguide_core::controller::MasterSample;
use vguide_core::path::Curve;
use vguide_experiment::config::ExperimentConfig;
use vguide_experiment::protocol::{self, Condition, Target};
use vguide_sim::operator::{Operator, Tracked};

/// Runs `ticks` of the passive-with-speed-guidance condition on `target`, returning how
/// many ticks the operator took the controller's projection.
fn side_by_side(target: &Target, ticks: usize) -> usize {
    let dir = std::env::temp_dir().join("vguide-test-shared-tracking");
    let config = ExperimentConfig::default();
    let mut scenario = protocol::scenario_config(&config, &Condition::PASSIVE_SG, target, &dir)
        .build()
        .unwrap();
    let path = scenario.controller.field().path().clone();
    let params = config.operator.draw(0.06, 3).unwrap();
    let tracking = scenario.controller.tracker().config();
    let mut own = Operator::new(
        params,
        &path,
        scenario.dt,
        config.protocol.bin_length,
        tracking,
        7,
    )
    .unwrap();
    let start = path.point_and_tangent(0.0).0;
    own.start_pass(&path, &start);
    let mut taking = own.clone();
    let mut shared = 0;
    for k in 0..ticks {
        let master = MasterSample {
            position: scenario.device.position(),
            velocity: scenario.device.velocity(),
        };
        let before = scenario
            .controller
            .tick_tracker()
            .expect("the field is at the master");
        let out = scenario.controller.tick(&master, scenario.dt);
        assert!(out.fault.is_none());
        let hand = own.force(&path, &master.position, &master.velocity, &out.force);
        let tracked = Tracked {
            before: &before,
            after: scenario.controller.tracker(),
            s: out.field.s,
            tangent: out.field.tangent,
        };
        if taking.tracker().in_step_with(&before) {
            shared += 1;
        }
        let taken = taking.force_tracked(
            &path,
            (&master.position, &master.velocity, &out.force),
            &tracked,
        );
        assert_eq!(hand, taken, "tick {k}: the hand forces differ");
        assert_eq!(own.progress(), taking.progress(), "tick {k}");
        scenario
            .device
            .step(&(out.force + hand), scenario.dt, scenario.substeps);
    }
    shared
}

#[test]
fn taking_the_controllers_projection_changes_no_bit_of_the_hand_force() {
    let dir = std::env::temp_dir().join("vguide-test-shared-tracking");
    let guide = protocol::synthesise_demonstration(2, &dir.join("demo.guide.json")).unwrap();
    for (name, target) in [
        ("recorded guide", protocol::trajectory_target(&guide)),
        ("circle", protocol::circle_targets()[2].clone()),
    ] {
        let ticks = 6000;
        let shared = side_by_side(&target, ticks);
        eprintln!(
            "{name}: the operator took the controller's projection on {shared} of {ticks} ticks"
        );
        // The shortcut is really taken: all but the ticks before the trackers fall in step.
        assert!(shared >= ticks - 5, "{name}: only {shared} of {ticks}");
    }
}
