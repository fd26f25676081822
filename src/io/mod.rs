//! File formats: volume meshes (native JSON, Gmsh, VTK, Abaqus), surfaces (STL, OBJ), motion
//! capture (TRC, CSV), and VTU output for ParaView.

pub mod abaqus;
pub mod curves;
pub mod gmsh;
pub mod json_mesh;
pub mod mesh_file;
pub mod niftysim;
pub mod surface;
pub mod trace;
pub mod vtk;
pub mod vtu;
