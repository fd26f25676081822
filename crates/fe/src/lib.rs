//! The numeric core: mesh, materials, elements, assembly, loads and solvers. Pure and
//! synchronous: no I/O, no async, no database.

// Numeric kernels index vectors, matrices and node lists by the same loop variables as the
// formulas they transcribe (`for a in 0..4`); iterator chains would hide that.
#![allow(clippy::needless_range_loop)]

pub mod assembly;
pub mod beams;
pub mod cavity;
pub mod contact;
pub mod dofs;
pub mod dynamics;
pub mod element;
pub mod embedding;
pub mod fabric;
pub mod hyper_dual;
pub mod krylov;
pub mod linear;
pub mod load_curve;
pub mod loads;
pub mod mass;
pub mod mass_centre;
pub mod material;
pub mod mesh;
pub mod model;
pub mod ordering;
pub mod pattern;
pub mod placement;
pub mod post;
pub mod quadrature;
pub mod rigid_plate;
pub mod solver;
pub mod spatial;
mod subtree_factorization;
pub mod surface;
pub mod system;
pub mod tensor;
pub mod time_series;
pub mod units;

pub use model::{Constraint, Formulation, Model, Pressure, RigidPlate, Traction};
pub use solver::{solve_static, StaticOptions, StaticSolution};
