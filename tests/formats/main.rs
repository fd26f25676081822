//! The file formats against fixtures written by other tools (Gmsh, meshio, Abaqus input,
//! VTK, STL, OBJ, TRC), one binary.

mod io_gmsh_abaqus;
mod io_vtk_surface_trace;
