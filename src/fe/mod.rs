//! The numeric core: mesh, materials, elements, assembly, loads and solvers. Pure and
//! synchronous: no I/O, no async, no database.

pub mod element;
pub mod material;
pub mod mesh;
pub mod quadrature;
pub mod tensor;
