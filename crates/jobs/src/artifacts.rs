//! The files a job produces, the same from `mammasim run` (written into the output folder)
//! and from the service (stored with the job, served by `/mesh` and `/curves`): one list per
//! kind, built here and nowhere else.
//!
//! | kind | artifacts |
//! |---|---|
//! | static | `deformed.vtu`, `deformed.json`, `deformed_surface.stl`, `residual.csv` |
//! | compression | the static ones, and `lesion.vtu`, `lesion.stl`, `lesion.json` when the lesion has a volume; `partial.vtu`, `partial.json` when stopped by its budget |
//! | dynamic | `nipple_distance.csv` (lean) or `walking.csv` |
//! | calibrate | `rmse.csv`, `dl_curves.csv`, `trajectories.csv` |
//!
//! A `.csv` artifact is a curve: `/v1/jobs/{id}/curves/{name}` serves `{name}.csv`.

use mammasim_fe::solver::IterationRecord;
use mammasim_fe::surface::Surface;
use mammasim_io::curves::write_curves_csv;
use mammasim_io::surface::write_stl_binary;
use mammasim_io::vtu::{write_vtu, VtuField};
use mammasim_study::lesion_compression::{CompressionOutcome, PartialCompression};
use mammasim_study::StaticOutcome;

/// One output file of a job.
#[derive(Debug, Clone, PartialEq)]
pub struct Artifact {
    pub name: &'static str,
    pub media_type: &'static str,
    pub bytes: Vec<u8>,
}

impl Artifact {
    pub fn new(name: &'static str, media_type: &'static str, bytes: Vec<u8>) -> Self {
        Self {
            name,
            media_type,
            bytes,
        }
    }

    pub fn csv(name: &'static str, text: String) -> Self {
        Self::new(name, "text/csv", text.into_bytes())
    }

    /// The curve name of a `.csv` artifact.
    pub fn curve_name(&self) -> Option<&'static str> {
        self.name.strip_suffix(".csv")
    }
}

pub const VTU: &str = "model/vtu+xml";
pub const JSON: &str = "application/json";
pub const STL: &str = "model/stl";

fn vtu_bytes(
    nodes: &[[f64; 3]],
    tets: &[[usize; 4]],
    point: &[VtuField],
    cell: &[VtuField],
) -> std::io::Result<Vec<u8>> {
    let mut buf = Vec::new();
    write_vtu(&mut buf, nodes, tets, point, cell)?;
    Ok(buf)
}

/// The reference mesh with displacement (and pressure) as point data and the element fields
/// (region, J, von Mises and Cauchy stress, strain energy) as cell data, for ParaView.
pub fn deformed_vtu(o: &StaticOutcome) -> std::io::Result<Vec<u8>> {
    let mesh = &o.model.mesh;
    let u: Vec<f64> = o.solution.displacement.iter().flatten().copied().collect();
    let region: Vec<f64> = mesh.tet_region.iter().map(|&r| r as f64).collect();
    let cauchy: Vec<f64> = o.fields.cauchy_kpa.iter().flatten().copied().collect();
    let f = |name, components, values| VtuField {
        name,
        components,
        values,
    };
    let mut point = vec![f("displacement", 3, &u[..])];
    if let Some(p) = &o.solution.pressure {
        point.push(f("pressure", 1, p));
    }
    let cell = [
        f("region", 1, &region[..]),
        f("J", 1, &o.fields.jacobian),
        f("von_mises_kpa", 1, &o.fields.von_mises_kpa),
        f("cauchy_stress_kpa", 6, &cauchy),
        f("strain_energy_density_kpa", 1, &o.fields.strain_energy_kpa),
    ];
    vtu_bytes(&mesh.nodes, &mesh.tets, &point, &cell)
}

/// The same for lab scripts: nodes, tets, regions, displacement, pressure, von Mises.
pub fn deformed_json(o: &StaticOutcome) -> String {
    let mesh = &o.model.mesh;
    serde_json::json!({
        "nodes": mesh.nodes,
        "tets": mesh.tets,
        "regions": mesh.regions,
        "tet_region": mesh.tet_region,
        "displacement_mm": o.solution.displacement,
        "pressure_kpa": o.solution.pressure,
        "von_mises_kpa": o.fields.von_mises_kpa,
    })
    .to_string()
}

/// The Newton log as columns: step, iteration, t, residual, energy, seconds.
pub fn residual_csv(log: &[IterationRecord]) -> String {
    let col = |f: &dyn Fn(&IterationRecord) -> f64| -> Vec<f64> { log.iter().map(f).collect() };
    write_curves_csv(&[
        ("step", &col(&|r| r.step as f64)),
        ("iteration", &col(&|r| r.iteration as f64)),
        ("t", &col(&|r| r.t)),
        ("residual", &col(&|r| r.residual)),
        ("energy", &col(&|r| r.energy)),
        ("seconds", &col(&|r| r.seconds)),
    ])
}

/// The artifacts of a solved posture (static jobs, and the breast of a compression).
pub fn posture(o: &StaticOutcome) -> std::io::Result<Vec<Artifact>> {
    let skin = Surface::deformed_boundary(&o.model.mesh, &o.solution.displacement);
    Ok(vec![
        Artifact::new("deformed.vtu", VTU, deformed_vtu(o)?),
        Artifact::new("deformed.json", JSON, deformed_json(o).into_bytes()),
        Artifact::new("deformed_surface.stl", STL, write_stl_binary(&skin)),
        Artifact::csv("residual.csv", residual_csv(&o.report.log)),
    ])
}

/// The artifacts of a finished compression: the breast's, and when the lesion has a volume
/// the lesion before and after (VTU with displacement, STL and JSON of the deformed surface).
pub fn compression(o: &CompressionOutcome) -> std::io::Result<Vec<Artifact>> {
    let mut out = posture(&o.outcome)?;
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
        out.push(Artifact::new(
            "lesion.vtu",
            VTU,
            vtu_bytes(&before.nodes, &before.tets, &point, &[])?,
        ));
        let surface = after.to_surface();
        out.push(Artifact::new("lesion.stl", STL, write_stl_binary(&surface)));
        let json = serde_json::json!({
            "vertices_mm": surface.vertices,
            "triangles": surface.triangles,
            "centroid_mm": o.report.lesion.centroid_after_mm,
        });
        out.push(Artifact::new(
            "lesion.json",
            JSON,
            json.to_string().into_bytes(),
        ));
    }
    Ok(out)
}

/// What a compression stopped by its budget leaves: the breast at the last converged
/// increment (`partial.vtu`, with its displacement) and `partial.json` (load fraction reached,
/// increments, the lesion centroid carried there).
pub fn partial_compression(
    nodes: &[[f64; 3]],
    tets: &[[usize; 4]],
    p: &PartialCompression,
) -> std::io::Result<Vec<Artifact>> {
    let u: Vec<f64> = p.displacement.iter().flatten().copied().collect();
    let point = [VtuField {
        name: "displacement",
        components: 3,
        values: &u,
    }];
    let json = serde_json::to_vec_pretty(p).map_err(std::io::Error::other)?;
    Ok(vec![
        Artifact::new("partial.vtu", VTU, vtu_bytes(nodes, tets, &point, &[])?),
        Artifact::new("partial.json", JSON, json),
    ])
}
