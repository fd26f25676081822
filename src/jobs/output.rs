//! The deformed mesh of a finished job, as VTU (ParaView) and JSON (lab scripts): the
//! reference mesh with displacement (and pressure) as point data and the element fields
//! (region, J, von Mises and Cauchy stress, strain energy) as cell data.

use crate::io::vtu::{write_vtu, VtuField};
use crate::study::StaticOutcome;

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
    let mut buf = Vec::new();
    write_vtu(&mut buf, &mesh.nodes, &mesh.tets, &point, &cell)?;
    Ok(buf)
}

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
