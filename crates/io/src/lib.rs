//! File formats: volume meshes (native JSON, Gmsh, VTK, Abaqus), surfaces (STL, OBJ), motion
//! capture (TRC, CSV), and VTU output for ParaView.

// Numeric kernels index vectors, matrices and node lists by the same loop variables as the
// formulas they transcribe (`for a in 0..4`); iterator chains would hide that.
#![allow(clippy::needless_range_loop)]

pub mod abaqus;
pub mod curves;
pub mod diagnostics;
pub mod gmsh;
pub mod json_mesh;
pub mod mesh_file;
pub mod mesh_read;
pub mod niftysim;
pub mod surface;
pub mod trace;
pub mod view_surface;
pub mod vtk;
pub mod vtu;
pub(crate) mod xml;
