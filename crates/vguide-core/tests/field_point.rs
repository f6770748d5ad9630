//! Where the controller evaluates the field, and how a demonstrated pause scales it: tests
//! written from the controller's mutation run.

use vguide_core::prelude::*;

fn line() -> Path {
    LineSegment::new(Point::origin(), Point::new(0.2, 0.0, 0.0))
        .unwrap()
        .into()
}

fn controller(fixture: Fixture, field_at: FieldAt, pauses: PauseSchedule) -> Controller {
    let field = GuidanceField::new(line(), SpeedProfile::constant(0.05).unwrap(), 50.0, 0.01)
        .unwrap()
        .with_pauses(pauses);
    Controller::new(
        field,
        fixture,
        Coupling::TABLE_I,
        ForceLimit::new(3.3).unwrap(),
        TrackingConfig::default(),
        field_at,
    )
    .unwrap()
}

fn at(x: f64) -> MasterSample {
    MasterSample {
        position: Point::new(x, 0.0, 0.0),
        velocity: Vector::zeros(),
    }
}

#[test]
fn a_proxy_fixture_asked_for_the_field_at_the_proxy_tracks_the_proxy() {
    let mut c = controller(
        vguide_testkit::passive_with_speed_guidance(),
        FieldAt::Proxy,
        PauseSchedule::empty(),
    );
    c.place_proxy(Point::new(0.02, 0.0, 0.0), Vector::zeros())
        .unwrap();
    let out = c.tick(&at(0.06), 1e-3);
    assert!(
        (out.field.s - 0.02).abs() < 1e-3,
        "s = {} (the proxy is at 0.02)",
        out.field.s
    );
}

#[test]
fn a_baseline_asked_for_the_field_at_the_proxy_tracks_the_master() {
    // A baseline has no proxy of its own: the field is the master's, this tick's.
    let impedance = Fixture::Impedance(SpeedLoopParams {
        speed_guidance: true,
        k_pf: 5.0,
        f_push: 0.0,
    });
    let mut c = controller(impedance, FieldAt::Proxy, PauseSchedule::empty());
    c.tick(&at(0.02), 1e-3);
    let out = c.tick(&at(0.06), 1e-3);
    assert!((out.field.s - 0.06).abs() < 1e-9, "s = {}", out.field.s);
}

#[test]
fn a_pause_holds_the_desired_speed_and_push_at_zero_then_fades_them_back() {
    let pauses = PauseSchedule::new(
        vec![Pause {
            s: 0.05,
            dwell_s: 0.1,
        }],
        0.2,
        PauseSchedule::DEFAULT_REACH_M,
        0.2,
    )
    .unwrap();
    let active = Fixture::Active(SpeedLoopParams {
        speed_guidance: true,
        k_pf: 5.0,
        f_push: 0.3,
    });
    let mut c = controller(active, FieldAt::Master, pauses);
    let free = c.tick(&at(0.02), 1e-3);
    assert!((free.field.desired_speed - 0.05).abs() < 1e-12);
    // At the pause point: held at zero for the dwell.
    let mut held = Vec::new();
    for _ in 0..50 {
        held.push(c.tick(&at(0.0505), 1e-3).field);
    }
    assert!(
        held.iter()
            .all(|f| f.desired_speed == 0.0 && f.push_factor == 0.0)
    );
    // After the dwell, fading back in: strictly between zero and the full values.
    let mut fading = None;
    for _ in 0..200 {
        let f = c.tick(&at(0.0505), 1e-3).field;
        if f.desired_speed > 0.0 {
            fading = Some(f);
            break;
        }
    }
    let f = fading.expect("guidance fades back in after the dwell");
    assert!(f.desired_speed < 0.05 && f.push_factor < 1.0, "{f:?}");
    assert!((f.desired_speed / 0.05 - f.push_factor / free.field.push_factor).abs() < 1e-9);
}
