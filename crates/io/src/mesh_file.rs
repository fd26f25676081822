//! Reading and writing a volume mesh by file extension: `.json` (native), `.msh` (Gmsh),
//! `.vtu` / `.vtk` (VTK), `.inp` (Abaqus); `.xml` (a NiftySim model, read only: its nodes,
//! tets, element sets as regions and constraint/plate node sets).

use mammasim_fe::mesh::Mesh;
use std::path::Path;

use crate::diagnostics::extension;

#[derive(Debug, thiserror::Error)]
pub enum MeshFileError {
    #[error("{0}: unknown mesh format (use .json, .msh, .vtu, .vtk, .inp or a NiftySim .xml)")]
    UnknownFormat(String),
    #[error(transparent)]
    Json(#[from] super::json_mesh::JsonMeshError),
    #[error(transparent)]
    Gmsh(#[from] super::gmsh::MshError),
    #[error(transparent)]
    Vtk(#[from] super::vtk::VtkError),
    #[error(transparent)]
    Abaqus(#[from] super::abaqus::InpError),
    #[error(transparent)]
    NiftySim(#[from] super::niftysim::NiftySimError),
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

/// Reads a volume mesh, choosing the reader from the extension.
pub fn read_mesh_file(path: &Path) -> Result<Mesh, MeshFileError> {
    match extension(path).as_str() {
        "json" => Ok(super::json_mesh::read_json_mesh_file(path)?),
        "msh" => Ok(super::gmsh::read_msh_file(path)?),
        "vtu" | "vtk" => Ok(super::vtk::read_vtk_file(path)?.mesh),
        "inp" => Ok(super::abaqus::read_inp_file(path)?),
        "xml" => Ok(super::niftysim::read_niftysim_file(path)?.to_mesh()?),
        _ => Err(MeshFileError::UnknownFormat(path.display().to_string())),
    }
}

/// Writes a volume mesh, choosing the writer from the extension.
pub fn write_mesh_file(path: &Path, mesh: &Mesh) -> Result<(), MeshFileError> {
    let io = |source| MeshFileError::Io {
        path: path.display().to_string(),
        source,
    };
    let bytes: Vec<u8> = match extension(path).as_str() {
        "json" => super::json_mesh::write_json_mesh(mesh).into_bytes(),
        "msh" => super::gmsh::write_msh41(mesh).into_bytes(),
        "inp" => super::abaqus::write_inp(mesh).into_bytes(),
        "vtu" => {
            let region: Vec<f64> = mesh.tet_region.iter().map(|&r| r as f64).collect();
            let mut buf = Vec::new();
            super::vtu::write_vtu(
                &mut buf,
                &mesh.nodes,
                &mesh.tets,
                &[],
                &[super::vtu::VtuField {
                    name: "region",
                    components: 1,
                    values: &region,
                }],
            )
            .map_err(io)?;
            buf
        }
        _ => return Err(MeshFileError::UnknownFormat(path.display().to_string())),
    };
    std::fs::write(path, bytes).map_err(io)
}
