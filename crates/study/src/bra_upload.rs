//! A bra from a designer's surface: triangles tagged by component (OBJ groups), the kind of
//! each component (its fabric and pre-tension follow from it) and the anchor points (hook
//! ends, shoulder points), checked against the body it is fitted on before anything is
//! solved.
//!
//! The components become a [`BraSurface`] as the parametric bra's do: each with its own
//! nodes, a node shared by several components owned by the first in the order band, cups,
//! straps (the later ones tie to it), and a length direction per triangle for the
//! pre-stretch (band and cups: horizontal, around the body; straps: vertical), both
//! projected on the triangle's plane. Every check names the component it fails on:
//!
//! * a group with no kind, or a kind for a group the surface lacks;
//! * a component in several pieces, or one sharing no node with the others;
//! * normals that disagree across an edge (two triangles running along it the same way);
//! * normals pointing away from the body (most triangles facing the way the skin's
//!   outward normal does: they must face into the body, the side the skin is on);
//! * a component whose nearest node is further than [`FAR_FROM_BODY_MM`] from the skin;
//! * an anchor point further than [`ANCHOR_TOLERANCE_MM`] from every node of its component,
//!   or a component held at one node only (it would spin about it).

use super::target_surface::TargetSurface;
use mammasim_fe::mesh::generate::{BraComponent, BraSurface, ComponentKind};
use mammasim_fe::surface::GroupedSurface;
use nalgebra::Vector3;
use std::collections::HashMap;

/// A component further than this from the skin at its nearest node is not on the body, mm.
pub const FAR_FROM_BODY_MM: f64 = 30.0;
/// How far an anchor point may be from the node of its component it names, mm.
pub const ANCHOR_TOLERANCE_MM: f64 = 5.0;

/// What is wrong with an uploaded bra, and the component it is wrong in.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("bra component `{component}`: {reason}")]
pub struct BraUploadError {
    pub component: String,
    pub fault: UploadFault,
    pub reason: String,
}

/// Which check failed (the spec names the field from it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UploadFault {
    /// A group without a kind (material), or a kind for a group the surface lacks.
    Material,
    /// In pieces, or not joined to the rest of the bra.
    Disjoint,
    /// Normals that disagree across an edge.
    InconsistentNormals,
    /// Normals pointing away from the body.
    Inverted,
    /// Not on the body.
    FarFromBody,
    /// The `i`-th anchor of the component matches no node.
    Anchor(usize),
}

/// The uploaded bra: `components` the kind of each group by name, `anchors` the held points
/// of each component by name, `skin` the body's outer skin, outward, indexed for closest
/// points (deformed or not: the positions the bra is drawn against).
pub fn bra_from_upload(
    surface: &GroupedSurface,
    components: &[(String, ComponentKind)],
    anchors: &[(String, Vec<[f64; 3]>)],
    skin: &TargetSurface,
) -> Result<BraSurface, BraUploadError> {
    let fail = |component: &str, fault, reason: String| BraUploadError {
        component: component.to_string(),
        fault,
        reason,
    };
    for g in &surface.groups {
        if !components.iter().any(|(n, _)| n == g) {
            return Err(fail(
                g,
                UploadFault::Material,
                "the surface has this group but no kind (band, cup or strap) is given for it"
                    .into(),
            ));
        }
    }
    for (name, _) in components {
        if !surface.groups.contains(name) {
            return Err(fail(
                name,
                UploadFault::Material,
                format!(
                    "a kind is given but the surface has no such group (groups: {:?})",
                    surface.groups
                ),
            ));
        }
    }
    for (name, _) in anchors {
        if !components.iter().any(|(n, _)| n == name) {
            return Err(fail(
                name,
                UploadFault::Anchor(0),
                "anchors are given for a component the bra does not have".into(),
            ));
        }
    }
    // components in the order band, cups, straps (stable), each with its triangles
    let mut order: Vec<(usize, &(String, ComponentKind))> = components.iter().enumerate().collect();
    let rank = |k: ComponentKind| match k {
        ComponentKind::Band => 0,
        ComponentKind::Cup => 1,
        ComponentKind::Strap => 2,
    };
    order.sort_by_key(|(i, (_, k))| (rank(*k), *i));
    let x = &surface.surface.vertices;
    let mut owner: Vec<Option<(usize, usize)>> = vec![None; x.len()];
    let mut out = Vec::with_capacity(order.len());
    for (c, (_, (name, kind))) in order.iter().enumerate() {
        let g = surface
            .groups
            .iter()
            .position(|n| n == name)
            .unwrap_or(usize::MAX);
        let tris: Vec<[usize; 3]> = surface
            .surface
            .triangles
            .iter()
            .zip(&surface.group)
            .filter(|(_, &tg)| tg == g)
            .map(|(t, _)| *t)
            .collect();
        consistent_normals(&tris).map_err(|(a, b)| {
            fail(
                name,
                UploadFault::InconsistentNormals,
                format!(
                    "two triangles run along the edge {a}-{b} the same way: their normals \
                     disagree (orient the component's triangles alike)"
                ),
            )
        })?;
        let mut local = vec![usize::MAX; x.len()];
        let (mut nodes, mut tied) = (Vec::new(), Vec::new());
        for &v in tris.iter().flatten() {
            if local[v] != usize::MAX {
                continue;
            }
            local[v] = nodes.len();
            nodes.push(x[v]);
            match owner[v] {
                Some(o) => tied.push((local[v], o)),
                None => owner[v] = Some((c, local[v])),
            }
        }
        let triangles: Vec<[usize; 3]> = tris.iter().map(|t| t.map(|v| local[v])).collect();
        // against the skin: how far, and which way the triangles face
        let (mut nearest, mut facing_in) = (f64::INFINITY, 0usize);
        for p in &nodes {
            nearest = nearest.min(skin.closest_point(*p).distance_mm);
        }
        if nearest > FAR_FROM_BODY_MM {
            return Err(fail(
                name,
                UploadFault::FarFromBody,
                format!(
                    "its nearest node is {nearest:.1} mm from the skin (more than \
                     {FAR_FROM_BODY_MM} mm): is it in the body's frame and units (mm)?"
                ),
            ));
        }
        let mut directions = Vec::with_capacity(triangles.len());
        for t in &triangles {
            let p = t.map(|v| Vector3::from(nodes[v]));
            let n = (p[1] - p[0]).cross(&(p[2] - p[0]));
            let centre = (p[0] + p[1] + p[2]) / 3.0;
            let on_skin = skin.closest_point([centre[0], centre[1], centre[2]]);
            if n.dot(&Vector3::from(skin.triangle_normal(on_skin.triangle))) < 0.0 {
                facing_in += 1;
            }
            directions.push(length_direction(*kind, &n, &centre));
        }
        if 2 * facing_in < triangles.len() {
            return Err(fail(
                name,
                UploadFault::Inverted,
                format!(
                    "{} of its {} triangles face away from the body: the normals must point \
                     into it (the side the skin is on); reverse the triangles' order",
                    triangles.len() - facing_in,
                    triangles.len()
                ),
            ));
        }
        // anchors: the nearest node of the component to each point
        let mut held = Vec::new();
        if let Some((_, points)) = anchors.iter().find(|(n, _)| n == name) {
            for (i, a) in points.iter().enumerate() {
                let a = Vector3::from(*a);
                let best = nodes
                    .iter()
                    .enumerate()
                    .map(|(k, p)| (k, (Vector3::from(*p) - a).norm()))
                    .min_by(|u, v| u.1.total_cmp(&v.1));
                match best {
                    Some((k, d)) if d <= ANCHOR_TOLERANCE_MM => held.push(k),
                    _ => {
                        return Err(fail(
                            name,
                            UploadFault::Anchor(i),
                            format!(
                                "anchor {i} at {:?} is more than {ANCHOR_TOLERANCE_MM} mm \
                                 from every node of the component",
                                [a[0], a[1], a[2]]
                            ),
                        ))
                    }
                }
            }
        }
        held.sort_unstable();
        held.dedup();
        if held.len() == 1 {
            return Err(fail(
                name,
                UploadFault::Anchor(0),
                "held at one node only, the component can spin about it (the solve does not \
                 converge): give two or more anchor points across its end"
                    .into(),
            ));
        }
        out.push(BraComponent {
            name: name.clone(),
            kind: *kind,
            nodes,
            triangles,
            directions,
            tied,
            anchors: held,
        });
    }
    let bra = BraSurface {
        components: out,
        wires: Vec::new(),
    };
    bra.check_joined()
        .map_err(|(k, reason)| fail(&bra.components[k].name, UploadFault::Disjoint, reason))?;
    Ok(bra)
}

/// The first edge two triangles traverse in the same direction, if any (a consistently
/// oriented surface traverses each interior edge once each way).
fn consistent_normals(triangles: &[[usize; 3]]) -> Result<(), (usize, usize)> {
    let mut seen: HashMap<(usize, usize), usize> = HashMap::new();
    for t in triangles {
        for k in 0..3 {
            let e = (t[k], t[(k + 1) % 3]);
            if seen.insert(e, 1).is_some() {
                return Err(e);
            }
        }
    }
    Ok(())
}

/// A component's length direction on a triangle of normal `n` at `centre`: around the body
/// (horizontal, normal to the vertical and to `n`) for band and cups, along the vertical for
/// straps; unit, in the triangle's plane.
fn length_direction(kind: ComponentKind, n: &Vector3<f64>, centre: &Vector3<f64>) -> [f64; 3] {
    let up = Vector3::new(0.0, 1.0, 0.0);
    let n = n.normalize();
    let d = match kind {
        ComponentKind::Strap => up - n * n.dot(&up),
        ComponentKind::Band | ComponentKind::Cup => up.cross(&n),
    };
    let d = if d.norm() > 1e-9 {
        d.normalize()
    } else {
        // a horizontal triangle: any in-plane direction, the one away from the axis
        let r = Vector3::new(centre[0], 0.0, centre[2]);
        (r - n * n.dot(&r))
            .try_normalize(1e-12)
            .unwrap_or(Vector3::x())
    };
    [d[0], d[1], d[2]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use mammasim_fe::surface::Surface;

    /// A flat 'body' (the skin the plane z = 0, facing +z) and a bra of two strips above it
    /// (band below, strap above, sharing a seam), facing -z (into the body).
    fn setup() -> (GroupedSurface, TargetSurface) {
        let skin = TargetSurface::new(&Surface {
            vertices: vec![
                [-100.0, -100.0, 0.0],
                [100.0, -100.0, 0.0],
                [100.0, 100.0, 0.0],
                [-100.0, 100.0, 0.0],
            ],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
        })
        .unwrap();
        // nodes on a 3 x 3 grid at z = 2: rows y = 0, 10, 20
        let mut vertices = Vec::new();
        for j in 0..3 {
            for i in 0..3 {
                vertices.push([10.0 * i as f64, 10.0 * j as f64, 2.0]);
            }
        }
        let id = |i: usize, j: usize| 3 * j + i;
        let mut triangles = Vec::new();
        let mut group = Vec::new();
        for j in 0..2 {
            for i in 0..2 {
                // clockwise seen from +z: normals toward -z
                triangles.push([id(i, j), id(i + 1, j + 1), id(i + 1, j)]);
                triangles.push([id(i, j), id(i, j + 1), id(i + 1, j + 1)]);
                group.extend([j, j]);
            }
        }
        (
            GroupedSurface {
                surface: Surface {
                    vertices,
                    triangles,
                },
                groups: vec!["band".into(), "strap".into()],
                group,
            },
            skin,
        )
    }

    fn kinds() -> Vec<(String, ComponentKind)> {
        vec![
            ("strap".into(), ComponentKind::Strap),
            ("band".into(), ComponentKind::Band),
        ]
    }

    #[test]
    fn a_good_upload_becomes_components_tied_at_their_seam() {
        let (s, skin) = setup();
        let anchors = vec![(
            "strap".to_string(),
            vec![[0.0, 20.5, 2.0], [20.0, 20.0, 2.0]],
        )];
        let bra = bra_from_upload(&s, &kinds(), &anchors, &skin).unwrap();
        // the band first (it owns the seam), the strap tied to it at the row y = 10
        assert_eq!(bra.components[0].name, "band");
        assert_eq!(bra.components[1].tied.len(), 3);
        assert_eq!(bra.components[1].anchors.len(), 2);
        // the band's direction is horizontal, the strap's vertical, both in the plane
        let b = bra.components[0].directions[0];
        let t = bra.components[1].directions[0];
        assert!((b[0].abs() - 1.0).abs() < 1e-12 && b[2].abs() < 1e-12);
        assert!((t[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn each_bad_upload_names_its_component() {
        let (s, skin) = setup();
        let fault =
            |s: &GroupedSurface, k: &[(String, ComponentKind)], a: &[(String, Vec<[f64; 3]>)]| {
                let e = bra_from_upload(s, k, a, &skin).unwrap_err();
                (e.component, e.fault)
            };
        // a group without a kind
        assert_eq!(
            fault(&s, &kinds()[..1], &[]),
            ("band".to_string(), UploadFault::Material)
        );
        // a kind without a group
        let mut extra = kinds();
        extra.push(("cup_left".into(), ComponentKind::Cup));
        assert_eq!(
            fault(&s, &extra, &[]),
            ("cup_left".into(), UploadFault::Material)
        );
        // one strap triangle flipped: inconsistent
        let mut flipped = s.clone();
        flipped.surface.triangles[5].swap(1, 2);
        assert_eq!(
            fault(&flipped, &kinds(), &[]),
            ("strap".into(), UploadFault::InconsistentNormals)
        );
        // the whole strap flipped: it faces away from the body
        let mut inverted = s.clone();
        for t in 4..8 {
            inverted.surface.triangles[t].swap(1, 2);
        }
        assert_eq!(
            fault(&inverted, &kinds(), &[]),
            ("strap".into(), UploadFault::Inverted)
        );
        // the strap lifted 50 mm off the body (its own nodes: the seam cut)
        let mut far = s.clone();
        let n = far.surface.vertices.len();
        for t in 4..8 {
            for v in far.surface.triangles[t].iter_mut() {
                if *v >= 3 {
                    let p = far.surface.vertices[*v];
                    far.surface.vertices.push([p[0], p[1], p[2] + 50.0]);
                    *v = far.surface.vertices.len() - 1;
                }
            }
        }
        assert!(far.surface.vertices.len() > n);
        assert_eq!(fault(&far, &kinds(), &[]).1, UploadFault::FarFromBody);
        // the strap cut from the band (its seam nodes its own, on the body): disjoint
        let mut cut = s.clone();
        for t in 4..8 {
            for v in cut.surface.triangles[t].iter_mut() {
                if (3..6).contains(v) {
                    let p = cut.surface.vertices[*v];
                    cut.surface.vertices.push(p);
                    *v = cut.surface.vertices.len() - 1;
                }
            }
        }
        assert_eq!(
            fault(&cut, &kinds(), &[]),
            ("strap".into(), UploadFault::Disjoint)
        );
        // an anchor off the component
        let a = vec![(
            "strap".to_string(),
            vec![[0.0, 20.0, 2.0], [90.0, 90.0, 2.0]],
        )];
        assert_eq!(
            fault(&s, &kinds(), &a),
            ("strap".into(), UploadFault::Anchor(1))
        );
    }
}
