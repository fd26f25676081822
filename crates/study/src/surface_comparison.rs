//! Seed 003's comparison of the predicted breast with the patient's after surgery: the
//! post-operative scan is aligned rigidly on points that surgery does not move (the chest
//! wall), then every predicted skin node is measured against it by its closest point. The
//! surface RMS per breast and for both is seed 003's Eq. 3, `RMS = sqrt(Σ d_i² / N)`.
//!
//! The alignment is point-to-plane ICP: with the current motion `x_i = R p_i + t` of the
//! model's chest-wall points `p_i`, their closest scan points `c_i` and the scan's normals
//! `n_i` there, the small rotation `ω` and translation `τ` minimizing
//!
//! ```text
//! Σ ((x_i − c_i) · n_i + ω · (x_i × n_i) + τ · n_i)²                                   (1)
//! ```
//!
//! (a 6x6 least-squares problem) update `R ← Rot(ω) R`, `t ← Rot(ω) t + τ` until the step is
//! below [`ALIGN_STEP_TOL`]: quadratic near the solution on a surface that fixes all six
//! motions (a chest wall with its cut edges; a cylinder alone would leave its axis free).

use super::target_surface::{TargetSurface, TargetSurfaceError};
use mammasim_fe::surface::Surface;
use nalgebra::{Matrix3, Matrix6, Rotation3, Vector3, Vector6};
use serde::Serialize;

/// The alignment stops when its step moves no point by more than this, mm.
pub const ALIGN_STEP_TOL: f64 = 1e-9;
/// Iterations of the alignment at most.
pub const ALIGN_MAX_ITERATIONS: usize = 100;

/// A rigid motion `x ↦ R x + t`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct RigidMotion {
    /// `R`, row by row.
    pub rotation: [[f64; 3]; 3],
    /// `t`, mm.
    pub translation_mm: [f64; 3],
}

impl RigidMotion {
    pub fn identity() -> Self {
        Self {
            rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            translation_mm: [0.0; 3],
        }
    }

    fn matrix(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|i, j| self.rotation[i][j])
    }

    fn from_parts(r: &Matrix3<f64>, t: &Vector3<f64>) -> Self {
        Self {
            rotation: std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)])),
            translation_mm: (*t).into(),
        }
    }

    pub fn apply(&self, x: [f64; 3]) -> [f64; 3] {
        (self.matrix() * Vector3::from(x) + Vector3::from(self.translation_mm)).into()
    }

    /// The motion that undoes this one.
    pub fn inverse(&self) -> Self {
        let rt = self.matrix().transpose();
        Self::from_parts(&rt, &(-(rt * Vector3::from(self.translation_mm))))
    }

    /// The rotation's angle, degrees.
    pub fn angle_deg(&self) -> f64 {
        let c = ((self.matrix().trace() - 1.0) / 2.0).clamp(-1.0, 1.0);
        c.acos().to_degrees()
    }
}

/// How the scan was aligned: the motion that takes the model's frame to the scan's, and the
/// chest-wall points' distance to the scan after it.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Alignment {
    pub model_to_scan: RigidMotion,
    /// The rotation's angle, degrees, and the translation's length, mm.
    pub angle_deg: f64,
    pub shift_mm: f64,
    /// RMS of the chest-wall points' distance to the scan after alignment, mm.
    pub rms_mm: f64,
    pub points: usize,
    pub iterations: usize,
}

fn unit_normal(s: &Surface, t: usize) -> Vector3<f64> {
    let [a, b, c] = s.triangles[t].map(|v| Vector3::from(s.vertices[v]));
    (b - a)
        .cross(&(c - a))
        .try_normalize(0.0)
        .unwrap_or_else(Vector3::zeros)
}

/// Aligns `scan` on the model's `points` (its chest wall) by Eq. 1, from no motion.
pub fn align(points: &[[f64; 3]], scan: &Surface) -> Result<Alignment, TargetSurfaceError> {
    let index = TargetSurface::new(scan)?;
    let p: Vec<Vector3<f64>> = points.iter().map(|&x| Vector3::from(x)).collect();
    let mut r = Matrix3::identity();
    let mut t = Vector3::zeros();
    let mut iterations = 0;
    for it in 1..=ALIGN_MAX_ITERATIONS {
        iterations = it;
        let mut a = Matrix6::<f64>::zeros();
        let mut b = Vector6::<f64>::zeros();
        for pi in &p {
            let x = r * pi + t;
            let c = index.closest_point(x.into());
            let n = unit_normal(scan, c.triangle);
            let row = Vector6::new(
                x.cross(&n)[0],
                x.cross(&n)[1],
                x.cross(&n)[2],
                n[0],
                n[1],
                n[2],
            );
            let rhs = -(x - Vector3::from(c.point)).dot(&n);
            a += row * row.transpose();
            b += row * rhs;
        }
        // a motion the points leave free (a flat patch's in-plane slide) is not taken
        let Some(step) = a.cholesky().map(|c| c.solve(&b)) else {
            break;
        };
        let omega = Vector3::new(step[0], step[1], step[2]);
        let tau = Vector3::new(step[3], step[4], step[5]);
        let rot = Rotation3::new(omega).into_inner();
        r = rot * r;
        t = rot * t + tau;
        let reach = p.iter().map(|pi| (r * pi + t).norm()).fold(0.0, f64::max);
        if omega.norm() * reach + tau.norm() < ALIGN_STEP_TOL {
            break;
        }
    }
    let motion = RigidMotion::from_parts(&r, &t);
    let sum2: f64 = p
        .iter()
        .map(|pi| index.closest_point((r * pi + t).into()).distance_mm.powi(2))
        .sum();
    Ok(Alignment {
        model_to_scan: motion,
        angle_deg: motion.angle_deg(),
        shift_mm: t.norm(),
        rms_mm: (sum2 / p.len().max(1) as f64).sqrt(),
        points: p.len(),
        iterations,
    })
}

/// The distance of one group of predicted nodes (a breast) to the scan.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct GroupDistance {
    pub name: String,
    pub nodes: usize,
    /// Seed 003 Eq. 3, mm.
    pub rms_mm: f64,
    pub max_mm: f64,
    /// Mean of the node-to-closest-point vectors per axis, mm (a systematic shift).
    pub mean_mm: [f64; 3],
}

/// The predicted surface against the scan, after alignment.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct SurfaceComparison {
    pub alignment: Alignment,
    /// Each group, then all of them together (`"both"`).
    pub groups: Vec<GroupDistance>,
    /// Signed distance of every measured node (positive outside the scan's surface, along
    /// its outward normal), mm; the other nodes NaN. For colouring (the 3D view).
    #[serde(skip)]
    pub signed_mm: Vec<f64>,
}

/// Measures the predicted positions `x` of each group's nodes against `scan` moved into
/// the model's frame by `alignment` (the signed distances are for all `x.len()` nodes).
pub fn compare(
    x: &[[f64; 3]],
    groups: &[(String, Vec<usize>)],
    scan: &Surface,
    alignment: Alignment,
) -> Result<SurfaceComparison, TargetSurfaceError> {
    let back = alignment.model_to_scan.inverse();
    let moved = Surface {
        vertices: scan.vertices.iter().map(|&v| back.apply(v)).collect(),
        triangles: scan.triangles.clone(),
    };
    let index = TargetSurface::new(&moved)?;
    let mut signed = vec![f64::NAN; x.len()];
    let mut out = Vec::with_capacity(groups.len() + 1);
    let (mut all2, mut all_n, mut all_max, mut all_mean) = (0.0, 0usize, 0.0f64, Vector3::zeros());
    for (name, nodes) in groups {
        let (mut s2, mut max, mut mean) = (0.0, 0.0f64, Vector3::zeros());
        for &a in nodes {
            let Some(&xa) = x.get(a) else { continue };
            let c = index.closest_point(xa);
            let d = Vector3::from(xa) - Vector3::from(c.point);
            let n = unit_normal(&moved, c.triangle);
            signed[a] = c.distance_mm.copysign(d.dot(&n));
            s2 += c.distance_mm.powi(2);
            max = max.max(c.distance_mm);
            mean += d;
        }
        let m = nodes.len().max(1) as f64;
        all2 += s2;
        all_n += nodes.len();
        all_max = all_max.max(max);
        all_mean += mean;
        out.push(GroupDistance {
            name: name.clone(),
            nodes: nodes.len(),
            rms_mm: (s2 / m).sqrt(),
            max_mm: max,
            mean_mm: (mean / m).into(),
        });
    }
    let m = all_n.max(1) as f64;
    out.push(GroupDistance {
        name: "both".into(),
        nodes: all_n,
        rms_mm: (all2 / m).sqrt(),
        max_mm: all_max,
        mean_mm: (all_mean / m).into(),
    });
    Ok(SurfaceComparison {
        alignment,
        groups: out,
        signed_mm: signed,
    })
}

/// Seed 003's landmarks: nipples, upper and lower poles, medial and axillary points of each
/// breast, and the sternum.
pub const LANDMARKS: [&str; 11] = [
    "left_nipple",
    "right_nipple",
    "upper_left_pole",
    "upper_right_pole",
    "lower_left_pole",
    "lower_right_pole",
    "medial_left",
    "medial_right",
    "axilar_left",
    "axilar_right",
    "sternum",
];

/// One landmark predicted and measured after surgery.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct LandmarkDistance {
    pub name: String,
    pub predicted_mm: [f64; 3],
    /// The measured landmark moved into the model's frame, mm.
    pub measured_mm: [f64; 3],
    pub distance_mm: f64,
}

/// The landmark table: every landmark named in both lists (the measured ones in the scan's
/// frame, moved back by `alignment`), with the mean and RMS of their distances.
pub fn landmark_table(
    predicted: &[(String, [f64; 3])],
    measured: &[(String, [f64; 3])],
    alignment: &Alignment,
) -> (Vec<LandmarkDistance>, f64, f64) {
    let back = alignment.model_to_scan.inverse();
    let rows: Vec<LandmarkDistance> = predicted
        .iter()
        .filter_map(|(name, p)| {
            let (_, m) = measured.iter().find(|(n, _)| n == name)?;
            let m = back.apply(*m);
            Some(LandmarkDistance {
                name: name.clone(),
                predicted_mm: *p,
                measured_mm: m,
                distance_mm: (Vector3::from(*p) - Vector3::from(m)).norm(),
            })
        })
        .collect();
    let n = rows.len().max(1) as f64;
    let mean = rows.iter().map(|r| r.distance_mm).sum::<f64>() / n;
    let rms = (rows.iter().map(|r| r.distance_mm.powi(2)).sum::<f64>() / n).sqrt();
    (rows, mean, rms)
}

#[cfg(test)]
mod tests {
    use super::*;
    use mammasim_fe::mesh::boundary_faces;
    use mammasim_fe::mesh::generate::TorsoPhantom;

    /// The coarse phantom's skin, and its chest-wall points (skin nodes on no breast tet).
    fn skin() -> (Surface, Vec<[f64; 3]>, Vec<usize>) {
        let mesh = TorsoPhantom::default().coarse_mesh(6).unwrap();
        let s = Surface::deformed_boundary(&mesh, &[]);
        let breast = mesh.regions.iter().position(|r| r == "breast").unwrap();
        let mut on_breast = vec![false; mesh.n_nodes()];
        for (e, t) in mesh.tets.iter().enumerate() {
            if mesh.tet_region[e] == breast {
                for &n in t {
                    on_breast[n] = true;
                }
            }
        }
        let mut nodes: Vec<usize> = boundary_faces(&mesh).iter().flat_map(|f| f.nodes).collect();
        nodes.sort_unstable();
        nodes.dedup();
        let breast_nodes: Vec<usize> = nodes.iter().copied().filter(|&n| on_breast[n]).collect();
        let chest: Vec<[f64; 3]> = nodes
            .iter()
            .filter(|&&n| !on_breast[n])
            .map(|&n| mesh.nodes[n])
            .collect();
        (s, chest, breast_nodes)
    }

    #[test]
    fn a_rigidly_moved_copy_is_recovered_to_a_hundredth_of_a_millimetre() {
        let (s, chest, _) = skin();
        let truth = RigidMotion::from_parts(
            &Rotation3::new(Vector3::new(0.02, -0.035, 0.015)).into_inner(),
            &Vector3::new(4.0, -3.0, 6.0),
        );
        let scan = Surface {
            vertices: s.vertices.iter().map(|&v| truth.apply(v)).collect(),
            triangles: s.triangles.clone(),
        };
        let a = align(&chest, &scan).unwrap();
        let worst = s
            .vertices
            .iter()
            .map(|&v| {
                (Vector3::from(a.model_to_scan.apply(v)) - Vector3::from(truth.apply(v))).norm()
            })
            .fold(0.0, f64::max);
        println!(
            "recovered {:.4} deg, {:.4} mm in {} iterations; worst point {worst:.2e} mm, RMS {:.2e}",
            a.angle_deg, a.shift_mm, a.iterations, a.rms_mm
        );
        assert!(worst < 0.01, "{worst} mm");
        assert!((a.angle_deg - truth.angle_deg()).abs() < 1e-3);
    }

    #[test]
    fn the_same_surface_is_at_no_distance_and_a_swollen_one_at_its_swelling() {
        let (s, chest, breast) = skin();
        let mesh = TorsoPhantom::default().coarse_mesh(6).unwrap();
        let groups = vec![("breasts".to_string(), breast.clone())];
        let a = align(&chest, &s).unwrap();
        assert!(a.rms_mm < 1e-9 && a.shift_mm < 1e-9);
        let same = compare(&mesh.nodes, &groups, &s, a.clone()).unwrap();
        assert!(
            same.groups.iter().all(|g| g.rms_mm < 1e-9),
            "{:?}",
            same.groups
        );
        // the predicted breast nodes 2 mm out along the chest normal: the scan is the
        // unmoved skin, so the breast nodes sit about 2 mm outside it, the sign positive
        let mut x = mesh.nodes.clone();
        let centre = Vector3::new(0.0, 0.0, 0.0);
        for &n in &breast {
            let v = Vector3::from(x[n]);
            let out = Vector3::new(v[0] - centre[0], 0.0, v[2] - centre[2]).normalize();
            x[n] = (v + 2.0 * out).into();
        }
        let c = compare(&x, &groups, &s, a).unwrap();
        let g = &c.groups[0];
        println!("{g:?}");
        assert!(g.rms_mm > 0.5 && g.rms_mm <= 2.0 + 1e-9, "{}", g.rms_mm);
        assert!(g.max_mm <= 2.0 + 1e-9);
        let measured: Vec<f64> = c
            .signed_mm
            .iter()
            .copied()
            .filter(|d| d.is_finite())
            .collect();
        assert_eq!(measured.len(), breast.len());
        assert!(measured.iter().filter(|&&d| d > 0.0).count() > measured.len() * 9 / 10);
        assert_eq!(c.groups.last().unwrap().name, "both");
    }

    #[test]
    fn the_landmark_table_moves_the_measured_points_back() {
        let motion = RigidMotion::from_parts(
            &Rotation3::new(Vector3::new(0.0, 0.1, 0.0)).into_inner(),
            &Vector3::new(1.0, 2.0, 3.0),
        );
        let alignment = Alignment {
            model_to_scan: motion,
            angle_deg: motion.angle_deg(),
            shift_mm: 0.0,
            rms_mm: 0.0,
            points: 0,
            iterations: 0,
        };
        let predicted = vec![
            ("sternum".to_string(), [0.0, 0.0, 100.0]),
            ("left_nipple".to_string(), [80.0, -20.0, 130.0]),
        ];
        // measured: the prediction moved into the scan's frame, the nipple 3 mm off
        let measured = vec![
            ("sternum".to_string(), motion.apply([0.0, 0.0, 100.0])),
            (
                "left_nipple".to_string(),
                motion.apply([83.0, -20.0, 130.0]),
            ),
            ("axilar_left".to_string(), [0.0; 3]),
        ];
        let (rows, mean, rms) = landmark_table(&predicted, &measured, &alignment);
        assert_eq!(rows.len(), 2);
        assert!(rows[0].distance_mm < 1e-9 && (rows[1].distance_mm - 3.0).abs() < 1e-9);
        assert!((mean - 1.5).abs() < 1e-9 && (rms - (4.5f64).sqrt()).abs() < 1e-9);
        assert!(LANDMARKS.contains(&"axilar_right"));
    }
}
