//! Quadratic (10-node) tets built from a linear tet mesh: one node at the midpoint of every
//! edge. Vertex nodes keep their ids; edge node `e` is node `n_vertices + e`. Local order
//! within a tet follows VTK_QUADRATIC_TETRA: vertices 0–3, then edges
//! (0,1), (1,2), (0,2), (0,3), (1,3), (2,3).

use super::Mesh;
use std::collections::HashMap;

/// Local vertex pairs of the six edges, in VTK order.
pub const TET10_EDGES: [[usize; 2]; 6] = [[0, 1], [1, 2], [0, 2], [0, 3], [1, 3], [2, 3]];

#[derive(Debug, Clone)]
pub struct QuadraticTets {
    pub n_vertices: usize,
    /// Vertex pairs (sorted) of the edge nodes.
    pub edges: Vec<[usize; 2]>,
    /// 10-node connectivity.
    pub tets: Vec<[usize; 10]>,
    lookup: HashMap<[usize; 2], usize>,
}

impl QuadraticTets {
    pub fn new(mesh: &Mesh) -> Self {
        let nv = mesh.n_nodes();
        let mut keys: Vec<[usize; 2]> = mesh
            .tets
            .iter()
            .flat_map(|t| {
                TET10_EDGES.iter().map(move |&[a, b]| {
                    let (x, y) = (t[a], t[b]);
                    [x.min(y), x.max(y)]
                })
            })
            .collect();
        keys.sort_unstable();
        keys.dedup();
        let lookup: HashMap<[usize; 2], usize> =
            keys.iter().enumerate().map(|(i, k)| (*k, i)).collect();
        let tets = mesh
            .tets
            .iter()
            .map(|t| {
                let mut q = [0usize; 10];
                q[..4].copy_from_slice(t);
                for (i, &[a, b]) in TET10_EDGES.iter().enumerate() {
                    let (x, y) = (t[a], t[b]);
                    q[4 + i] = nv + lookup[&[x.min(y), x.max(y)]];
                }
                q
            })
            .collect();
        Self {
            n_vertices: nv,
            edges: keys,
            tets,
            lookup,
        }
    }

    pub fn n_nodes(&self) -> usize {
        self.n_vertices + self.edges.len()
    }

    /// Node id of the edge between vertices `a` and `b`, if it is an edge of the mesh.
    pub fn edge_node(&self, a: usize, b: usize) -> Option<usize> {
        self.lookup
            .get(&[a.min(b), a.max(b)])
            .map(|e| self.n_vertices + e)
    }

    /// The 6-node triangle of a vertex triangle: vertices, then edges (0,1), (1,2), (2,0).
    pub fn triangle6(&self, f: &[usize; 3]) -> Option<[usize; 6]> {
        Some([
            f[0],
            f[1],
            f[2],
            self.edge_node(f[0], f[1])?,
            self.edge_node(f[1], f[2])?,
            self.edge_node(f[2], f[0])?,
        ])
    }

    /// `nodes` (vertices) and the edge nodes both of whose vertices are among them: the set
    /// as the quadratic element sees it (a constrained face, a plate's slave surface).
    pub fn with_edge_nodes(&self, nodes: &[usize]) -> Vec<usize> {
        let mut in_set = vec![false; self.n_vertices];
        nodes
            .iter()
            .filter(|&&n| n < self.n_vertices)
            .for_each(|&n| in_set[n] = true);
        let mut out = nodes.to_vec();
        if nodes.len() > 1 {
            for (e, &[a, b]) in self.edges.iter().enumerate() {
                if in_set[a] && in_set[b] {
                    out.push(self.n_vertices + e);
                }
            }
        }
        out
    }

    /// Reference coordinates of all nodes (edge nodes at midpoints).
    pub fn positions(&self, mesh: &Mesh) -> Vec<[f64; 3]> {
        let mut p = mesh.nodes.clone();
        p.extend(self.edges.iter().map(|&[a, b]| {
            let (x, y) = (mesh.nodes[a], mesh.nodes[b]);
            [
                0.5 * (x[0] + y[0]),
                0.5 * (x[1] + y[1]),
                0.5 * (x[2] + y[2]),
            ]
        }));
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate::box_mesh;

    #[test]
    fn edges_are_shared_and_counted_by_euler() {
        let m = box_mesh(1.0, 1.0, 1.0, [2, 2, 2]);
        let q = QuadraticTets::new(&m);
        // Euler for a 3-ball: V - E + F - T = 1
        let faces = {
            let mut f: Vec<[usize; 3]> = m
                .tets
                .iter()
                .flat_map(|t| {
                    [
                        [t[0], t[1], t[2]],
                        [t[0], t[1], t[3]],
                        [t[0], t[2], t[3]],
                        [t[1], t[2], t[3]],
                    ]
                    .map(|mut f| {
                        f.sort();
                        f
                    })
                })
                .collect();
            f.sort();
            f.dedup();
            f.len()
        };
        let v = m.n_nodes() as i64;
        let e = q.edges.len() as i64;
        assert_eq!(v - e + faces as i64 - m.n_tets() as i64, 1);
        let pos = q.positions(&m);
        for t in &q.tets {
            for (i, &[a, b]) in TET10_EDGES.iter().enumerate() {
                for k in 0..3 {
                    let mid = 0.5 * (pos[t[a]][k] + pos[t[b]][k]);
                    assert!((pos[t[4 + i]][k] - mid).abs() < 1e-15);
                }
            }
        }
    }
}
