//! Landmark positions and displacements: a landmark is a one-node set (its node's
//! displacement) or a named point (displacement interpolated in the tet that contains it).

use mammasim_fe::mesh::{signed_volume, Mesh};

/// Barycentric coordinates of `p` in tet `e`.
fn barycentric(mesh: &Mesh, e: usize, p: [f64; 3]) -> [f64; 4] {
    let t = mesh.tets[e];
    let x = t.map(|n| mesh.nodes[n]);
    let v = signed_volume(x[0], x[1], x[2], x[3]);
    [
        signed_volume(p, x[1], x[2], x[3]) / v,
        signed_volume(x[0], p, x[2], x[3]) / v,
        signed_volume(x[0], x[1], p, x[3]) / v,
        signed_volume(x[0], x[1], x[2], p) / v,
    ]
}

/// The tet containing `p` (or the nearest by barycentric violation) and its coordinates.
pub fn locate(mesh: &Mesh, p: [f64; 3]) -> Option<(usize, [f64; 4])> {
    let mut best: Option<(usize, [f64; 4], f64)> = None;
    for e in 0..mesh.n_tets() {
        let l = barycentric(mesh, e, p);
        let violation = l.iter().map(|&x| (-x).max(0.0)).sum::<f64>();
        if best.as_ref().is_none_or(|b| violation < b.2) {
            best = Some((e, l, violation));
            if violation == 0.0 {
                break;
            }
        }
    }
    best.map(|(e, l, _)| (e, l))
}

/// Displacement (mm) of landmark `name`, or `None` when it is unknown.
pub fn landmark_displacement(
    mesh: &Mesh,
    displacement: &[[f64; 3]],
    name: &str,
) -> Option<([f64; 3], [f64; 3])> {
    if let Some(set) = mesh.node_sets.get(name) {
        if set.len() == 1 && !mesh.landmarks.contains_key(name) {
            let n = set[0];
            return Some((mesh.nodes[n], displacement[n]));
        }
    }
    let p = *mesh.landmarks.get(name)?;
    let (e, l) = locate(mesh, p)?;
    let t = mesh.tets[e];
    let mut u = [0.0; 3];
    for a in 0..4 {
        for k in 0..3 {
            u[k] += l[a] * displacement[t[a]][k];
        }
    }
    Some((p, u))
}

#[cfg(test)]
mod tests {
    use super::*;
    use mammasim_fe::mesh::generate::box_mesh;

    #[test]
    fn interpolates_an_affine_field_exactly() {
        let mut m = box_mesh(10.0, 10.0, 10.0, [3, 3, 3]);
        m.landmarks.insert("p".into(), [3.3, 7.1, 5.5]);
        let u: Vec<[f64; 3]> = m
            .nodes
            .iter()
            .map(|x| [0.1 * x[0] + 1.0, -0.2 * x[1], 0.05 * x[2] + 0.3 * x[0]])
            .collect();
        let (p, d) = landmark_displacement(&m, &u, "p").unwrap();
        let exact = [0.1 * p[0] + 1.0, -0.2 * p[1], 0.05 * p[2] + 0.3 * p[0]];
        for k in 0..3 {
            assert!((d[k] - exact[k]).abs() < 1e-12);
        }
        assert!(landmark_displacement(&m, &u, "nowhere").is_none());
    }
}
