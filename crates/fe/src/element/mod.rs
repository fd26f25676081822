//! Element kernels. Each takes the reference geometry of one tet and its nodal unknowns and
//! returns the element energy, residual and consistent tangent in fixed-size matrices; no
//! kernel allocates.
//!
//! Sign convention: `residual = f_int - f_ext`, `tangent = d residual / d unknowns`.

pub mod beam;
pub mod discrete_shell;
pub mod embedded;
mod geometry;
mod kinematics;
pub mod membrane;
pub mod mini;
mod mixed_point;
pub mod sheet_law;
pub mod tet10;
pub mod tet4;

pub use geometry::TetGeometry;
pub use kinematics::{deformation_gradient, strain_displacement};

use nalgebra::{SMatrix, SVector};

/// What an element contributes for `N` local unknowns.
#[derive(Debug, Clone, Copy)]
pub struct ElementOutput<const N: usize> {
    pub energy: f64,
    pub residual: SVector<f64, N>,
    pub tangent: SMatrix<f64, N, N>,
}

impl<const N: usize> ElementOutput<N> {
    pub fn zeros() -> Self {
        Self {
            energy: 0.0,
            residual: SVector::zeros(),
            tangent: SMatrix::zeros(),
        }
    }
}

impl<const N: usize> Default for ElementOutput<N> {
    fn default() -> Self {
        Self::zeros()
    }
}

/// An element turned inside out (`J <= 0` at a quadrature point) or a material point whose
/// state is not finite.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ElementFailure {
    #[error("element inverted (J = {jacobian:.3e} at a quadrature point)")]
    Inverted { jacobian: f64 },
    #[error("bubble condensation did not converge")]
    Condensation,
}

#[cfg(test)]
mod tests;
