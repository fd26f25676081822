//! File formats: the native JSON mesh and VTK XML (`.vtu`) output for ParaView.

pub mod json_mesh;
pub mod vtu;
