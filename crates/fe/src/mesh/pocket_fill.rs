//! Meshing the empty volume of an inflated pocket (seed 003 meshed its implants in the pockets
//! of Ω₁): between the pocket's two walls, node for node (a copied node faces its original;
//! a rim node is both), `layers` layers of prisms, each split into three tets with the
//! diagonal of every side face running from its lower-numbered column's bottom to the other's
//! top, so that neighbouring prisms share their diagonals and the filling is conforming. A
//! column on the rim has no height: the tets that would span it are dropped, and its prisms
//! become pyramids or single tets.
//!
//! The new tets share the wall nodes, so the fill is tied to the pocket; they are built where
//! the walls are at the deformed state and are stress-free there (a
//! [`crate::placement::Placement`] with the walls' displacement as its shift). The new
//! interior nodes sit at their deformed positions with no shift.

use super::pocket::Pocket;
use super::Mesh;
use nalgebra::Vector3;
use std::collections::HashMap;

/// What a pocket's filling added to the mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct PocketFill {
    /// The new tets (mesh indices), in the fill's region.
    pub tets: Vec<usize>,
    /// The new nodes (mesh indices).
    pub nodes: Vec<usize>,
    /// Per new node, its column (the lower wall's node under it) and level (1 to
    /// `layers - 1`; the lower wall is level 0, the upper `layers`).
    pub levels: Vec<(usize, usize)>,
    pub layers: usize,
    /// Per new tet, the shift of each corner from its reference position to where the tet
    /// was built (the wall's displacement; zero at a new node), mm.
    pub shift_mm: Vec<[[f64; 3]; 4]>,
    /// The volume filled, mm³.
    pub volume_mm3: f64,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FillError {
    #[error("the displacement has {0} nodes, the mesh {1}")]
    Displacement(usize, usize),
    #[error("a pocket is filled with at least one layer")]
    Layers,
    #[error("the pocket encloses no volume to fill: is it inflated?")]
    Empty,
    #[error("the pocket's walls cross at the deformed state: tet {0} of its filling is inverted")]
    Inverted(usize),
}

/// The most layers a pocket is filled with by [`layers_for`].
pub const MAX_LAYERS: usize = 8;
/// The fewest: two, so that the filling has nodes of its own between the walls.
pub const MIN_LAYERS: usize = 2;

/// Layers enough for the filling's tets to be about as deep as the wall's triangles are wide
/// where the pocket is deepest ([`MIN_LAYERS`] to [`MAX_LAYERS`]).
pub fn layers_for(mesh: &Mesh, pocket: &Pocket, displacement: &[[f64; 3]]) -> usize {
    let at = |n: usize| {
        Vector3::from(mesh.nodes[n])
            + Vector3::from(displacement.get(n).copied().unwrap_or([0.0; 3]))
    };
    let depth = pocket
        .split
        .iter()
        .map(|&(a, b)| (at(b) - at(a)).norm())
        .fold(0.0, f64::max);
    let (mut edges, mut n) = (0.0, 0usize);
    for f in &pocket.wall {
        for j in 0..3 {
            edges += (at(f[(j + 1) % 3]) - at(f[j])).norm();
            n += 1;
        }
    }
    let edge = edges / n.max(1) as f64;
    if !(edge > 0.0 && depth.is_finite()) {
        return MIN_LAYERS;
    }
    ((depth / edge).round() as usize).clamp(MIN_LAYERS, MAX_LAYERS)
}

/// Fills `pocket` (opened in `mesh`, deformed by `displacement` per node) with `layers`
/// layers of tets in region `region` (added to the mesh when new).
pub fn fill_pocket(
    mesh: &mut Mesh,
    pocket: &Pocket,
    displacement: &[[f64; 3]],
    layers: usize,
    region: &str,
) -> Result<PocketFill, FillError> {
    if displacement.len() != mesh.n_nodes() {
        return Err(FillError::Displacement(displacement.len(), mesh.n_nodes()));
    }
    if layers == 0 {
        return Err(FillError::Layers);
    }
    let n_old = displacement.len();
    let built: Vec<Vector3<f64>> = (0..n_old)
        .map(|n| Vector3::from(mesh.nodes[n]) + Vector3::from(displacement[n]))
        .collect();
    let copy: HashMap<usize, usize> = pocket.split.iter().copied().collect();
    let upper = |n: usize| copy.get(&n).copied().unwrap_or(n);
    // the cut faces, oriented from the lower wall towards the upper one
    let half = pocket.wall.len() / 2;
    let cut: Vec<[usize; 3]> = pocket.wall[..half]
        .iter()
        .map(|w| [w[0], w[2], w[1]])
        .collect();
    let region_id = match mesh.regions.iter().position(|r| r == region) {
        Some(r) => r,
        None => {
            mesh.regions.push(region.to_string());
            mesh.regions.len() - 1
        }
    };
    // the node of column `n` at level `k`: the wall at 0 and `layers`, new nodes between
    let mut level_nodes: HashMap<(usize, usize), usize> = HashMap::new();
    let mut new_nodes = Vec::new();
    let mut levels = Vec::new();
    let mut node_at = |mesh: &mut Mesh, n: usize, k: usize| -> usize {
        let top = upper(n);
        if k == 0 || top == n {
            return n;
        }
        if k == layers {
            return top;
        }
        *level_nodes.entry((n, k)).or_insert_with(|| {
            let s = k as f64 / layers as f64;
            let x = built[n] * (1.0 - s) + built[top] * s;
            mesh.nodes.push(x.into());
            new_nodes.push(mesh.nodes.len() - 1);
            levels.push((n, k));
            mesh.nodes.len() - 1
        })
    };
    let first_tet = mesh.n_tets();
    let mut shift_mm = Vec::new();
    let mut volume_mm3 = 0.0;
    for f in &cut {
        let mut col = *f;
        col.sort_unstable();
        // the prism points from its base `f` to its top; sorting may have reversed the base
        let [p, q, r] = col;
        let even = [[p, q, r], [q, r, p], [r, p, q]].contains(f);
        for k in 0..layers {
            let lo = col.map(|n| node_at(mesh, n, k));
            let hi = col.map(|n| node_at(mesh, n, k + 1));
            let [a0, b0, c0] = lo;
            let [a1, b1, c1] = hi;
            // signs of the three tets in a prism whose base points to its top
            let pieces = [
                ([a0, b0, c0, c1], 1.0),
                ([a0, b0, b1, c1], -1.0),
                ([a0, a1, b1, c1], 1.0),
            ];
            for (mut t, sign) in pieces {
                if (0..4).any(|i| (i + 1..4).any(|j| t[i] == t[j])) {
                    continue;
                }
                let [p, q, r, w] = t.map(|n| built.get(n).map_or(mesh.nodes[n], |&y| y.into()));
                let expected = if even { sign } else { -sign };
                let v = expected * super::signed_volume(p, q, r, w);
                if v == 0.0 {
                    return Err(FillError::Empty);
                }
                if v.is_nan() || v < 0.0 {
                    return Err(FillError::Inverted(mesh.n_tets()));
                }
                if expected < 0.0 {
                    t.swap(2, 3);
                }
                volume_mm3 += v;
                shift_mm.push(t.map(|n| displacement.get(n).copied().unwrap_or([0.0; 3])));
                mesh.tets.push(t);
                mesh.tet_region.push(region_id);
            }
        }
    }
    if mesh.n_tets() == first_tet {
        return Err(FillError::Empty);
    }
    Ok(PocketFill {
        tets: (first_tet..mesh.n_tets()).collect(),
        nodes: new_nodes,
        levels,
        layers,
        shift_mm,
        volume_mm3,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cavity::Cavity;
    use crate::mesh::boundary_faces;
    use crate::mesh::generate::box_mesh;
    use crate::mesh::pocket::open_pocket;
    use std::collections::BTreeSet;

    /// A 6x6x4 block, the upper half its own region, with a pocket cut in the mid plane
    /// under a 4x4 square and its upper wall lifted by a smooth bump.
    fn inflated() -> (Mesh, Pocket, Vec<[f64; 3]>) {
        let mut m = box_mesh(6.0, 6.0, 4.0, [6, 6, 4]);
        m.regions = vec!["chest".into(), "breast".into()];
        m.tet_region = m
            .tets
            .iter()
            .map(|t| usize::from(t.iter().map(|&n| m.nodes[n][2]).sum::<f64>() / 4.0 > 2.0))
            .collect();
        let inside = |c: [f64; 3]| (c[0] - 3.0).abs() < 2.0 && (c[1] - 3.0).abs() < 2.0;
        let pocket = open_pocket(&mut m, "chest", "breast", |_, c| inside(c)).unwrap();
        let mut u = vec![[0.0; 3]; m.n_nodes()];
        for &(_, c) in &pocket.split {
            let [x, y, _] = m.nodes[c];
            let bump = (std::f64::consts::PI * (x - 1.0) / 4.0).sin()
                * (std::f64::consts::PI * (y - 1.0) / 4.0).sin();
            u[c] = [0.1 * bump, 0.0, 0.8 * bump];
        }
        (m, pocket, u)
    }

    #[test]
    fn a_filling_tiles_the_pocket_exactly_and_is_bounded_by_its_walls() {
        for layers in [1, 3] {
            let (mut m, pocket, u) = inflated();
            let n0 = m.n_nodes();
            let cavity = Cavity::closed("pocket", pocket.wall.clone(), &m.nodes, 0.0);
            let v = cavity.volume(|n| Vector3::from(m.nodes[n]) + Vector3::from(u[n]));
            assert!(v > 1.0, "{v}");
            let fill = fill_pocket(&mut m, &pocket, &u, layers, "implant").unwrap();
            assert!(
                (fill.volume_mm3 - v).abs() < 1e-10 * v,
                "{} vs {v}",
                fill.volume_mm3
            );
            assert_eq!(m.regions[2], "implant");
            // one new node per copied node and inner level
            assert_eq!(fill.nodes.len(), pocket.split.len() * (layers - 1));
            assert_eq!(m.n_nodes(), n0 + fill.nodes.len());
            // the filling alone at its built positions: every tet positive, its outer faces
            // exactly the pocket's wall (so it is conforming and leaves no gap)
            let mut alone = m.clone();
            alone.nodes = (0..m.n_nodes())
                .map(|n| {
                    let d = u.get(n).copied().unwrap_or([0.0; 3]);
                    std::array::from_fn(|k| m.nodes[n][k] + d[k])
                })
                .collect();
            alone.tets = fill.tets.iter().map(|&e| m.tets[e]).collect();
            alone.tet_region = vec![2; fill.tets.len()];
            for e in 0..alone.n_tets() {
                assert!(alone.tet_volume(e) > 0.0);
            }
            let sorted = |f: [usize; 3]| {
                let mut k = f;
                k.sort_unstable();
                k
            };
            let outer: BTreeSet<[usize; 3]> = boundary_faces(&alone)
                .iter()
                .map(|f| sorted(f.nodes))
                .collect();
            // a wall triangle with all three nodes on the rim encloses nothing and is skipped
            let wall: BTreeSet<[usize; 3]> = pocket
                .wall
                .iter()
                .map(|&f| sorted(f))
                .filter(|f| {
                    f.iter()
                        .any(|n| pocket.split.iter().any(|s| s.0 == *n || s.1 == *n))
                })
                .collect();
            assert_eq!(outer, wall);
            // the shifts are the wall's displacement, zero at the new nodes
            for (t, s) in fill.tets.iter().map(|&e| m.tets[e]).zip(&fill.shift_mm) {
                for (n, d) in t.iter().zip(s) {
                    assert_eq!(*d, u.get(*n).copied().unwrap_or([0.0; 3]));
                }
            }
        }
    }

    #[test]
    fn an_empty_or_crossed_pocket_is_refused() {
        let (mut m, pocket, u) = inflated();
        let flat = vec![[0.0; 3]; m.n_nodes()];
        assert_eq!(
            fill_pocket(&mut m.clone(), &pocket, &flat, 2, "implant"),
            Err(FillError::Empty)
        );
        let crossed: Vec<[f64; 3]> = u.iter().map(|d| [d[0], d[1], -d[2]]).collect();
        assert!(matches!(
            fill_pocket(&mut m.clone(), &pocket, &crossed, 2, "implant"),
            Err(FillError::Inverted(_))
        ));
        assert_eq!(
            fill_pocket(&mut m, &pocket, &u, 0, "implant"),
            Err(FillError::Layers)
        );
    }
}
