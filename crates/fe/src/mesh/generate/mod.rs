//! Structured tetrahedral meshes for verification problems, benchmarks and the phantom:
//! blocks of hexahedra mapped by a function and split into six tets each (Kuhn/Freudenthal
//! split along the (0,0,0)-(1,1,1) index diagonal, which is conforming across a structured
//! grid and across blocks whose shared faces have the same index orientation).

mod bra;
mod breast;
mod cook;
mod lesion;
mod sphere;
mod torso;

pub use bra::{
    bra_chart, parametric_bra, skin_chart, BraComponent, BraError, BraStyle, BraSurface, BraWire,
    ComponentKind, WireKind,
};
pub use breast::{breast_on_slab, twin_breasts_on_slab, BreastOnSlab};
pub use cook::cooks_membrane;
pub use lesion::{
    conformal_lesion_phantom, graded_lines, lesion_host_phantom, lesion_mesh, LesionPhantom,
};
pub use sphere::sphere_shell_octant;
pub use torso::{torso_phantom, PhantomError, TorsoGeometry, TorsoPhantom, CUP_VOLUMES_ML};

use super::Mesh;
use std::collections::HashMap;

/// Nodes and tets of one structured block.
pub type Block = (Vec<[f64; 3]>, Vec<[usize; 4]>);

/// Node and tet lists of an `ni x nj x nk` cell block whose node `(i, j, k)` sits at
/// `map(i / ni, j / nj, k / nk)`. Tets are positively oriented.
pub fn structured_block(
    ni: usize,
    nj: usize,
    nk: usize,
    map: impl Fn(f64, f64, f64) -> [f64; 3],
) -> Block {
    let id = |i: usize, j: usize, k: usize| (k * (nj + 1) + j) * (ni + 1) + i;
    let mut nodes = Vec::with_capacity((ni + 1) * (nj + 1) * (nk + 1));
    for k in 0..=nk {
        for j in 0..=nj {
            for i in 0..=ni {
                nodes.push(map(
                    i as f64 / ni as f64,
                    j as f64 / nj as f64,
                    k as f64 / nk as f64,
                ));
            }
        }
    }
    // The six monotone lattice paths from corner 000 to 111.
    const PATHS: [[usize; 3]; 6] = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    let mut tets = Vec::with_capacity(6 * ni * nj * nk);
    for k in 0..nk {
        for j in 0..nj {
            for i in 0..ni {
                for path in PATHS {
                    let mut c = [i, j, k];
                    let mut t = [id(c[0], c[1], c[2]); 4];
                    for (s, &axis) in path.iter().enumerate() {
                        c[axis] += 1;
                        t[s + 1] = id(c[0], c[1], c[2]);
                    }
                    tets.push(t);
                }
            }
        }
    }
    let mut mesh = Mesh {
        nodes,
        tets,
        ..Default::default()
    };
    mesh.fix_orientation();
    (mesh.nodes, mesh.tets)
}

/// Concatenates blocks and merges nodes closer than `tol` (mm).
pub fn merge_blocks(blocks: Vec<Block>, tol: f64) -> Mesh {
    let mut nodes: Vec<[f64; 3]> = Vec::new();
    let mut tets = Vec::new();
    let mut index: HashMap<[i64; 3], usize> = HashMap::new();
    let key = |p: &[f64; 3]| p.map(|c| (c / tol).round() as i64);
    for (bn, bt) in blocks {
        let map: Vec<usize> = bn
            .iter()
            .map(|p| {
                *index.entry(key(p)).or_insert_with(|| {
                    nodes.push(*p);
                    nodes.len() - 1
                })
            })
            .collect();
        tets.extend(bt.iter().map(|t| t.map(|n| map[n])));
    }
    let n = tets.len();
    Mesh {
        nodes,
        tets,
        regions: vec!["tissue".to_string()],
        tet_region: vec![0; n],
        ..Default::default()
    }
}

/// A single-region box `[0, lx] x [0, ly] x [0, lz]` with `n` cells per side.
pub fn box_mesh(lx: f64, ly: f64, lz: f64, n: [usize; 3]) -> Mesh {
    let block = structured_block(n[0], n[1], n[2], |u, v, w| [u * lx, v * ly, w * lz]);
    merge_blocks(vec![block], 1e-9 * lx.min(ly).min(lz))
}

/// Node ids satisfying a predicate on the coordinates.
pub fn nodes_where(mesh: &Mesh, pred: impl Fn(&[f64; 3]) -> bool) -> Vec<usize> {
    (0..mesh.n_nodes())
        .filter(|&n| pred(&mesh.nodes[n]))
        .collect()
}

/// Outward boundary triangles all of whose nodes satisfy a predicate.
pub fn facets_where(mesh: &Mesh, pred: impl Fn(&[f64; 3]) -> bool) -> Vec<[usize; 3]> {
    super::boundary_faces(mesh)
        .into_iter()
        .filter(|f| f.nodes.iter().all(|&n| pred(&mesh.nodes[n])))
        .map(|f| f.nodes)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_is_valid_and_has_the_right_volume() {
        let m = box_mesh(2.0, 3.0, 4.0, [3, 4, 5]);
        assert!(m.validate().is_ok());
        assert_eq!(m.n_tets(), 6 * 60);
        assert!((m.volume() - 24.0).abs() < 1e-12);
        let skin = facets_where(&m, |_| true);
        assert!((m.surface_area(&skin) - 2.0 * (6.0 + 8.0 + 12.0)).abs() < 1e-12);
    }
}
