//! The gravity model and its least-squares fit, against models built by hand.

use nalgebra::Matrix3;
use vguide_core::gravity::GravityModel;
use vguide_core::path::{Point, Vector};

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
    let samples: Vec<(Point, Vector)> = poses.iter().map(|p| (*p, truth.force(p))).collect();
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
