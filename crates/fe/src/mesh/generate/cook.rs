//! Cook's membrane (tapered panel, 48 x 44/60 mm), extruded to one layer of thickness `t`.
//! Node sets: `clamped` (x = 0), `all` (for the plane-strain constraint w = 0); facet set
//! `loaded` (x = 48).

use super::{facets_where, merge_blocks, nodes_where, structured_block};
use crate::mesh::Mesh;

pub fn cooks_membrane(n: usize, thickness: f64) -> Mesh {
    let corners = [[0.0, 0.0], [48.0, 44.0], [48.0, 60.0], [0.0, 44.0]];
    let block = structured_block(n, n, 1, |u, v, w| {
        let x = (1.0 - u) * (1.0 - v) * corners[0][0]
            + u * (1.0 - v) * corners[1][0]
            + u * v * corners[2][0]
            + (1.0 - u) * v * corners[3][0];
        let y = (1.0 - u) * (1.0 - v) * corners[0][1]
            + u * (1.0 - v) * corners[1][1]
            + u * v * corners[2][1]
            + (1.0 - u) * v * corners[3][1];
        [x, y, w * thickness]
    });
    let mut mesh = merge_blocks(vec![block], 1e-9);
    let clamped = nodes_where(&mesh, |p| p[0].abs() < 1e-9);
    let all = (0..mesh.n_nodes()).collect();
    let loaded = facets_where(&mesh, |p| (p[0] - 48.0).abs() < 1e-9);
    let tip = nodes_where(&mesh, |p| {
        (p[0] - 48.0).abs() < 1e-9 && (p[1] - 60.0).abs() < 1e-9
    });
    mesh.node_sets.insert("clamped".into(), clamped);
    mesh.node_sets.insert("all".into(), all);
    mesh.node_sets.insert("tip".into(), tip);
    mesh.facet_sets.insert("loaded".into(), loaded);
    mesh
}
