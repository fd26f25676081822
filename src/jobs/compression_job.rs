//! Running a `compression` job for the CLI and the service: loading the meshes and surfaces it
//! names (through a loader each front end provides) and writing its outputs.

use super::compression_spec::{CompressionSpec, LesionSpec, SurfaceSource};
use super::spec::{MeshSource, SpecError};
use crate::fe::mesh::Mesh;
use crate::io::surface::{write_stl_binary, Surface};
use crate::io::vtu::{write_vtu, VtuField};
use crate::study::lesion_compression::{CompressionInputs, CompressionOutcome, PartialCompression};

/// Loads a mesh named by a spec (`pointer` names the field for errors).
pub type MeshLoader<'a> = dyn Fn(&MeshSource, &str) -> Result<Mesh, SpecError> + 'a;
/// Loads a surface file (CLI only; the service takes inline surfaces).
pub type SurfaceLoader<'a> = dyn Fn(&str, &str) -> Result<Surface, SpecError> + 'a;

/// The lesion mesh, observed mesh and target surface of `spec`.
pub fn load_inputs(
    spec: &CompressionSpec,
    mesh: &MeshLoader,
    surface_file: &SurfaceLoader,
) -> Result<CompressionInputs, SpecError> {
    let lesion_mesh = match &spec.lesion {
        LesionSpec::Embedded { mesh: source, .. } => Some(mesh(source, "/lesion/mesh")?),
        _ => None,
    };
    let observed_mesh = match spec.observed.as_ref().and_then(|o| o.mesh.as_ref()) {
        Some(source) => Some(mesh(source, "/observed/mesh")?),
        None => None,
    };
    let load_surface = |source: &SurfaceSource, pointer: &str| -> Result<Surface, SpecError> {
        Ok(match source {
            SurfaceSource::File { file } => surface_file(file, &format!("{pointer}/file"))?,
            SurfaceSource::Inline {
                vertices,
                triangles,
            } => Surface {
                vertices: vertices.clone(),
                triangles: triangles.clone(),
            },
        })
    };
    let target = match &spec.target_surface {
        Some(t) => Some(load_surface(&t.surface, "/target_surface/surface")?),
        None => None,
    };
    let observed_surface = match spec.observed.as_ref().and_then(|o| o.surface.as_ref()) {
        Some(source) => Some(load_surface(source, "/observed/surface")?),
        None => None,
    };
    let reference_mesh = match &spec.reference {
        Some(r) => Some(mesh(&r.mesh, "/reference/mesh")?),
        None => None,
    };
    Ok(CompressionInputs {
        lesion_mesh,
        observed_mesh,
        target,
        reference_mesh,
        observed_surface,
    })
}

/// A named output: file name, content type, bytes.
pub type Output = (&'static str, &'static str, Vec<u8>);

/// The outputs of a finished compression job: the deformed breast (VTU, JSON) and, when the
/// lesion has a volume, the lesion before and after (VTU with displacement, STL and JSON of
/// the deformed surface).
pub fn outputs(o: &CompressionOutcome) -> std::io::Result<Vec<Output>> {
    let mut out = vec![
        (
            "mesh.vtu",
            "model/vtu+xml",
            super::output::deformed_vtu(&o.outcome)?,
        ),
        (
            "mesh.json",
            "application/json",
            super::output::deformed_json(&o.outcome).into_bytes(),
        ),
    ];
    if let (Some(before), Some(after)) = (&o.lesion_before, &o.lesion_after) {
        let u: Vec<f64> = before
            .nodes
            .iter()
            .zip(&after.nodes)
            .flat_map(|(a, b)| [b[0] - a[0], b[1] - a[1], b[2] - a[2]])
            .collect();
        let point = [VtuField {
            name: "displacement",
            components: 3,
            values: &u,
        }];
        let mut vtu = Vec::new();
        write_vtu(&mut vtu, &before.nodes, &before.tets, &point, &[])?;
        out.push(("lesion.vtu", "model/vtu+xml", vtu));
        let surface = after.to_surface();
        out.push(("lesion.stl", "model/stl", write_stl_binary(&surface)));
        let json = serde_json::json!({
            "vertices_mm": surface.vertices,
            "triangles": surface.triangles,
            "centroid_mm": o.report.lesion.centroid_after_mm,
        });
        out.push((
            "lesion.json",
            "application/json",
            json.to_string().into_bytes(),
        ));
    }
    Ok(out)
}

/// What a compression job stopped by its budget leaves: the breast at the last converged
/// increment (`partial.vtu`, with its displacement) and `partial.json` (load fraction reached,
/// increments, the lesion centroid carried there).
pub fn partial_outputs(
    nodes: &[[f64; 3]],
    tets: &[[usize; 4]],
    p: &PartialCompression,
) -> std::io::Result<Vec<Output>> {
    let u: Vec<f64> = p.displacement.iter().flatten().copied().collect();
    let point = [VtuField {
        name: "displacement",
        components: 3,
        values: &u,
    }];
    let mut vtu = Vec::new();
    write_vtu(&mut vtu, nodes, tets, &point, &[])?;
    let json = serde_json::to_vec_pretty(p).map_err(std::io::Error::other)?;
    Ok(vec![
        ("partial.vtu", "model/vtu+xml", vtu),
        ("partial.json", "application/json", json),
    ])
}
