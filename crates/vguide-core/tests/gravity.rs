//! The gravity model and its least-squares fit, against models built by hand.

use nalgebra::Matrix3;
use vguide_core::gravity::GravityModel;
use vguide_core::path::{Point, Vector};

/// The `(pose, holding force)` pairs a model gives at `poses`.
fn held_at(model: &GravityModel, poses: &[Point]) -> Vec<(Point, Vector)> {
    poses.iter().map(|p| (*p, model.force(p))).collect()
}

#[test]
fn one_pose_gives_a_constant_model_and_bad_models_are_refused() {
    let m = GravityModel::fit(&[(Point::new(0.01, 0.0, 0.0), Vector::new(0.0, 0.0, 0.3))]).unwrap();
    assert_eq!(m.constant, Vector::new(0.0, 0.0, 0.3));
    assert_eq!(m.gradient, Matrix3::zeros());
    assert_eq!(
        m.force(&Point::new(1.0, 2.0, 3.0)),
        Vector::new(0.0, 0.0, 0.3)
    );
    assert!(GravityModel::fit(&[]).is_none());
    assert!(GravityModel::constant(Vector::new(0.0, 0.0, 11.0)).is_err());
    assert!(GravityModel::constant(Vector::new(f64::NAN, 0.0, 0.0)).is_err());
}

#[test]
fn poses_spanning_space_recover_an_affine_model_exactly() {
    let c = Vector::new(0.01, -0.02, 0.3);
    let g = Matrix3::new(0.5, 0.0, 0.1, 0.0, -0.3, 0.0, 0.2, 0.0, 1.5);
    let truth = GravityModel::affine(c, g).unwrap();
    let poses = [
        Point::new(0.0, 0.0, 0.0),
        Point::new(0.03, 0.0, 0.0),
        Point::new(0.0, 0.03, 0.0),
        Point::new(0.0, 0.0, 0.03),
        Point::new(-0.02, 0.01, 0.02),
    ];
    let samples = held_at(&truth, &poses);
    let fit = GravityModel::fit(&samples).unwrap();
    assert!((fit.constant - c).norm() < 1e-12, "{:?}", fit.constant);
    assert!((fit.gradient - g).norm() < 1e-9, "{:?}", fit.gradient);
}

#[test]
fn coplanar_poses_fall_back_to_the_mean_force() {
    let samples: Vec<(Point, Vector)> = (0..6)
        .map(|k| {
            let p = Point::new(0.01 * k as f64, 0.02 * (k % 2) as f64, 0.0);
            (p, Vector::new(0.0, 0.0, 0.3 + 0.01 * k as f64))
        })
        .collect();
    let fit = GravityModel::fit(&samples).unwrap();
    assert_eq!(fit.gradient, Matrix3::zeros());
    assert!((fit.constant.z - 0.325).abs() < 1e-12, "{:?}", fit.constant);
}

#[test]
fn four_poses_not_in_a_plane_are_enough_for_the_affine_model() {
    let c = Vector::new(0.0, 0.05, 0.4);
    let g = Matrix3::new(2.0, 0.0, 0.0, 0.0, -1.0, 0.5, 0.0, 0.0, 3.0);
    let truth = GravityModel::affine(c, g).unwrap();
    let poses = [
        Point::origin(),
        Point::new(0.02, 0.0, 0.0),
        Point::new(0.0, 0.02, 0.0),
        Point::new(0.0, 0.0, 0.02),
    ];
    let samples = held_at(&truth, &poses);
    let fit = GravityModel::fit(&samples).unwrap();
    assert!((fit.constant - c).norm() < 1e-12, "{:?}", fit.constant);
    assert!((fit.gradient - g).norm() < 1e-9, "{:?}", fit.gradient);
    // Three of them are too few: the mean force.
    let fit = GravityModel::fit(&samples[..3]).unwrap();
    assert_eq!(fit.gradient, Matrix3::zeros());
    let mean = samples[..3].iter().map(|(_, f)| f).sum::<Vector>() / 3.0;
    assert!((fit.constant - mean).norm() < 1e-15);
}

#[test]
fn the_limit_allows_exactly_10_n_and_the_refusal_names_the_norm() {
    // |(0, 6, 8)| is 10 exactly.
    assert!(GravityModel::constant(Vector::new(0.0, 6.0, 8.0)).is_ok());
    let message = GravityModel::constant(Vector::new(0.0, 6.0, 8.5))
        .unwrap_err()
        .to_string();
    assert!(
        message.starts_with("gravity_compensation = 10.4"),
        "{message}"
    );
    assert!(message.contains("at most 10 N"), "{message}");
    // A non-finite gradient entry is refused as well as a non-finite constant.
    let mut g = Matrix3::zeros();
    g[(2, 1)] = f64::INFINITY;
    assert!(GravityModel::affine(Vector::zeros(), g).is_err());
}

#[test]
fn a_fit_whose_constant_breaks_the_limit_falls_back_to_the_mean_force() {
    // f(x) = (0, 0, −15 N) + 100 N/m · x around (0, 0, 0.15 m): the forces there are about
    // 1 N, but the affine model's constant, its force at the origin, is 15 N.
    let f = |p: &Point| Vector::new(0.0, 0.0, -15.0) + 100.0 * p.coords;
    let centre = Point::new(0.0, 0.0, 0.15);
    let offsets = [
        Vector::new(0.01, 0.0, 0.0),
        Vector::new(-0.01, 0.0, 0.0),
        Vector::new(0.0, 0.01, 0.0),
        Vector::new(0.0, -0.01, 0.0),
        Vector::new(0.0, 0.0, 0.01),
        Vector::new(0.0, 0.0, -0.01),
    ];
    let samples: Vec<(Point, Vector)> = offsets
        .iter()
        .map(|d| (centre + d, f(&(centre + d))))
        .collect();
    let fit = GravityModel::fit(&samples).unwrap();
    // The offsets cancel, so the mean force is f(centre) = 0.
    assert_eq!(fit.gradient, Matrix3::zeros());
    assert!(fit.constant.norm() < 1e-12, "{:?}", fit.constant);
}

#[test]
fn poses_a_nanometre_off_a_plane_give_the_mean_force_not_a_steep_gradient() {
    // Four poses, the last 1 nm off the plane z = 0, and 1 µN of disagreement there: an
    // affine fit would read a gradient of about 1000 N/m out of the plane (100 N at 0.1 m).
    let samples = [
        (Point::origin(), Vector::new(0.0, 0.0, 0.3)),
        (Point::new(0.03, 0.0, 0.0), Vector::new(0.0, 0.0, 0.3)),
        (Point::new(0.0, 0.03, 0.0), Vector::new(0.0, 0.0, 0.3)),
        (
            Point::new(0.03, 0.03, 1e-9),
            Vector::new(0.0, 0.0, 0.3 + 1e-6),
        ),
    ];
    let fit = GravityModel::fit(&samples).unwrap();
    assert_eq!(fit.gradient, Matrix3::zeros());
    assert!(
        (fit.constant.z - (0.3 + 0.25e-6)).abs() < 1e-15,
        "{:?}",
        fit.constant
    );
    // The same poses with the last 3 cm off the plane span space: no fallback.
    let mut spread = samples;
    spread[3].0.z = 0.03;
    assert_ne!(
        GravityModel::fit(&spread).unwrap().gradient,
        Matrix3::zeros()
    );
    // Poses all at one point have no spread at all.
    let same = [(Point::new(0.01, 0.0, 0.0), Vector::new(0.0, 0.0, 0.2)); 5];
    let fit = GravityModel::fit(&same).unwrap();
    assert_eq!(
        (fit.gradient, fit.constant),
        (Matrix3::zeros(), Vector::new(0.0, 0.0, 0.2))
    );
}

#[test]
fn the_span_test_is_relative_so_poses_a_tenth_of_a_millimetre_apart_fit_too() {
    // The poses' scatter is about 1e-8 m² here against 1e-3 m² for poses 3 cm apart; only
    // its smallest eigenvalue against its largest decides whether they span space.
    let c = Vector::new(0.01, 0.0, 0.3);
    let g = Matrix3::new(1.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, -1.0);
    let truth = GravityModel::affine(c, g).unwrap();
    let poses = [
        Point::new(0.0, 0.0, 0.0),
        Point::new(1e-4, 0.0, 0.0),
        Point::new(0.0, 1e-4, 0.0),
        Point::new(0.0, 0.0, 1e-4),
        Point::new(1e-4, 1e-4, 1e-4),
    ];
    let samples = held_at(&truth, &poses);
    let fit = GravityModel::fit(&samples).unwrap();
    assert!((fit.gradient - g).norm() < 1e-8, "{:?}", fit.gradient);
    assert!((fit.constant - c).norm() < 1e-12, "{:?}", fit.constant);
}
