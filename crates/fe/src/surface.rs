//! A triangle surface in space (mm): the skin of a mesh, a registered target, a lesion
//! outline. Readers and writers of STL and OBJ are in the formats crate.

use std::collections::HashMap;

/// Relative welding tolerance (fraction of the bounding-box diagonal).
pub const WELD_TOLERANCE: f64 = 1e-9;

/// A triangle surface (coordinates in mm).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Surface {
    pub vertices: Vec<[f64; 3]>,
    /// Vertex index triples; the right-hand normal gives the facet orientation.
    pub triangles: Vec<[usize; 3]>,
}

/// A triangle surface whose triangles belong to named groups (a bra's components, from OBJ
/// `g` or `o` statements).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GroupedSurface {
    pub surface: Surface,
    /// Group names in order of first appearance (`default` for faces before any group).
    pub groups: Vec<String>,
    /// Group of each triangle (index in `groups`).
    pub group: Vec<usize>,
}

impl Surface {
    /// The boundary of a tet mesh moved by nodal displacements (mm), outward oriented;
    /// vertices are the boundary nodes, renumbered in increasing node order.
    pub fn deformed_boundary(mesh: &crate::mesh::Mesh, displacement: &[[f64; 3]]) -> Self {
        let faces = crate::mesh::boundary_faces(mesh);
        let mut index = vec![usize::MAX; mesh.n_nodes()];
        let mut nodes: Vec<usize> = faces.iter().flat_map(|f| f.nodes).collect();
        nodes.sort_unstable();
        nodes.dedup();
        let vertices = nodes
            .iter()
            .enumerate()
            .map(|(i, &n)| {
                index[n] = i;
                let (x, u) = (
                    mesh.nodes[n],
                    displacement.get(n).copied().unwrap_or([0.0; 3]),
                );
                [x[0] + u[0], x[1] + u[1], x[2] + u[2]]
            })
            .collect();
        let triangles = faces.iter().map(|f| f.nodes.map(|n| index[n])).collect();
        Self {
            vertices,
            triangles,
        }
    }

    /// Merges vertices closer than `rel_tol` times the bounding-box diagonal (see the module
    /// docs), drops collapsed triangles, and returns the number of vertices removed.
    /// Vertices keep their first-seen order. Non-finite coordinates are only merged when equal.
    pub fn weld(&mut self, rel_tol: f64) -> usize {
        self.weld_tracked(rel_tol).0
    }

    /// [`Surface::weld`], also returning the original index of every triangle kept (so that
    /// per-triangle data, such as a group, follows the welding).
    pub fn weld_tracked(&mut self, rel_tol: f64) -> (usize, Vec<usize>) {
        let n = self.vertices.len();
        if n == 0 {
            return (0, (0..self.triangles.len()).collect());
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in self
            .vertices
            .iter()
            .filter(|p| p.iter().all(|c| c.is_finite()))
        {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let diag =
            ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt();
        let tol = rel_tol * diag;
        let extent = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
        // A grid is usable when the tolerance is positive and cell indices stay small.
        let grid = tol > 0.0 && tol.is_finite() && extent / tol < 1e15;

        let mut remap = Vec::with_capacity(n);
        let mut out: Vec<[f64; 3]> = Vec::new();
        let mut exact: HashMap<[u64; 3], usize> = HashMap::new();
        let mut cells: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
        for p in &self.vertices {
            let finite = p.iter().all(|c| c.is_finite());
            let id = if !grid || !finite {
                let key = [p[0].to_bits(), p[1].to_bits(), p[2].to_bits()];
                *exact.entry(key).or_insert_with(|| {
                    out.push(*p);
                    out.len() - 1
                })
            } else {
                let key = [0, 1, 2].map(|k| ((p[k] - lo[k]) / tol).floor() as i64);
                let mut found = None;
                'search: for dx in -1..=1 {
                    for dy in -1..=1 {
                        for dz in -1..=1 {
                            let k = [key[0] + dx, key[1] + dy, key[2] + dz];
                            if let Some(ids) = cells.get(&k) {
                                for &r in ids {
                                    let q = out[r];
                                    let d2 = (p[0] - q[0]).powi(2)
                                        + (p[1] - q[1]).powi(2)
                                        + (p[2] - q[2]).powi(2);
                                    if d2 <= tol * tol {
                                        found = Some(r);
                                        break 'search;
                                    }
                                }
                            }
                        }
                    }
                }
                match found {
                    Some(r) => r,
                    None => {
                        out.push(*p);
                        cells.entry(key).or_default().push(out.len() - 1);
                        out.len() - 1
                    }
                }
            };
            remap.push(id);
        }
        let removed = n - out.len();
        self.vertices = out;
        let map = |v: usize| remap.get(v).copied().unwrap_or(v);
        let (kept, triangles): (Vec<usize>, Vec<[usize; 3]>) = self
            .triangles
            .iter()
            .map(|t| [map(t[0]), map(t[1]), map(t[2])])
            .enumerate()
            .filter(|(_, t)| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
            .unzip();
        self.triangles = triangles;
        (removed, kept)
    }

    /// Unit normal of triangle `t` (zero for a degenerate or invalid one).
    pub fn normal(&self, t: [usize; 3]) -> [f64; 3] {
        let (Some(a), Some(b), Some(c)) = (
            self.vertices.get(t[0]),
            self.vertices.get(t[1]),
            self.vertices.get(t[2]),
        ) else {
            return [0.0; 3];
        };
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        if len > 0.0 && len.is_finite() {
            [n[0] / len, n[1] / len, n[2] / len]
        } else {
            [0.0; 3]
        }
    }

    /// The corners of triangle `t`; missing vertices come out as NaN.
    pub fn corners(&self, t: [usize; 3]) -> [[f64; 3]; 3] {
        t.map(|v| self.vertices.get(v).copied().unwrap_or([f64::NAN; 3]))
    }
}
