//! Uniform (red) refinement: every tet is split into eight by its edge midpoints (Bey 1995),
//! keeping the geometry of the input mesh exactly. Used for mesh-convergence studies on a
//! fixed geometry, e.g. a segmented subject whose surface must not move.

use super::quadratic::QuadraticTets;
use super::Mesh;

/// The refined mesh: vertices keep their ids, edge midpoints follow. Regions are inherited;
/// a node set gains the midpoints of edges with both ends in it; each facet splits in four.
pub fn refine_uniform(mesh: &Mesh) -> Mesh {
    let q = QuadraticTets::new(mesh);
    let nodes = q.positions(mesh);
    let mut tets = Vec::with_capacity(8 * mesh.n_tets());
    let mut tet_region = Vec::with_capacity(8 * mesh.n_tets());
    for (t, &r) in q.tets.iter().zip(&mesh.tet_region) {
        // local: 0-3 vertices, 4:(0,1) 5:(1,2) 6:(0,2) 7:(0,3) 8:(1,3) 9:(2,3)
        let [v0, v1, v2, v3, e01, e12, e02, e03, e13, e23] = *t;
        let children = [
            [v0, e01, e02, e03],
            [e01, v1, e12, e13],
            [e02, e12, v2, e23],
            [e03, e13, e23, v3],
            // the inner octahedron, split along the (0,2)-(1,3) diagonal
            [e01, e02, e03, e13],
            [e01, e02, e12, e13],
            [e02, e03, e13, e23],
            [e02, e12, e13, e23],
        ];
        for c in children {
            tets.push(c);
            tet_region.push(r);
        }
    }
    let in_set = |set: &[usize]| {
        let mut flag = vec![false; mesh.n_nodes()];
        set.iter().for_each(|&n| flag[n] = true);
        flag
    };
    let node_sets = mesh
        .node_sets
        .iter()
        .map(|(name, set)| {
            let flag = in_set(set);
            let mut out = set.clone();
            if set.len() > 1 {
                for (e, &[a, b]) in q.edges.iter().enumerate() {
                    if flag[a] && flag[b] {
                        out.push(q.n_vertices + e);
                    }
                }
            }
            (name.clone(), out)
        })
        .collect();
    let facet_sets = mesh
        .facet_sets
        .iter()
        .map(|(name, facets)| {
            let mut out = Vec::with_capacity(4 * facets.len());
            for f in facets {
                if let Some([a, b, c, ab, bc, ca]) = q.triangle6(f) {
                    out.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
                }
            }
            (name.clone(), out)
        })
        .collect();
    let mut refined = Mesh {
        nodes,
        tets,
        regions: mesh.regions.clone(),
        tet_region,
        node_sets,
        facet_sets,
        landmarks: mesh.landmarks.clone(),
    };
    refined.fix_orientation();
    refined
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate::{breast_on_slab, facets_where, BreastOnSlab};

    #[test]
    fn refinement_keeps_volume_surface_and_sets() {
        let mut m = breast_on_slab(&BreastOnSlab {
            n: 4,
            n_slab: 1,
            n_breast: 2,
            ..Default::default()
        });
        m.facet_sets
            .insert("back".into(), facets_where(&m, |p| p[2] < -19.999));
        let r = refine_uniform(&m);
        assert!(r.validate().is_ok());
        assert_eq!(r.n_tets(), 8 * m.n_tets());
        assert!((r.volume() - m.volume()).abs() < 1e-9 * m.volume());
        for reg in &m.regions {
            assert!((r.region_volume(reg) - m.region_volume(reg)).abs() < 1e-9 * m.volume());
        }
        let a0 = m.surface_area(&m.facet_sets["back"]);
        assert!((r.surface_area(&r.facet_sets["back"]) - a0).abs() < 1e-9 * a0);
        assert_eq!(r.facet_sets["back"].len(), 4 * m.facet_sets["back"].len());
        // every node of the refined posterior set lies on the posterior plane
        for &n in &r.node_sets["posterior"] {
            assert!((r.nodes[n][2] + 20.0).abs() < 1e-12);
        }
        let on_plane = (0..r.n_nodes())
            .filter(|&n| (r.nodes[n][2] + 20.0).abs() < 1e-12)
            .count();
        assert_eq!(on_plane, r.node_sets["posterior"].len());
        assert_eq!(r.node_sets["nipple"], m.node_sets["nipple"]);
        // refined quality stays bounded (the octahedron split is the short diagonal family)
        let q = crate::mesh::quality(&r);
        assert!(q.min_dihedral_deg > 1.0);
    }
}
