//! Reference geometry of a linear tet: shape-function gradients and volume.

use nalgebra::{Matrix3, Vector3};

/// Gradients `dN_a/dX` of the four linear shape functions (barycentric coordinates) and the
/// reference volume, computed once per element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TetGeometry {
    pub grad: [Vector3<f64>; 4],
    pub volume: f64,
}

impl TetGeometry {
    /// `None` for a degenerate tet. The volume is signed: negative for an inverted tet.
    pub fn new(x: [[f64; 3]; 4]) -> Option<Self> {
        let p = |i: usize| Vector3::new(x[i][0], x[i][1], x[i][2]);
        let j = Matrix3::from_columns(&[p(1) - p(0), p(2) - p(0), p(3) - p(0)]);
        let det = j.determinant();
        let jinv_t = j.try_inverse()?.transpose();
        // N1..N3 = rows of J^-1 applied to (X - X0); N0 = 1 - N1 - N2 - N3.
        let g1 = jinv_t.column(0).into_owned();
        let g2 = jinv_t.column(1).into_owned();
        let g3 = jinv_t.column(2).into_owned();
        Some(Self {
            grad: [-(g1 + g2 + g3), g1, g2, g3],
            volume: det / 6.0,
        })
    }
}
