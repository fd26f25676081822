//! Opening a pocket inside a mesh (the surgeon's dissection before an implant goes in): the
//! faces between two regions under a footprint are cut, so that a cavity between the two
//! sides can be inflated ([`crate::cavity`]). Every node strictly inside the cut gets a copy
//! that the upper region's tets take; the rim, where the cut ends, stays shared, so the pocket
//! is closed. Its wall is the cut seen from both sides, oriented out of the cavity; it encloses
//! no volume until the cavity is inflated.

use super::boundary::TET_FACES;
use super::Mesh;
use std::collections::{BTreeSet, HashMap};

/// A pocket cut into a mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Pocket {
    /// The cavity wall: the lower side's triangles (into the lower region), then the upper
    /// side's (into the upper region, on the copied nodes).
    pub wall: Vec<[usize; 3]>,
    /// `(original, copy)` of every node strictly inside the cut.
    pub split: Vec<(usize, usize)>,
    /// The nodes of the rim (shared by both sides).
    pub rim: Vec<usize>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PocketError {
    #[error("region '{0}' is not in the mesh")]
    UnknownRegion(String),
    #[error("no face between '{lower}' and '{upper}' lies under the footprint")]
    Empty { lower: String, upper: String },
    #[error("the cut under the footprint has no node inside its rim: make the footprint larger than an element")]
    NoInterior,
}

/// Cuts `mesh` along the faces between regions `lower` and `upper` that satisfy `under` (given
/// the face's sorted nodes and its centroid). A node of the cut is copied when every face it has between the two regions is cut
/// and it touches no other region and no outer surface; the copies go to the upper region's
/// tets. Node and facet sets keep the original (lower-side) nodes.
pub fn open_pocket(
    mesh: &mut Mesh,
    lower: &str,
    upper: &str,
    under: impl Fn(&[usize; 3], [f64; 3]) -> bool,
) -> Result<Pocket, PocketError> {
    let region = |name: &str| {
        mesh.regions
            .iter()
            .position(|r| r == name)
            .ok_or_else(|| PocketError::UnknownRegion(name.to_string()))
    };
    let (lo, up) = (region(lower)?, region(upper)?);
    // every face, by its sorted nodes: the tets that own it
    let mut owners: HashMap<[usize; 3], Vec<(usize, usize)>> = HashMap::new();
    for (e, t) in mesh.tets.iter().enumerate() {
        for (lf, f) in TET_FACES.iter().enumerate() {
            let mut key = [t[f[0]], t[f[1]], t[f[2]]];
            key.sort_unstable();
            owners.entry(key).or_default().push((e, lf));
        }
    }
    let mut cut = Vec::new(); // (lower tet's outward triple)
    let mut interface_nodes_outside: BTreeSet<usize> = BTreeSet::new();
    let mut outer_nodes: BTreeSet<usize> = BTreeSet::new();
    let mut keys: Vec<_> = owners.keys().copied().collect();
    keys.sort_unstable();
    for key in keys {
        let own = &owners[&key];
        if own.len() == 1 {
            outer_nodes.extend(key);
            continue;
        }
        let regions: Vec<usize> = own.iter().map(|&(e, _)| mesh.tet_region[e]).collect();
        let Some(i) = regions.iter().position(|&r| r == lo) else {
            continue;
        };
        if !regions.contains(&up) {
            continue;
        }
        let (e, lf) = own[i];
        let t = mesh.tets[e];
        let f = TET_FACES[lf].map(|a| t[a]);
        let c = std::array::from_fn(|k| f.iter().map(|&n| mesh.nodes[n][k]).sum::<f64>() / 3.0);
        if under(&key, c) {
            cut.push(f);
        } else {
            interface_nodes_outside.extend(key);
        }
    }
    if cut.is_empty() {
        return Err(PocketError::Empty {
            lower: lower.into(),
            upper: upper.into(),
        });
    }
    // the cut's boundary edges bound it: their nodes are rim
    let mut edges: HashMap<[usize; 2], usize> = HashMap::new();
    for f in &cut {
        for j in 0..3 {
            let mut e = [f[j], f[(j + 1) % 3]];
            e.sort_unstable();
            *edges.entry(e).or_default() += 1;
        }
    }
    let mut rim: BTreeSet<usize> = edges
        .iter()
        .filter(|(_, &n)| n == 1)
        .flat_map(|(e, _)| *e)
        .collect();
    let cut_nodes: BTreeSet<usize> = cut.iter().flatten().copied().collect();
    // a node touching a third region stays shared too
    let mut other_region: BTreeSet<usize> = BTreeSet::new();
    for (e, t) in mesh.tets.iter().enumerate() {
        let r = mesh.tet_region[e];
        if r != lo && r != up {
            other_region.extend(t.iter().filter(|n| cut_nodes.contains(n)));
        }
    }
    for &n in &cut_nodes {
        if interface_nodes_outside.contains(&n)
            || outer_nodes.contains(&n)
            || other_region.contains(&n)
        {
            rim.insert(n);
        }
    }
    let inner: Vec<usize> = cut_nodes
        .iter()
        .copied()
        .filter(|n| !rim.contains(n))
        .collect();
    if inner.is_empty() {
        return Err(PocketError::NoInterior);
    }
    let mut copy = HashMap::with_capacity(inner.len());
    let mut split = Vec::with_capacity(inner.len());
    for &n in &inner {
        let c = mesh.nodes.len();
        mesh.nodes.push(mesh.nodes[n]);
        copy.insert(n, c);
        split.push((n, c));
    }
    for (e, t) in mesh.tets.iter_mut().enumerate() {
        if mesh.tet_region[e] == up {
            for n in t.iter_mut() {
                if let Some(&c) = copy.get(n) {
                    *n = c;
                }
            }
        }
    }
    let moved = |n: usize| copy.get(&n).copied().unwrap_or(n);
    // lower side: into the lower region (the lower tet's outward triple reversed); upper side:
    // into the upper region (the same triple on the copies: the upper tet's outward reversed)
    let mut wall: Vec<[usize; 3]> = cut.iter().map(|f| [f[0], f[2], f[1]]).collect();
    wall.extend(cut.iter().map(|f| f.map(moved)));
    Ok(Pocket {
        wall,
        split,
        rim: rim.into_iter().collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cavity::Cavity;
    use crate::mesh::boundary_faces;
    use crate::mesh::generate::box_mesh;
    use nalgebra::Vector3;

    /// A 4x4x4 block, the upper half (z > 2) its own region.
    fn two_layers() -> Mesh {
        let mut m = box_mesh(4.0, 4.0, 4.0, [4, 4, 4]);
        m.regions = vec!["chest".into(), "breast".into()];
        m.tet_region = m
            .tets
            .iter()
            .map(|t| {
                let z = t.iter().map(|&n| m.nodes[n][2]).sum::<f64>() / 4.0;
                usize::from(z > 2.0)
            })
            .collect();
        m
    }

    #[test]
    fn a_pocket_cut_under_a_footprint_is_closed_and_empty() {
        let mut m = two_layers();
        let n0 = m.n_nodes();
        // the 2x2 cells around the centre of the mid plane: 8 faces on 9 nodes, the centre
        // one inside the rim
        let inside = |c: [f64; 3]| (c[0] - 2.0).abs() < 1.2 && (c[1] - 2.0).abs() < 1.2;
        let pocket = open_pocket(&mut m, "chest", "breast", |_, c| inside(c)).unwrap();
        assert_eq!(pocket.wall.len(), 16);
        assert_eq!(pocket.rim.len(), 8);
        assert_eq!(pocket.split.len(), 1);
        let (centre, copy) = pocket.split[0];
        assert_eq!(m.nodes[centre], [2.0, 2.0, 2.0]);
        assert_eq!(m.n_nodes(), n0 + 1);
        assert!(m.validate().is_ok());
        // the cut faces with a copied node are now outer faces, from both sides; a face with
        // its three nodes on the rim stays whole (it cannot open)
        let opening = pocket.wall[..8]
            .iter()
            .filter(|f| f.contains(&centre))
            .count();
        assert!((4..8).contains(&opening), "{opening}");
        let before = boundary_faces(&two_layers()).len();
        assert_eq!(boundary_faces(&m).len(), before + 2 * opening);
        // no upper tet keeps the original centre, no lower tet takes the copy
        for (e, t) in m.tets.iter().enumerate() {
            let upper = m.tet_region[e] == 1;
            let keeps = if upper { centre } else { copy };
            assert!(!t.contains(&keeps));
        }
        // closed: its volume is zero from any apex, and lifting the copy by 0.1 opens it by
        // 0.1 times the integral of the copy's hat function, a third of its triangles' area
        let mut cavity = Cavity::closed("pocket", pocket.wall.clone(), &m.nodes, 0.0);
        let at = |x: &Vec<[f64; 3]>| {
            let x = x.clone();
            move |n: usize| Vector3::from(x[n])
        };
        assert!(cavity.volume(at(&m.nodes)).abs() < 1e-12);
        cavity.apex_mm = [7.0, -3.0, 11.0];
        assert!(cavity.volume(at(&m.nodes)).abs() < 1e-11);
        let mut lifted = m.nodes.clone();
        lifted[copy][2] += 0.1;
        let hat: f64 = pocket.wall[8..]
            .iter()
            .filter(|f| f.contains(&copy))
            .map(|f| {
                let [a, b, c] = f.map(|n| Vector3::from(m.nodes[n]));
                (b - a).cross(&(c - a)).norm() / 2.0 / 3.0
            })
            .sum();
        assert!(hat > 0.5);
        let v = cavity.volume(at(&lifted));
        assert!((v - 0.1 * hat).abs() < 1e-12, "{v} vs {}", 0.1 * hat);
    }

    #[test]
    fn a_footprint_beside_the_interface_or_too_small_is_refused() {
        let mut m = two_layers();
        assert!(matches!(
            open_pocket(&mut m, "chest", "breast", |_, c| c[0] > 10.0),
            Err(PocketError::Empty { .. })
        ));
        assert!(matches!(
            open_pocket(&mut m, "chest", "breast", |_, c| (c[0] - 2.2).abs() < 0.5
                && (c[1] - 2.2).abs() < 0.5),
            Err(PocketError::NoInterior)
        ));
        assert!(matches!(
            open_pocket(&mut m, "chest", "implant", |_, _| true),
            Err(PocketError::UnknownRegion(_))
        ));
    }
}
