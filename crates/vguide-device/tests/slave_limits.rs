//! A slave's limits: each breaks exactly at its bound, in the stated order, and NaN
//! never passes.

use vguide_core::path::{Point, Vector};
use vguide_device::device::Workspace;
use vguide_device::slave::{SlaveFault, SlaveLimits};

fn limits() -> SlaveLimits {
    let workspace = Workspace {
        min: Point::new(-0.1, -0.05, 0.0),
        max: Point::new(0.1, 0.05, 0.2),
    };
    SlaveLimits::new(workspace, 0.25, 50.0, 2.0).unwrap()
}

#[test]
fn each_limit_breaks_at_its_bound() {
    let l = limits();
    let inside = Point::new(0.0, 0.0, 0.1);
    let slow = Vector::new(0.0, 0.2, 0.0);
    assert_eq!(
        l.check_measured(&inside, &slow, 50.0),
        None,
        "on the bounds"
    );
    assert_eq!(l.check_setpoint(&Point::new(0.1, 0.05, 0.2), &slow), None);
    assert!(matches!(
        l.check_measured(&inside, &slow, 50.1),
        Some(SlaveFault::Watchdog { limit_ms: 50.0, .. })
    ));
    match l.check_setpoint(&Point::new(0.0, 0.051, 0.1), &slow) {
        Some(SlaveFault::Workspace {
            what, axis, max_mm, ..
        }) => {
            assert_eq!((what, axis), ("set-point", 1));
            assert!((max_mm - 50.0).abs() < 1e-9);
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        l.check_measured(&inside, &Vector::new(0.2, 0.0, 0.151), 1.0),
        Some(SlaveFault::Velocity {
            what: "measured_cv",
            ..
        })
    ));
    // The age is checked first, then the position, then the speed.
    let far = Point::new(0.3, 0.0, 0.1);
    let fast = Vector::new(1.0, 0.0, 0.0);
    assert!(matches!(
        l.check_measured(&far, &fast, 99.0),
        Some(SlaveFault::Watchdog { .. })
    ));
    assert!(matches!(
        l.check_measured(&far, &fast, 1.0),
        Some(SlaveFault::Workspace { axis: 0, .. })
    ));
}

#[test]
fn nan_breaks_every_limit_and_forces_saturate() {
    let l = limits();
    let inside = Point::new(0.0, 0.0, 0.1);
    let nan = f64::NAN;
    assert!(l.check_measured(&inside, &Vector::zeros(), nan).is_some());
    assert!(
        l.check_setpoint(&Point::new(nan, 0.0, 0.1), &Vector::zeros())
            .is_some()
    );
    assert!(
        l.check_setpoint(&inside, &Vector::new(0.0, nan, 0.0))
            .is_some()
    );
    let f = l.saturate(&Vector::new(3.0, 4.0, 0.0));
    assert!((f.norm() - 2.0).abs() < 1e-12 && (f.x / f.y - 0.75).abs() < 1e-12);
    assert_eq!(
        l.saturate(&Vector::new(0.3, 0.0, 0.0)),
        Vector::new(0.3, 0.0, 0.0)
    );
    assert_eq!(l.saturate(&Vector::new(nan, 0.0, 0.0)), Vector::zeros());
}

#[test]
fn bad_limits_are_refused_by_name() {
    let ok = Workspace {
        min: Point::new(-0.1, -0.1, -0.1),
        max: Point::new(0.1, 0.1, 0.1),
    };
    let flat = Workspace {
        min: Point::new(-0.1, 0.1, -0.1),
        max: Point::new(0.1, 0.1, 0.1),
    };
    let e = SlaveLimits::new(flat, 0.25, 50.0, 2.0).unwrap_err();
    assert_eq!(e.name, "workspace");
    assert!(e.to_string().contains("axis 1"), "{e}");
    assert_eq!(
        SlaveLimits::new(ok, 0.0, 50.0, 2.0).unwrap_err().name,
        "max_speed"
    );
    assert_eq!(
        SlaveLimits::new(ok, 0.25, 0.5, 2.0).unwrap_err().name,
        "watchdog_ms"
    );
    assert_eq!(
        SlaveLimits::new(ok, 0.25, 50.0, f64::NAN).unwrap_err().name,
        "max_force"
    );
}
