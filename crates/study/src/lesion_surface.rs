//! A lesion given by its closed surface (a segmentation exported as STL) as a tet mesh, for
//! the overlap and Dice of Table 1: the star tetrahedralization from the surface's centroid,
//! one tet `(c, a, b, d)` per triangle `(a, b, d)`.
//!
//! It is exact (the tets tile the enclosed volume without overlap) when the surface is closed,
//! consistently oriented and star-shaped about `c` (every triangle seen from `c` from its
//! inside), which a segmented lesion usually is; anything else is refused with the reason, and
//! the lesion should then come as a tet mesh. `c` is the centroid of the surface's area (a
//! convex or mildly concave lesion's interior point).

use std::collections::HashMap;

use super::lesion::{LesionError, LesionGeometry};
use mammasim_fe::mesh::{cross, dot, sub};
use mammasim_fe::surface::Surface;

impl LesionGeometry {
    /// The volume enclosed by `surface` as a star of tets from its area centroid. The surface
    /// may be oriented outward or inward (all triangles alike). Errors: no triangles, an index
    /// out of range, a non-finite vertex, an edge not shared by exactly two triangles (not
    /// closed), inconsistent orientation, or not star-shaped about the centroid.
    pub fn from_closed_surface(surface: &Surface) -> Result<Self, LesionError> {
        let v = &surface.vertices;
        let tris = &surface.triangles;
        if tris.is_empty() {
            return Err(LesionError::NoTets);
        }
        for (i, p) in v.iter().enumerate() {
            if !p.iter().all(|c| c.is_finite()) {
                return Err(LesionError::NonFiniteNode { node: i });
            }
        }
        for t in tris {
            if let Some(&node) = t.iter().find(|&&i| i >= v.len()) {
                return Err(LesionError::NodeOutOfRange {
                    node,
                    n_nodes: v.len(),
                });
            }
        }
        // closed and consistently oriented: each directed edge once, its reverse once
        let mut directed: HashMap<(usize, usize), usize> = HashMap::new();
        for t in tris {
            for k in 0..3 {
                *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
            }
        }
        for (&(a, b), &count) in &directed {
            if count != 1 || directed.get(&(b, a)) != Some(&1) {
                return Err(LesionError::OpenSurface { a, b });
            }
        }
        // area centroid
        let mut area = 0.0;
        let mut c = [0.0; 3];
        for t in tris {
            let [a, b, d] = t.map(|i| v[i]);
            let n = cross(sub(b, a), sub(d, a));
            let w = 0.5 * dot(n, n).sqrt();
            area += w;
            for k in 0..3 {
                c[k] += w * (a[k] + b[k] + d[k]) / 3.0;
            }
        }
        if area <= 0.0 {
            return Err(LesionError::NoTets);
        }
        let c = c.map(|x| x / area);
        // every triangle must face away from c, all with the same sign
        let volumes: Vec<f64> = tris
            .iter()
            .map(|t| {
                let [a, b, d] = t.map(|i| v[i]);
                dot(sub(a, c), cross(sub(b, c), sub(d, c))) / 6.0
            })
            .collect();
        let total: f64 = volumes.iter().sum();
        let sign = total.signum();
        let scale = total.abs() / tris.len() as f64;
        if let Some(bad) = volumes.iter().position(|&vol| vol * sign <= 1e-9 * scale) {
            return Err(LesionError::NotStarShaped { triangle: bad });
        }
        let mut nodes = v.clone();
        let centre = nodes.len();
        nodes.push(c);
        let tets = tris
            .iter()
            .map(|t| {
                if sign > 0.0 {
                    [centre, t[0], t[1], t[2]]
                } else {
                    [centre, t[0], t[2], t[1]]
                }
            })
            .collect();
        LesionGeometry::new(nodes, tets)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit cube's surface, 12 outward triangles, with its corner at `o`.
    fn cube_surface(o: [f64; 3]) -> Surface {
        let vertices = (0..8)
            .map(|i| {
                [
                    o[0] + (i & 1) as f64,
                    o[1] + ((i >> 1) & 1) as f64,
                    o[2] + ((i >> 2) & 1) as f64,
                ]
            })
            .collect();
        let triangles = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        Surface {
            vertices,
            triangles,
        }
    }

    #[test]
    fn a_closed_cube_surface_encloses_the_unit_volume_either_orientation() {
        let s = cube_surface([2.0, -1.0, 0.5]);
        let g = LesionGeometry::from_closed_surface(&s).unwrap();
        assert!((g.volume() - 1.0).abs() < 1e-12, "{}", g.volume());
        let c = g.centroid();
        for (ck, want) in c.iter().zip([2.5, -0.5, 1.0]) {
            assert!((ck - want).abs() < 1e-12);
        }
        assert!((g.surface_area() - 6.0).abs() < 1e-12);
        let mut inward = s.clone();
        for t in &mut inward.triangles {
            t.swap(1, 2);
        }
        let g2 = LesionGeometry::from_closed_surface(&inward).unwrap();
        assert!((g2.volume() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn open_or_inconsistent_surfaces_are_refused() {
        let mut open = cube_surface([0.0; 3]);
        open.triangles.pop();
        assert!(matches!(
            LesionGeometry::from_closed_surface(&open),
            Err(LesionError::OpenSurface { .. })
        ));
        let mut flipped = cube_surface([0.0; 3]);
        flipped.triangles[0].swap(1, 2);
        assert!(matches!(
            LesionGeometry::from_closed_surface(&flipped),
            Err(LesionError::OpenSurface { .. })
        ));
    }

    #[test]
    fn a_surface_not_star_shaped_about_its_centroid_is_refused() {
        // the cube with its corner (1, 1, 1) pulled in to (0.1, 0.1, 0.1): a deep dent whose
        // triangles face the centroid from behind
        let mut s = cube_surface([0.0; 3]);
        s.vertices[7] = [0.1, 0.1, 0.1];
        assert!(matches!(
            LesionGeometry::from_closed_surface(&s),
            Err(LesionError::NotStarShaped { .. })
        ));
    }
}
