//! `[device] gravity_compensation`: the table form of the master's gravity model
//! (`vguide_core::gravity`).

use serde::{Deserialize, Serialize};
use vguide_core::prelude::*;

/// `[device] gravity_compensation`: a constant force or an affine model.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(untagged)]
pub enum GravitySpec {
    /// `[fx, fy, fz]`, N.
    Constant([f64; 3]),
    /// `c + G x`.
    Affine {
        /// `c`, N.
        constant: [f64; 3],
        /// `G`, row by row, N/m.
        gradient: [[f64; 3]; 3],
    },
}

impl GravitySpec {
    /// The model, checked (finite, at most 10 N at the origin).
    pub fn model(&self) -> Result<vguide_core::gravity::GravityModel, crate::error::SimError> {
        use vguide_core::gravity::GravityModel;
        let built = match self {
            GravitySpec::Constant(c) => GravityModel::constant(Vector::from(*c)),
            GravitySpec::Affine { constant, gradient } => GravityModel::affine(
                Vector::from(*constant),
                nalgebra::Matrix3::from_row_slice(&gradient.concat()),
            ),
        };
        built.map_err(|e| crate::error::SimError::OutOfRange {
            key: "device.gravity_compensation".into(),
            value: format!("{self:?}"),
            range: e.to_string(),
        })
    }
}
