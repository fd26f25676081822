//! The files a job produces, the same from `mammasim run` (written into the output folder)
//! and from the service (stored with the job, served by `/mesh` and `/curves`): one list per
//! kind, built here and nowhere else.
//!
//! | kind | artifacts |
//! |---|---|
//! | static | `deformed.vtu`, `deformed.json`, `deformed_surface.stl`, `view.bin`, `residual.csv` |
//! | compression | the static ones, `plate_force.csv` (with plates), and `lesion.vtu`, `lesion.stl`, `lesion.json`, `lesion_view.bin` when the lesion has a volume; `partial.vtu`, `partial.json` when stopped by its budget |
//! | dynamic | `nipple_distance.csv` (lean) or `walking.csv` |
//! | calibrate | `rmse.csv`, `dl_curves.csv`, `trajectories.csv` |
//! | implant | the static ones (with `distance_to_post_op_mm` given a post-operative surface), `pocket_pressure.csv` (each pocket's pressure against its volume), and with solid implants `implant.vtu`, `implant.stl`, `implant_view.bin` |
//! | bra_fit | `deformed.vtu` (with `contact_pressure_kpa`), `skin.vtu` (pressure per skin node and face), `bra.vtu` (strain and force per fabric triangle), `wires.vtu` (with wires: axial force and moment per beam), `deformed.json`, `deformed_surface.stl`, `bra.stl`, `view.bin`, `bra_view.bin`, `residual.csv` |
//!
//! `view.bin` (and a part's `*_view.bin`) is the boundary surface for the browser's 3D view
//! (`/mesh?format=view`, [`mammasim_io::view_surface`]).
//! A `.csv` artifact is a curve: `/v1/jobs/{id}/curves/{name}` serves `{name}.csv`.

use mammasim_fe::mesh::Mesh;
use mammasim_fe::solver::IterationRecord;
use mammasim_fe::surface::Surface;
use mammasim_io::curves::write_curves_csv;
use mammasim_io::surface::write_stl_binary;
use mammasim_io::view_surface::{nodal_average, ViewField, ViewSurface};
use mammasim_io::vtu::{write_vtu, write_vtu_lines, write_vtu_triangles, VtuField};
use mammasim_study::bra_fit::BraFitOutcome;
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
/// The browser's 3D view surface ([`mammasim_io::view_surface`]).
pub const VIEW: &str = "application/vnd.mammasim.view";

/// The boundary of a tet mesh for the 3D view: its faces, its nodes (renumbered in increasing
/// order) with their displacement, and nodal `fields` (given for every mesh node).
fn boundary_view(mesh: &Mesh, displacement: &[[f64; 3]], fields: Vec<ViewField>) -> ViewSurface {
    // the reference boundary, its vertices the boundary nodes in increasing order
    let skin = Surface::deformed_boundary(mesh, &[]);
    let used = mesh.boundary_node_ids();
    let pick = |all: &[f64]| -> Vec<f64> {
        used.iter()
            .map(|&n| all.get(n).copied().unwrap_or(f64::NAN))
            .collect()
    };
    ViewSurface {
        displacement: used
            .iter()
            .map(|&n| displacement.get(n).copied().unwrap_or([0.0; 3]))
            .collect(),
        reference: skin.vertices,
        triangles: skin.triangles,
        fields: fields
            .into_iter()
            .map(|f| ViewField {
                values: pick(&f.values),
                ..f
            })
            .collect(),
    }
}

fn view_field(name: &str, label: &str, unit: &str, values: Vec<f64>) -> ViewField {
    ViewField {
        name: name.into(),
        label: label.into(),
        unit: unit.into(),
        values,
    }
}

/// A posture's view: the skin with von Mises stress (the mean of the touching tets') and, for
/// a mixed element, the pressure.
pub fn posture_view(o: &StaticOutcome, extra: Vec<ViewField>) -> Vec<u8> {
    let mesh = &o.model.mesh;
    let mut fields = vec![view_field(
        "von_mises_kpa",
        "von Mises stress",
        "kPa",
        nodal_average(mesh.n_nodes(), &mesh.tets, &o.fields.von_mises_kpa),
    )];
    if let Some(p) = o
        .solution
        .pressure
        .as_ref()
        .filter(|p| p.len() == mesh.n_nodes())
    {
        fields.push(view_field("pressure_kpa", "pressure", "kPa", p.clone()));
    }
    fields.extend(extra);
    boundary_view(mesh, &o.solution.displacement, fields).encode()
}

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
    deformed_vtu_with(o, &[])
}

/// [`deformed_vtu`] with more nodal fields (given for every mesh node; NaN where undefined).
fn deformed_vtu_with(o: &StaticOutcome, extra: &[ViewField]) -> std::io::Result<Vec<u8>> {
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
    point.extend(
        extra
            .iter()
            .filter(|v| v.values.len() == mesh.n_nodes())
            .map(|v| f(&v.name, 1, &v.values)),
    );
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
    posture_with(o, Vec::new())
}

/// [`posture`] with more nodal fields in its view surface.
/// The posture's files with more nodal fields, in the VTU and the 3D view.
fn posture_with(o: &StaticOutcome, view_fields: Vec<ViewField>) -> std::io::Result<Vec<Artifact>> {
    let skin = Surface::deformed_boundary(&o.model.mesh, &o.solution.displacement);
    Ok(vec![
        Artifact::new("deformed.vtu", VTU, deformed_vtu_with(o, &view_fields)?),
        Artifact::new("deformed.json", JSON, deformed_json(o).into_bytes()),
        Artifact::new("deformed_surface.stl", STL, write_stl_binary(&skin)),
        Artifact::new("view.bin", VIEW, posture_view(o, view_fields)),
        Artifact::csv("residual.csv", residual_csv(&o.report.log)),
    ])
}

/// A part's name as the start of a CSV column name (`{name}_force_n`): letters and digits
/// kept, anything else `_`.
fn curve_column(name: &str) -> String {
    name.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

/// An implant job's files: the posture's (the breast with its pockets inflated or its
/// implants settled; the distance to the post-operative surface in the VTU and the view),
/// each pocket's pressure against its volume at every converged increment
/// (`pocket_pressure.csv`: `t`, then `{pocket}_volume_ml`, `{pocket}_pressure_kpa`), and with
/// solid implants the implants as a part (`implant.vtu`, `implant.stl`, `implant_view.bin`:
/// displacement from where they were set in, von Mises stress, pressure).
pub fn implant(
    o: &StaticOutcome,
    pockets: &[mammasim_study::implant::PocketResult],
    implants: &[mammasim_study::implant::ImplantResult],
    post_op: Option<&mammasim_study::implant::PostOpReport>,
) -> std::io::Result<Vec<Artifact>> {
    let distance = post_op.map(|p| {
        view_field(
            "distance_to_post_op_mm",
            "distance to the patient after surgery",
            "mm",
            p.comparison.signed_mm.clone(),
        )
    });
    let mut out = posture_with(o, distance.into_iter().collect())?;
    let rows = pockets.iter().map(|p| p.curve.len()).min().unwrap_or(0);
    if rows > 0 {
        let mut cols: Vec<(String, Vec<f64>)> = vec![(
            "t".into(),
            pockets[0].curve[..rows].iter().map(|s| s.t).collect(),
        )];
        for p in pockets {
            let name = curve_column(&p.name);
            cols.push((
                format!("{name}_volume_ml"),
                p.curve[..rows].iter().map(|s| s.volume_ml).collect(),
            ));
            cols.push((
                format!("{name}_pressure_kpa"),
                p.curve[..rows].iter().map(|s| s.pressure_kpa).collect(),
            ));
        }
        let refs: Vec<(&str, &[f64])> = cols
            .iter()
            .map(|(n, v)| (n.as_str(), v.as_slice()))
            .collect();
        out.push(Artifact::csv(
            "pocket_pressure.csv",
            write_curves_csv(&refs),
        ));
    }
    if !implants.is_empty() {
        out.extend(placed_part(o)?);
    }
    Ok(out)
}

/// The placed tets of `o` ([`mammasim_fe::placement`]) as a part of their own, in the place
/// they were set in, with their displacement from there: `implant.vtu`, `implant.stl`,
/// `implant_view.bin`.
fn placed_part(o: &StaticOutcome) -> std::io::Result<Vec<Artifact>> {
    let mesh = &o.model.mesh;
    let u = &o.solution.displacement;
    let mut local: std::collections::BTreeMap<usize, usize> = Default::default();
    let mut built: Vec<[f64; 3]> = Vec::new();
    let mut tets = Vec::new();
    let mut cells = Vec::new();
    for p in &o.model.placements {
        for (&e, shift) in p.tets.iter().zip(&p.shift_mm) {
            let t = mesh.tets[e];
            tets.push(std::array::from_fn(|a| {
                *local.entry(t[a]).or_insert_with(|| {
                    built.push(std::array::from_fn(|k| mesh.nodes[t[a]][k] + shift[a][k]));
                    built.len() - 1
                })
            }));
            cells.push(e);
        }
    }
    let mut from_built = vec![[0.0; 3]; built.len()];
    for (&n, &i) in &local {
        let d = u.get(n).copied().unwrap_or([0.0; 3]);
        from_built[i] = std::array::from_fn(|k| mesh.nodes[n][k] + d[k] - built[i][k]);
    }
    let part = Mesh {
        nodes: built,
        tets,
        ..Default::default()
    };
    let von_mises: Vec<f64> = cells.iter().map(|&e| o.fields.von_mises_kpa[e]).collect();
    let pressure: Vec<f64> = cells
        .iter()
        .map(|&e| {
            let s = o.fields.cauchy_kpa[e];
            -(s[0] + s[1] + s[2]) / 3.0
        })
        .collect();
    let flat: Vec<f64> = from_built.iter().flatten().copied().collect();
    let vtu = vtu_bytes(
        &part.nodes,
        &part.tets,
        &[VtuField {
            name: "displacement",
            components: 3,
            values: &flat,
        }],
        &[
            VtuField {
                name: "von_mises_kpa",
                components: 1,
                values: &von_mises,
            },
            VtuField {
                name: "pressure_kpa",
                components: 1,
                values: &pressure,
            },
        ],
    )?;
    let fields = vec![
        view_field(
            "von_mises_kpa",
            "von Mises stress",
            "kPa",
            nodal_average(part.n_nodes(), &part.tets, &von_mises),
        ),
        view_field(
            "pressure_kpa",
            "pressure",
            "kPa",
            nodal_average(part.n_nodes(), &part.tets, &pressure),
        ),
    ];
    let skin = Surface::deformed_boundary(&part, &from_built);
    Ok(vec![
        Artifact::new("implant.vtu", VTU, vtu),
        Artifact::new("implant.stl", STL, write_stl_binary(&skin)),
        Artifact::new(
            "implant_view.bin",
            VIEW,
            boundary_view(&part, &from_built, fields).encode(),
        ),
    ])
}

/// Each plate's travel (mm) and force (N) at each converged increment: columns `t`, then
/// `{plate}_travel_mm`, `{plate}_force_n` per plate (`None` without plates).
fn plate_force_csv(
    path: &[mammasim_study::compression::PlateSample],
    plates: usize,
) -> Option<String> {
    if plates == 0 || path.is_empty() {
        return None;
    }
    let rows: Vec<&[mammasim_study::compression::PlateSample]> =
        path.chunks_exact(plates).collect();
    let column =
        |name: String, f: &dyn Fn(&mammasim_study::compression::PlateSample) -> f64, k: usize| {
            (name, rows.iter().map(|r| f(&r[k])).collect::<Vec<f64>>())
        };
    let mut cols = vec![column("t".into(), &|p| p.t, 0)];
    for (k, p) in rows[0].iter().enumerate() {
        let name = curve_column(&p.name);
        cols.push(column(format!("{name}_travel_mm"), &|p| p.travel_mm, k));
        cols.push(column(format!("{name}_force_n"), &|p| p.force_n, k));
    }
    let refs: Vec<(&str, &[f64])> = cols
        .iter()
        .map(|(n, v)| (n.as_str(), v.as_slice()))
        .collect();
    Some(write_curves_csv(&refs))
}

/// The artifacts of a finished compression: the breast's, and when the lesion has a volume
/// the lesion before and after (VTU with displacement, STL and JSON of the deformed surface).
pub fn compression(o: &CompressionOutcome) -> std::io::Result<Vec<Artifact>> {
    let distance = o.target_distance_mm.as_ref().map(|d| {
        view_field(
            "distance_to_target_mm",
            "distance to the target",
            "mm",
            d.clone(),
        )
    });
    let mut out = posture_with(&o.outcome, distance.into_iter().collect())?;
    if let Some(csv) = plate_force_csv(&o.report.plate_path, o.outcome.model.plates.len()) {
        out.push(Artifact::csv("plate_force.csv", csv));
    }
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
        let after_u: Vec<[f64; 3]> = u.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        out.push(Artifact::new(
            "lesion_view.bin",
            VIEW,
            boundary_view(
                &Mesh {
                    nodes: before.nodes.clone(),
                    tets: before.tets.clone(),
                    ..Default::default()
                },
                &after_u,
                Vec::new(),
            )
            .encode(),
        ));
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

/// What a solve stopped by its budget leaves (kinds other than compression): the mesh at the
/// last converged increment (`partial.vtu`, with its displacement, from the first `3 n` entries
/// of `state`) and `partial.json` (load fraction, increments).
pub fn partial_state(
    nodes: &[[f64; 3]],
    tets: &[[usize; 4]],
    state: &[f64],
    t: f64,
    increments: usize,
) -> std::io::Result<Vec<Artifact>> {
    let u: Vec<f64> = (0..3 * nodes.len())
        .map(|i| state.get(i).copied().unwrap_or(0.0))
        .collect();
    let point = [VtuField {
        name: "displacement",
        components: 3,
        values: &u,
    }];
    let json = serde_json::json!({"t": t, "increments": increments});
    Ok(vec![
        Artifact::new("partial.vtu", VTU, vtu_bytes(nodes, tets, &point, &[])?),
        Artifact::new("partial.json", JSON, json.to_string().into_bytes()),
    ])
}

/// The bra's fabric as one triangle surface in its deformed place: nodes (all components,
/// component by component), triangles, the component of each triangle and its displacement.
struct BraMesh {
    nodes: Vec<[f64; 3]>,
    displacement: Vec<[f64; 3]>,
    triangles: Vec<[usize; 3]>,
    component: Vec<usize>,
}

fn bra_mesh(o: &BraFitOutcome) -> BraMesh {
    let mut m = BraMesh {
        nodes: Vec::new(),
        displacement: Vec::new(),
        triangles: Vec::new(),
        component: Vec::new(),
    };
    for (k, &p) in o.bra.parts.iter().enumerate() {
        let part = &o.model.membranes[p];
        let first = m.nodes.len();
        m.nodes.extend_from_slice(&part.nodes);
        m.displacement
            .extend_from_slice(&o.with_bra.part_displacement[p]);
        m.triangles
            .extend(part.triangles.iter().map(|t| t.map(|v| v + first)));
        m.component
            .extend(std::iter::repeat_n(k, part.triangles.len()));
    }
    m
}

/// The bra's wires as one line mesh: nodes (wire by wire), their displacement, the
/// elements, the wire of each element, and its axial force (N) and bending moment (N mm).
struct WireMesh {
    nodes: Vec<[f64; 3]>,
    displacement: Vec<[f64; 3]>,
    lines: Vec<[usize; 2]>,
    wire: Vec<usize>,
    axial_n: Vec<f64>,
    moment_n_mm: Vec<f64>,
}

fn wire_mesh(o: &BraFitOutcome) -> WireMesh {
    let mut m = WireMesh {
        nodes: Vec::new(),
        displacement: Vec::new(),
        lines: Vec::new(),
        wire: Vec::new(),
        axial_n: Vec::new(),
        moment_n_mm: Vec::new(),
    };
    let mut offsets = Vec::with_capacity(o.model.beams.len());
    let mut offset = 0;
    for part in &o.model.beams {
        offsets.push(offset);
        offset += part.elements.len();
    }
    for (k, &p) in o.bra.wires.iter().enumerate() {
        let part = &o.model.beams[p];
        let first = m.nodes.len();
        m.nodes.extend_from_slice(&part.nodes);
        m.displacement
            .extend(o.with_bra.beam_state[p].iter().map(|(u, _)| *u));
        m.lines
            .extend(part.elements.iter().map(|e| e.map(|v| v + first)));
        m.wire.extend(std::iter::repeat_n(k, part.elements.len()));
        for f in &o.with_bra.beam_forces[offsets[p]..offsets[p] + part.elements.len()] {
            m.axial_n.push(f.force_mn[0] / 1000.0);
            m.moment_n_mm
                .push(f.moment_mn_mm[1].hypot(f.moment_mn_mm[2]) / 1000.0);
        }
    }
    m
}

/// The fabric stress of each bra triangle, in [`bra_mesh`]'s order.
fn bra_stresses(o: &BraFitOutcome) -> Vec<mammasim_fe::fabric::TriangleStress> {
    let mut offsets = Vec::with_capacity(o.model.membranes.len());
    let mut offset = 0;
    for part in &o.model.membranes {
        offsets.push(offset);
        offset += part.triangles.len();
    }
    o.bra
        .parts
        .iter()
        .flat_map(|&p| {
            let n = o.model.membranes[p].triangles.len();
            o.with_bra.fabric[offsets[p]..offsets[p] + n]
                .iter()
                .copied()
        })
        .collect()
}

/// A bra fit's files: the body with and without the bra and the contact pressure per node
/// (`deformed.vtu`), the skin with the pressure per node and per face (the mean of its
/// corners', `skin.vtu`), the bra with its component, strain and membrane forces per
/// triangle (`bra.vtu`, reference positions with displacement, as ParaView warps them), the
/// wires' axial force and bending moment per beam (`wires.vtu`, when the bra has wires),
/// the same for scripts (`deformed.json`), the deformed skin and bra as STL, and the Newton
/// log of the solve with the bra.
pub fn bra_fit(o: &BraFitOutcome, skin: &[[usize; 3]]) -> std::io::Result<Vec<Artifact>> {
    let mesh = &o.model.mesh;
    let f = |name, components, values| VtuField {
        name,
        components,
        values,
    };
    let u: Vec<f64> = o.with_bra.displacement.iter().flatten().copied().collect();
    let u0: Vec<f64> = o
        .without_bra
        .displacement
        .iter()
        .flatten()
        .copied()
        .collect();
    let p = &o.skin_pressure_kpa;
    let region: Vec<f64> = mesh.tet_region.iter().map(|&r| r as f64).collect();
    let deformed = vtu_bytes(
        &mesh.nodes,
        &mesh.tets,
        &[
            f("displacement", 3, &u[..]),
            f("displacement_without_bra", 3, &u0[..]),
            f("contact_pressure_kpa", 1, &p[..]),
        ],
        &[f("region", 1, &region[..])],
    )?;
    let face_pressure: Vec<f64> = skin
        .iter()
        .map(|t| t.iter().map(|&v| p[v]).sum::<f64>() / 3.0)
        .collect();
    let mut skin_vtu = Vec::new();
    write_vtu_triangles(
        &mut skin_vtu,
        &mesh.nodes,
        skin,
        &[
            f("displacement", 3, &u[..]),
            f("contact_pressure_kpa", 1, &p[..]),
        ],
        &[f("contact_pressure_kpa", 1, &face_pressure[..])],
    )?;
    let bra = bra_mesh(o);
    let stress = bra_stresses(o);
    let bu: Vec<f64> = bra.displacement.iter().flatten().copied().collect();
    let component: Vec<f64> = bra.component.iter().map(|&c| c as f64).collect();
    let strain: Vec<f64> = stress.iter().map(|s| s.strain).collect();
    let force: Vec<f64> = stress.iter().flat_map(|s| s.force_n_per_m).collect();
    let mut bra_vtu = Vec::new();
    write_vtu_triangles(
        &mut bra_vtu,
        &bra.nodes,
        &bra.triangles,
        &[f("displacement", 3, &bu[..])],
        &[
            f("component", 1, &component[..]),
            f("green_strain", 1, &strain[..]),
            f("membrane_force_n_per_m", 2, &force[..]),
        ],
    )?;
    let bra_now = Surface {
        vertices: bra
            .nodes
            .iter()
            .zip(&bra.displacement)
            .map(|(x, d)| [x[0] + d[0], x[1] + d[1], x[2] + d[2]])
            .collect(),
        triangles: bra.triangles.clone(),
    };
    let wires = wire_mesh(o);
    let wire_vtu = if wires.lines.is_empty() {
        None
    } else {
        let wu: Vec<f64> = wires.displacement.iter().flatten().copied().collect();
        let which: Vec<f64> = wires.wire.iter().map(|&w| w as f64).collect();
        let mut buf = Vec::new();
        write_vtu_lines(
            &mut buf,
            &wires.nodes,
            &wires.lines,
            &[f("displacement", 3, &wu[..])],
            &[
                f("wire", 1, &which[..]),
                f("axial_force_n", 1, &wires.axial_n[..]),
                f("bending_moment_n_mm", 1, &wires.moment_n_mm[..]),
            ],
        )?;
        Some(buf)
    };
    let json = serde_json::json!({
        "nodes": mesh.nodes,
        "tets": mesh.tets,
        "regions": mesh.regions,
        "tet_region": mesh.tet_region,
        "displacement_mm": o.with_bra.displacement,
        "displacement_without_bra_mm": o.without_bra.displacement,
        "contact_pressure_kpa": p,
        "skin_triangles": skin,
        "skin_face_pressure_kpa": face_pressure,
        "bra": {
            "components": o.bra.names,
            "nodes": bra.nodes,
            "displacement_mm": bra.displacement,
            "triangles": bra.triangles,
            "triangle_component": bra.component,
            "green_strain": strain,
            "membrane_force_n_per_m": stress.iter().map(|s| s.force_n_per_m).collect::<Vec<_>>(),
        },
        "wires": {
            "names": o.bra.wire_names,
            "nodes": wires.nodes,
            "displacement_mm": wires.displacement,
            "elements": wires.lines,
            "element_wire": wires.wire,
            "axial_force_n": wires.axial_n,
            "bending_moment_n_mm": wires.moment_n_mm,
        },
    });
    let skin_now = Surface::deformed_boundary(mesh, &o.with_bra.displacement);
    let bra_effect: Vec<f64> = o
        .with_bra
        .displacement
        .iter()
        .zip(&o.without_bra.displacement)
        .map(|(a, b)| {
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        })
        .collect();
    let body_view = boundary_view(
        mesh,
        &o.with_bra.displacement,
        vec![
            view_field("contact_pressure_kpa", "contact pressure", "kPa", p.clone()),
            view_field("bra_effect_mm", "shape change by the bra", "mm", bra_effect),
        ],
    );
    let bra_view = ViewSurface {
        reference: bra.nodes.clone(),
        displacement: bra.displacement.clone(),
        triangles: bra.triangles.clone(),
        fields: vec![view_field(
            "green_strain",
            "fabric strain",
            "",
            nodal_average(bra.nodes.len(), &bra.triangles, &strain),
        )],
    };
    let mut out = vec![
        Artifact::new("deformed.vtu", VTU, deformed),
        Artifact::new("skin.vtu", VTU, skin_vtu),
        Artifact::new("bra.vtu", VTU, bra_vtu),
        Artifact::new("deformed.json", JSON, json.to_string().into_bytes()),
        Artifact::new("deformed_surface.stl", STL, write_stl_binary(&skin_now)),
        Artifact::new("bra.stl", STL, write_stl_binary(&bra_now)),
        Artifact::new("view.bin", VIEW, body_view.encode()),
        Artifact::new("bra_view.bin", VIEW, bra_view.encode()),
        Artifact::csv("residual.csv", residual_csv(&o.with_bra.log)),
    ];
    if let Some(w) = wire_vtu {
        out.push(Artifact::new("wires.vtu", VTU, w));
    }
    Ok(out)
}
